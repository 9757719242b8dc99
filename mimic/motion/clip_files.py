"""Finding clip files: the one resolver of clip names and paths, for characters' skill tables (``skills:`` in
``conf/character/*.yaml``), skill configs (``skill.name`` / ``skill.clips``), :func:`mimic.motion.clip.load_clip`
and the scripts.

A clip is a path or a name:

* a path: the file as given (absolute, or relative to the working directory), else relative to the project root;
* a name: ``assets/motions/<name>.txt`` (the clips this project authors or retargets), then pybullet_data's
  DeepMimic motions as ``<clip layout>_<name>.txt`` (``walk`` -> ``humanoid3d_walk.txt``) or, for a name with a
  folder, as that file itself (``walker/turn_left0`` -> ``walker/turn_left0.txt``).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from mimic import ASSETS_DIR, PROJECT_ROOT
from mimic.errors import ConfigError

__all__ = ["available_clips", "find_clip", "pybullet_motions_dir", "skill_clip_files"]

# DeepMimic's own clips are humanoid3d clips: the layout whose names ``load_clip("walk")`` means.
DEEPMIMIC_LAYOUT = "humanoid3d"


def pybullet_motions_dir() -> Path | None:
    """pybullet_data's DeepMimic motions folder, or None without pybullet_data (clips may all be in assets/)."""
    try:
        import pybullet_data
    except ImportError:
        return None
    return Path(pybullet_data.getDataPath()) / "data" / "motions"


def _candidates(clip: str, clip_layout: str) -> list[Path]:
    given = Path(clip)
    candidates = [given] if given.is_absolute() else [given, PROJECT_ROOT / given]
    name = given if given.suffix else given.with_name(f"{given.name}.txt")
    candidates.append(ASSETS_DIR / "motions" / name)
    motions = pybullet_motions_dir()
    if motions is not None:
        candidates.append(motions / name.parent / f"{clip_layout}_{name.name}")
        if len(name.parts) > 1:
            candidates.append(motions / name)
    return candidates


def find_clip(clip: str | Path, clip_layout: str = DEEPMIMIC_LAYOUT) -> Path:
    """The file of ``clip`` (a path or a name, see the module docstring); a FileNotFoundError lists where it
    looked and the clip names pybullet_data offers for ``clip_layout``."""
    candidates = _candidates(str(clip), clip_layout)
    for path in candidates:
        if path.is_file():
            return path.resolve()
    raise FileNotFoundError(f"clip '{clip}' not found; looked at: {[str(p) for p in candidates]}; clips by name "
                            f"in pybullet_data: {available_clips(clip_layout)}")


def available_clips(clip_layout: str = DEEPMIMIC_LAYOUT) -> list[str]:
    """Names :func:`find_clip` resolves in pybullet_data for ``clip_layout`` (for humanoid3d: the 15 humanoid3d
    clips ``walk``, ``backflip``, ... and the walker clips ``walker/turn_left0``, ...)."""
    motions = pybullet_motions_dir()
    if motions is None:
        return []
    prefix = f"{clip_layout}_"
    names = [p.stem[len(prefix):] for p in motions.glob(f"{prefix}*.txt")]
    for folder in (p for p in motions.iterdir() if p.is_dir()):
        names += [f"{folder.name}/{p.stem.removeprefix(prefix)}" for p in folder.glob("*.txt")]
    return sorted(names)


def skill_clip_files(skill: Mapping, skills: Mapping[str, str], clip_layout: str, character: str) -> list[Path]:
    """Clip files of a skill config: ``clips`` (a list) if given, else ``[name]``. Each entry is a skill of the
    character (its clip from the character's ``skills`` table: ``skill=walk`` means that character's walk) or
    else a clip path or name. An entry that is neither is an error naming the key and the character's skills."""
    entries = [str(entry) for entry in (skill.get("clips") or [skill["name"]])]
    key = "skill.clips" if skill.get("clips") else "skill.name"
    files = []
    for entry in entries:
        if entry in skills:
            files.append(find_clip(skills[entry], clip_layout))
            continue
        try:
            files.append(find_clip(entry, clip_layout))
        except FileNotFoundError:
            if Path(entry).suffix or len(Path(entry).parts) > 1:  # meant as a file
                raise FileNotFoundError(f"{key}: no clip file {entry!r} (from {Path.cwd()}), and it is not a "
                                        f"skill of character '{character}' either") from None
            raise ConfigError(f"{key}: character '{character}' has no skill {entry!r} (skills: {sorted(skills)}) "
                              f"and there is no clip of that name") from None
    return files
