"""Build a MimicEnv from a composed Hydra config (``conf/config.yaml``)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

from mimic.envs.character import Character, load_character
from mimic.envs.mimic_env import EnvSettings, MimicEnv
from mimic.envs.tasks import make_task
from mimic.motion.clip import CLIP_LAYOUTS, load_clip
from mimic.motion.clip_files import skill_clip_files
from mimic.motion.library import MotionLibrary


def _plain(cfg: Any) -> Any:
    return OmegaConf.to_container(cfg, resolve=True) if isinstance(cfg, DictConfig) else cfg


def skill_fall_contact_body_ids(character: Character, skill: Mapping[str, Any]) -> tuple[int, ...]:
    """Bodies whose ground contact ends an episode of this skill (early termination): the skill config's
    ``fall_contact_bodies`` (body names of the character; ``[]`` = no contact termination) or, when it is absent
    or null, the character's own ``fall_contact_bodies``."""
    bodies = skill.get("fall_contact_bodies")
    if bodies is None:
        return character.fall_contact_body_ids
    return character.body_ids(bodies, f"skill '{skill.get('name', '?')}': fall_contact_bodies")


def build_library(character: Character, clip_files: list[Path], device: str) -> MotionLibrary:
    layout = CLIP_LAYOUTS[character.clip_layout]
    clips = [load_clip(path, layout=layout) for path in clip_files]
    joint_map = {clip_joint: character.joint_names[j] for clip_joint, j in character.clip_joint_map.items()}
    return MotionLibrary(clips, character.structure, joint_map, device=device)


def make_env(cfg: DictConfig | Mapping, num_envs: int | None = None, eval_mode: bool = False,
             seed: int | None = None) -> MimicEnv:
    """The training env of ``cfg`` or, with ``eval_mode``, its evaluation twin: no RSI, every episode from the
    clip start, episodes as long as the evaluation horizon, ET as configured (so a fall ends the episode)."""
    env_cfg = _plain(cfg["env"])
    character = load_character(_plain(cfg["character"]))
    skill = _plain(cfg["skill"])
    clip_files = skill_clip_files(skill, character.skills, character.clip_layout, character.name)
    library = build_library(character, clip_files, env_cfg["device"])
    fall_contact_body_ids = skill_fall_contact_body_ids(character, skill)
    settings = EnvSettings(
        num_envs=int(num_envs if num_envs is not None else env_cfg["num_envs"]),
        device=env_cfg["device"],
        rsi=bool(env_cfg["rsi"]) and not eval_mode,
        et=bool(env_cfg["et"]),
        policy_hz=float(env_cfg["policy_hz"]),
        substeps=int(env_cfg["substeps"]),
        time_limit_s=float(env_cfg["eval_horizon_s"] if eval_mode else env_cfg["time_limit_s"]),
        eval_horizon_s=float(env_cfg["eval_horizon_s"]),
        layout=env_cfg["layout"],
        shard_size=int(env_cfg["shard_size"]),
        sim_threads=int(env_cfg.get("sim_threads", 1)),
        solver_iterations=env_cfg.get("solver_iterations"),
        solver_ls_iterations=env_cfg.get("solver_ls_iterations"),
        njmax=int(env_cfg.get("njmax", 200)),
        nconmax=int(env_cfg.get("nconmax", 100)),
        reference_action_obs=bool(env_cfg.get("reference_action_obs", False)),
        residual_action=bool(env_cfg.get("residual_action", False)),
        seed=int(seed if seed is not None else cfg.get("seed", 0)),
    )
    task_cfg = _plain(cfg.get("task")) or {"name": "none"}
    task = make_task(task_cfg, character, settings)
    weights = (float(task_cfg.get("imitation_weight", 0.7)), float(task_cfg.get("task_weight", 0.3)))
    return MimicEnv(character, library, _plain(cfg["reward"]), settings, task=task, task_weights=weights,
                    fall_contact_body_ids=fall_contact_body_ids)
