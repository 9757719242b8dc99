"""Write the keyframed clips from their keys: assets/motions/keys/<name>.yaml -> assets/motions/<name>.txt.

    python scripts/author_creature_clips.py                 # every key file
    python scripts/author_creature_clips.py trex_walk       # one clip

The keys (key poses at key phases of a cycle or of a clip that plays once, the speed, the feet's stance
intervals) are the data a person edits; mimic.authoring.keyframes interpolates, mirrors and cleans them up into a
clip in the layout of the character's ``clip_layout`` (conf/character/<character>.yaml). The creatures' layouts
are their MJCF's joint list, checked before writing; a character whose clips have a layout of their own (the
humanoid's DeepMimic columns, y-up) gets its clip through its ``clip_joints`` map (mimic.authoring.retarget's
writer). The humanoid's throw keys are themselves written by scripts/design_throw_keys.py.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import torch

from mimic import ASSETS_DIR
from mimic.authoring import retarget
from mimic.authoring.keyframes import CreatureModel, author_clip, load_keys, write_clip
from mimic.cli import run_program
from mimic.envs.character import load_character
from mimic.motion.clip import CLIP_LAYOUTS

KEYS_DIR = ASSETS_DIR / "motions" / "keys"
OUT_DIR = ASSETS_DIR / "motions"


def author(keys_path: Path, out_dir: Path) -> Path:
    keys = load_keys(keys_path)
    character = load_character(keys.character)
    model = CreatureModel.from_mjcf(character.mjcf_path)
    layout = CLIP_LAYOUTS[character.clip_layout]
    own_layout = layout.joint_names != model.joint_names or layout.up_axis != "z"
    if own_layout and not character.clip_joint_map:
        raise SystemExit(f"{keys.name}: clip layout '{character.clip_layout}' lists {layout.joint_names}, but "
                         f"{character.mjcf_path} has the joints {model.joint_names} and no clip_joints map")
    start = time.perf_counter()
    clip = author_clip(keys, model)
    path = out_dir / f"{keys.name}.txt"
    if own_layout:
        times = torch.arange(clip.joint_q.shape[0], dtype=torch.float64) / keys.fps
        retarget.write_clip(retarget.clip_from_joint_q(clip.joint_q, model.skeleton, layout,
                                                       retarget.clip_joint_bodies(character), times.numpy(),
                                                       keys.loop, keys.name), layout, path)
    else:
        write_clip(path, clip, model)
    length = f"{keys.cycle_s:g} s cycle at {keys.speed:g} m/s" if keys.loop else f"{keys.cycle_s:g} s, played once"
    print(f"wrote {path}: {clip.joint_q.shape[0]} frames, {length}; stance feet within "
          f"{100 * clip.max_stance_error:.2f} cm of their plants, lowest sole {100 * clip.min_sole_height:+.2f} cm "
          f"({time.perf_counter() - start:.1f} s)")
    return path


def _run(argv: list[str]) -> None:
    available = sorted(p.stem for p in KEYS_DIR.glob("*.yaml"))
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", metavar="NAME", help=f"clips to write, of {available} (default: all)")
    ap.add_argument("--out-dir", type=Path, default=OUT_DIR)
    args = ap.parse_args(argv)
    unknown = sorted(set(args.names) - set(available))
    if unknown:
        ap.error(f"no keys for {unknown} in {KEYS_DIR}; available: {available}")
    for name in args.names or available:
        author(KEYS_DIR / f"{name}.yaml", args.out_dir)


def main(argv: list[str] | None = None) -> int:
    return run_program(_run, argv)
