"""Build a MimicEnv from a composed Hydra config (``conf/config.yaml``)."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path

from omegaconf import DictConfig

from mimic.config import EnvCfg, RewardCfg, SkillCfg, TaskCfg, TerrainCfg, typed_section
from mimic.envs.character import Character, load_character
from mimic.envs.mimic_env import MimicEnv
from mimic.envs.sim.ball import Ball
from mimic.envs.tasks import make_task
from mimic.envs.tasks.base import ClipSelector
from mimic.envs.tasks.skill_selector import require_root_relative_reward
from mimic.envs.terrain import build_terrain
from mimic.errors import ConfigError
from mimic.motion.clip import CLIP_LAYOUTS, load_clip
from mimic.motion.clip_files import skill_clip_files
from mimic.motion.library import MotionLibrary


def _skill(skill: SkillCfg | Mapping) -> SkillCfg:
    return skill if isinstance(skill, SkillCfg) else typed_section(skill, SkillCfg, "skill")


def skill_clips(character: Character, skill: SkillCfg | Mapping) -> list[str]:
    """Clip files of a skill config (``mimic.motion.clip_files.skill_clip_files``: ``clips`` if given, else
    ``[name]``, each a skill of the character or a clip path or name)."""
    skill = _skill(skill)
    entries = {"name": skill.name, "clips": list(skill.clips) if skill.clips else None}
    return [str(path) for path in skill_clip_files(entries, character.skills, character.clip_layout, character.name)]


def skill_fall_contact_body_ids(character: Character, skill: SkillCfg | Mapping) -> tuple[int, ...]:
    """Bodies whose ground contact ends an episode of this skill (early termination): the skill config's
    ``fall_contact_bodies`` (body names of the character; ``[]`` = no contact termination) or, when it is null,
    the character's own ``fall_contact_bodies``."""
    skill = _skill(skill)
    if skill.fall_contact_bodies is None:
        return character.fall_contact_body_ids
    return character.body_ids(list(skill.fall_contact_bodies), f"skill '{skill.name}': fall_contact_bodies")


def build_library(character: Character, clip_files: list[Path], device: str) -> MotionLibrary:
    layout = CLIP_LAYOUTS[character.clip_layout]
    clips = [load_clip(path, layout=layout) for path in clip_files]
    joint_map = {clip_joint: character.joint_names[j] for clip_joint, j in character.clip_joint_map.items()}
    return MotionLibrary(clips, character.structure, joint_map, device=device)


def make_env(cfg: DictConfig | Mapping, num_envs: int | None = None, eval_mode: bool = False,
             seed: int | None = None, ball: Ball | None = None) -> MimicEnv:
    """The training env of ``cfg`` or, with ``eval_mode``, its evaluation twin: no RSI, every episode from the
    clip start, episodes as long as the evaluation horizon, ET as configured (so a fall ends the episode). Each
    section of ``cfg`` is checked against its schema (mimic.config). The terrain (``cfg.terrain``; none or
    ``flat``: the plane) is drawn from the env's seed, so evaluation envs (seed + 1) walk strips training never
    saw. ``ball``: a ball in every env besides the config's (``MimicEnv``)."""
    env_cfg = typed_section(cfg["env"], EnvCfg, "env")
    if num_envs is not None:
        env_cfg = dataclasses.replace(env_cfg, num_envs=int(num_envs))
    if eval_mode:
        env_cfg = dataclasses.replace(env_cfg, rsi=False, time_limit_s=env_cfg.eval_horizon_s)
    character = load_character(cfg["character"])
    skill = _skill(cfg["skill"])
    library = build_library(character, skill_clips(character, skill), env_cfg.device)
    seed = int(seed if seed is not None else cfg["seed"])
    terrain_cfg = cfg.get("terrain")
    terrain = build_terrain(None if terrain_cfg is None else typed_section(terrain_cfg, TerrainCfg, "terrain"),
                            env_cfg.num_envs, seed, env_cfg.device)
    task_cfg = typed_section(cfg["task"], TaskCfg, "task")
    task = make_task(task_cfg, character, env_cfg, library, skill=skill, terrain=terrain)
    weights = (task_cfg.imitation_weight, task_cfg.task_weight) if task is not None else None
    reward_cfg = typed_section(cfg["reward"], RewardCfg, "reward")
    clip_reward = skill.clip_reward or "sampled"
    if isinstance(task, ClipSelector):
        if clip_reward != "sampled":
            raise ConfigError(f"skill.clip_reward={clip_reward} rewards the best clip, task={task_cfg.name} the "
                              "requested one: set skill.clip_reward=null")
        require_root_relative_reward(reward_cfg, task_cfg.name)
    return MimicEnv(character, library, reward_cfg, env_cfg,
                    seed=seed, task=task, task_weights=weights,
                    fall_contact_body_ids=skill_fall_contact_body_ids(character, skill), clip_reward=clip_reward,
                    terrain=terrain, ball=ball)
