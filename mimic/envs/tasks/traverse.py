"""Terrain traversal (DeepMimic sec. 9): the target heading task with d* fixed along the terrain's way forward.

The goal, its observation and r_G are the heading task's (``mimic.envs.tasks.heading``, run here as a component),
but d* never turns at random: it is the yaw of the terrain's path where the character stands (+x on straight
strips and on flat ground; along the winding balance beam it follows the beam's centre line), re-read every
step. v* is drawn once per episode in [speed_min, speed_max].

Metrics: the heading task's ``heading_error_deg`` and ``speed`` (windowed, from ``metric_settle_s`` after a
reset), and ``progress_m``: the distance the centre of mass has travelled along d* since the episode started
(read at the episode's end: the task's bar compares it with the flat-ground policy's).

In a video: the heading task's d* arrow and caption.
"""

from __future__ import annotations

from dataclasses import fields

import torch

from mimic.config import EnvCfg, HeadingTaskCfg, TraverseTaskCfg
from mimic.envs.tasks.heading import HeadingTask
from mimic.markers import Marker
from mimic.motion.state import CharacterState

__all__ = ["TraverseTask"]

# d* never turns at random: the heading component's hold time is longer than any episode.
_NEVER_S = 1.0e6


class TraverseTask:
    """Per-env d* from the terrain's path and v* per episode (see the module docstring)."""

    goal_dim = HeadingTask.goal_dim
    metric_names = (*HeadingTask.metric_names, "progress_m")
    final_metric_names = ("progress_m",)

    def __init__(self, heading: HeadingTask, terrain=None):
        """``heading``: the heading task that holds d*, v* and the metrics' window; ``terrain``: a
        ``mimic.envs.terrain.Terrain`` (None: flat ground, d* = +x)."""
        self.heading, self.terrain = heading, terrain
        self.dt = 1.0 / heading.policy_hz
        self.progress = torch.zeros(heading.num_envs, device=heading.device)  # m along d*, this episode

    @classmethod
    def from_config(cls, cfg: TraverseTaskCfg, character, env_cfg: EnvCfg, library=None,
                    terrain=None) -> TraverseTask:
        """From ``conf/task/traverse.yaml``; speeds as the heading task reads them (``speed_reference``)."""
        # Every key traverse shares with heading passes through (a key added to either schema included); d* never
        # turns by itself: it follows the terrain's path.
        shared = {f.name for f in fields(TraverseTaskCfg)} & {f.name for f in fields(HeadingTaskCfg)} - {"name"}
        heading_cfg = HeadingTaskCfg(name="heading", **{key: getattr(cfg, key) for key in sorted(shared)},
                                     change_interval_min_s=_NEVER_S, change_interval_max_s=_NEVER_S,
                                     max_turn_deg=0.0, reset_heading_range_deg=0.0)
        return cls(HeadingTask.from_config(heading_cfg, character, env_cfg, library), terrain)

    def path_yaw(self, root_pos: torch.Tensor, env_ids: torch.Tensor | None = None) -> torch.Tensor:
        """[n] world yaw of d* at env-local root positions [n, 3] of every env (or of ``env_ids``)."""
        if self.terrain is None:
            return torch.zeros(root_pos.shape[0], device=self.heading.device)
        return self.terrain.path_yaw_at(root_pos[:, :2], env_ids).to(self.heading.target_angle.dtype)

    # ------------------------------------------------------------------ Task protocol
    def reset(self, env_ids: torch.Tensor, ref: CharacterState, rng: torch.Generator) -> None:
        if env_ids.numel() == 0:
            return
        self.heading.reset(env_ids, ref, rng)
        self.heading.target_angle[env_ids] = self.path_yaw(ref.root_pos, env_ids)
        self.progress[env_ids] = 0.0

    def observe(self, state: CharacterState) -> torch.Tensor:
        return self.heading.observe(state)

    def reward(self, state: CharacterState) -> torch.Tensor:
        return self.heading.reward(state)

    def step(self, state: CharacterState, rng: torch.Generator) -> None:
        angle = self.heading.target_angle
        along = state.com_vel[:, 0] * torch.cos(angle) + state.com_vel[:, 1] * torch.sin(angle)
        self.progress += along.to(self.progress.dtype) * self.dt
        self.heading.step(state, rng)
        self.heading.target_angle = self.path_yaw(state.root_pos)

    def goal_markers(self, state: CharacterState, env_id: int, ground: float) -> list[Marker]:
        return self.heading.goal_markers(state, env_id, ground)

    def goal_caption(self, state: CharacterState, env_id: int) -> str:
        return self.heading.goal_caption(state, env_id)

    def get_resume_state(self) -> dict[str, torch.Tensor]:
        return {**self.heading.get_resume_state(), "progress": self.progress.clone()}

    def set_resume_state(self, state: dict[str, torch.Tensor]) -> None:
        if "progress" not in state:
            raise ValueError("traverse task resume state lacks ['progress']")
        if state["progress"].shape != self.progress.shape:
            raise ValueError(f"traverse task resume state 'progress' has shape {tuple(state['progress'].shape)}; "
                             f"this task has {self.heading.num_envs} envs")
        self.heading.set_resume_state({k: v for k, v in state.items() if k != "progress"})
        self.progress = state["progress"].to(device=self.progress.device, dtype=self.progress.dtype).clone()

    def metrics(self, state: CharacterState) -> dict[str, torch.Tensor]:
        return {**self.heading.metrics(state), "progress_m": self.progress.clone()}
