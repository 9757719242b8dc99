"""The one clip resolver (mimic.motion.clip_files): paths and names, characters' skill tables and skill configs."""

import pytest

from mimic import ASSETS_DIR, PROJECT_ROOT
from mimic.envs.character import available_characters, load_character
from mimic.errors import ConfigError
from mimic.motion.clip_files import find_clip, pybullet_motions_dir, skill_clip_files


def test_names_resolve_in_assets_then_pybullet_data():
    motions = pybullet_motions_dir()
    assert find_clip("walk") == (motions / "humanoid3d_walk.txt").resolve()
    assert find_clip("walker/turn_left0") == (motions / "walker" / "turn_left0.txt").resolve()
    assert find_clip("atlas_walk") == (ASSETS_DIR / "motions" / "atlas_walk.txt").resolve()
    assert find_clip("atlas_walk.txt") == find_clip("atlas_walk")
    # A layout prefixes the names it owns in pybullet_data; unprefixed top-level files are other layouts'.
    with pytest.raises(FileNotFoundError):
        find_clip("laikago_walk")
    assert find_clip("walk", clip_layout="laikago") == (motions / "laikago_walk.txt").resolve()


def test_paths_resolve_as_given_then_from_the_project_root(tmp_path, monkeypatch):
    own = tmp_path / "mine.txt"
    own.write_text("{}")
    monkeypatch.chdir(tmp_path)
    assert find_clip("mine.txt") == own.resolve()
    assert find_clip(own) == own.resolve()
    assert find_clip("assets/motions/trex_walk.txt") == (PROJECT_ROOT / "assets/motions/trex_walk.txt").resolve()
    with pytest.raises(FileNotFoundError, match=r"clip 'nothing/here.txt' not found; looked at: .*nothing/here.txt"):
        find_clip("nothing/here.txt")


def test_skill_configs_resolve_through_the_character_skill_table_or_as_clips(tmp_path):
    atlas = load_character("atlas")
    table = atlas.skills, atlas.clip_layout, atlas.name
    assert skill_clip_files({"name": "walk"}, *table) == [atlas.skill_clip_path("walk")]
    assert atlas.skill_clip_path("walk").name == "atlas_walk.txt"  # the character's walk, not the humanoid's
    mixed = skill_clip_files({"name": "walk", "clips": ["run", "atlas_backflip"]}, *table)
    assert mixed == [atlas.skill_clip_path("run"), atlas.skill_clip_path("backflip")]
    with pytest.raises(ConfigError, match=r"skill.name: character 'atlas' has no skill 'moonwalk' \(skills: \["):
        skill_clip_files({"name": "moonwalk"}, *table)
    with pytest.raises(FileNotFoundError, match="skill.clips: no clip file .*missing.txt"):
        skill_clip_files({"name": "walk", "clips": [str(tmp_path / "missing.txt")]}, *table)


@pytest.mark.parametrize("name", available_characters())
def test_every_skill_of_every_character_has_a_clip_file(name):
    character = load_character(name)
    for skill in character.skills:
        path = character.skill_clip_path(skill)
        assert path.is_file() and skill_clip_files({"name": skill}, character.skills, character.clip_layout,
                                                   character.name) == [path]
