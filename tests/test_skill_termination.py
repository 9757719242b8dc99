"""Each skill's own early termination: conf/skill/<name>.yaml `fall_contact_bodies` overrides the character's.

The behavioural tests play the reference pose open-loop (PD targets = the reference one policy step ahead, no
feedback) from RSI states with ET on, and count the steps until each env is *terminated* (an episode that is
truncated, e.g. at the end of a getup clip, is not a termination).
"""

import re
from pathlib import Path

import pytest
import torch
from omegaconf import OmegaConf

from mimic import CONF_DIR
from mimic.envs.character import available_characters, load_character
from mimic.envs.factory import make_env, skill_fall_contact_body_ids
from tests.env_config import compose_config

NUM_ENVS = 16
WINDOW = 40  # policy steps played; an env still unterminated after them counts as WINDOW + 1

# Skills whose own contacts (knees and hands on the floor, lying down) would end them at once under the
# humanoid's default list; with their DeepMimic lists they play past 30 steps.
OWN_CONTACTS = ["crawl", "getup_faceup", "roll", "cartwheel", pytest.param("getup_facedown", marks=pytest.mark.slow)]
# Skills on their feet with the humanoid's default list (everything but the feet): open-loop, with no balance
# feedback, they last 0.5-1.4 s (median 18-41 steps measured); a wrong list would end them within a step or two.
ON_FEET = ["walk"] + [pytest.param(s, marks=pytest.mark.slow) for s in
                      ("backflip", "dance_a", "dance_b", "jump", "kick", "punch", "run", "spin", "spinkick")]


def steps_to_termination(*overrides: str) -> torch.Tensor:
    """[N] step at which each env was first terminated, WINDOW + 1 if it never was (or was truncated first)."""
    env = make_env(compose_config(*overrides, "env.rsi=true", "env.residual_action=false"), num_envs=NUM_ENVS)
    td = env.reset()
    first = torch.full((NUM_ENVS,), WINDOW + 1)
    live = torch.ones(NUM_ENVS, dtype=torch.bool)
    for step in range(1, WINDOW + 1):
        td["action"] = env.reference_action(env.motion_time + env.policy_dt)
        out = env.step(td)["next"]
        terminated, truncated = out["terminated"].view(-1) & live, out["truncated"].view(-1) & live
        first[terminated] = step
        live &= ~(terminated | truncated)
        if not bool(live.any()):
            break
        td = out.clone()
    env.close()
    return first


def median(steps: torch.Tensor) -> float:
    return float(steps.float().median())


@pytest.mark.parametrize("skill", OWN_CONTACTS)
def test_skill_list_lets_the_clip_play_its_own_contacts(skill):
    own = steps_to_termination(f"skill={skill}", "env.et=true")
    assert median(own) > 30, (skill, own.tolist())
    # Not trivially: the same clip under the character's default list ends almost at once.
    default = steps_to_termination(f"skill={skill}", "env.et=true", "skill.fall_contact_bodies=null")
    assert median(default) <= 10, (skill, default.tolist())


@pytest.mark.parametrize("skill", ON_FEET)
def test_skills_on_their_feet_keep_the_default_list_and_still_fall(skill):
    steps = steps_to_termination(f"skill={skill}", "env.et=true")
    assert median(steps) >= 10, (skill, steps.tolist())
    assert int((steps <= WINDOW).sum()) > 0, "open-loop tracking has no feedback: some env must fall and terminate"


def test_skill_list_overrides_the_characters_and_empty_disables_contact_termination():
    humanoid = load_character("humanoid")
    names = lambda ids: [humanoid.body_names[i] for i in ids]  # noqa: E731
    crawl = OmegaConf.to_container(compose_config("skill=crawl").skill)
    assert names(skill_fall_contact_body_ids(humanoid, crawl)) == ["root", "chest", "neck"]
    walk = OmegaConf.to_container(compose_config("skill=walk").skill)
    assert skill_fall_contact_body_ids(humanoid, walk) == humanoid.fall_contact_body_ids  # null: the character's
    assert skill_fall_contact_body_ids(humanoid, {"name": "walk"}) == humanoid.fall_contact_body_ids  # absent too
    walk["fall_contact_bodies"] = ["left_wrist", "root"]
    assert names(skill_fall_contact_body_ids(humanoid, walk)) == ["left_wrist", "root"]

    # [] switches contact termination off: a getup starts lying on the floor and never "falls"; env.et=false
    # switches it off whatever the list.
    for overrides in (("skill=getup_faceup", "env.et=true"),
                      ("skill=getup_faceup", "env.et=false", "skill.fall_contact_bodies=null")):
        env = make_env(compose_config(*overrides, "env.residual_action=false"), num_envs=4)
        assert env.fall_contact_body_ids == (() if "env.et=true" in overrides else humanoid.fall_contact_body_ids)
        td = env.reset()
        for _ in range(5):
            td["action"] = env.reference_action(env.motion_time + env.policy_dt)
            out = env.step(td)["next"]
            assert not bool(out["fell"].any()) and not bool(out["terminated"].any()), overrides
            td = out.clone()
        env.close()
    # ... while the same start under the default list and ET touches the floor with a fall body at once.
    env = make_env(compose_config("skill=getup_faceup", "env.et=true", "skill.fall_contact_bodies=null"), num_envs=4)
    td = env.reset()
    td["action"] = env.action_spec.zero()
    assert bool(env.step(td)["next"]["fell"].any())
    env.close()


def test_unknown_body_names_the_key_and_the_characters_bodies():
    with pytest.raises(ValueError, match=r"skill 'crawl': fall_contact_bodies: no body 'head' in character "
                                         r"'humanoid' \(its bodies: \['root', 'chest', 'neck'"):
        make_env(compose_config("skill=crawl", "skill.fall_contact_bodies=[root,head]"), num_envs=1)
    trex = load_character("trex")
    with pytest.raises(ValueError, match=r"fall_contact_bodies: no body 'neck' in character 'trex' .*'neck0'"):
        skill_fall_contact_body_ids(trex, {"name": "walk", "fall_contact_bodies": ["root", "neck"]})
    with pytest.raises(ValueError, match=r"skill\.fall_contact_bodies: .*list"):  # the schema's type
        skill_fall_contact_body_ids(trex, {"name": "walk", "fall_contact_bodies": "root"})


def test_every_skill_config_is_valid_for_every_character_that_has_it():
    checked = 0
    for name in available_characters():
        character = load_character(name)
        for skill in character.skills:
            path = CONF_DIR / "skill" / f"{skill}.yaml"
            if path.is_file():
                skill_cfg = OmegaConf.to_container(OmegaConf.load(path))
                assert "fall_contact_bodies" in skill_cfg, f"{path}: state fall_contact_bodies (null = the character's)"
                skill_fall_contact_body_ids(character, skill_cfg)
                checked += 1
    assert checked >= 15 + 3  # the humanoid's clips, and walk shared with atlas, trex and dragon


def test_humanoid_lists_are_deepmimics():
    """conf/skill/*.yaml against DeepMimic's released train_humanoid3d_<skill>_args.txt (body ids in the link
    order of pybullet_data's humanoid.urdf); no `--fall_contact_bodies` line means no contact termination."""
    pybullet_data = pytest.importorskip("pybullet_data")
    data = Path(pybullet_data.getDataPath())
    urdf = (data / "humanoid" / "humanoid.urdf").read_bytes().decode("ascii", errors="ignore")
    links = [n for n in re.findall(r'<link name="(\w+)"', urdf) if n != "base"]
    assert links[:3] == ["root", "chest", "neck"] and links[5] == "right_ankle" and len(links) == 15
    humanoid = load_character("humanoid")
    compared = 0
    for skill in humanoid.skills:
        args, conf = data / "args" / f"train_humanoid3d_{skill}_args.txt", CONF_DIR / "skill" / f"{skill}.yaml"
        if not (args.is_file() and conf.is_file()):
            continue
        found = re.search(r"--fall_contact_bodies((?:\s+\d+)+)", args.read_text())
        expected = sorted(links[int(i)] for i in found.group(1).split()) if found else []
        ids = skill_fall_contact_body_ids(humanoid, OmegaConf.to_container(OmegaConf.load(conf)))
        assert sorted(humanoid.body_names[i] for i in ids) == expected, skill
        compared += 1
    assert compared == 15
