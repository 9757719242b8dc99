"""The interface a task (target heading, strike, ...) offers MimicEnv: goal observations, a task reward mixed
with the imitation reward as w_I r_I + w_G r_G, and its own per-env reset and per-step update."""

from __future__ import annotations

from typing import Protocol

import torch

from mimic.motion.state import CharacterState


class Task(Protocol):
    goal_dim: int  # features appended to the observation

    def reset(self, env_ids: torch.Tensor, ref: CharacterState, rng: torch.Generator) -> None:
        """New goals for envs ``env_ids``, which start in reference state ``ref`` (rows match env_ids)."""

    def observe(self, state: CharacterState) -> torch.Tensor:
        """[N, goal_dim] goal in the character's heading frame."""

    def reward(self, state: CharacterState) -> torch.Tensor:
        """[N] task reward r_G in [0, 1]."""

    def step(self, state: CharacterState, rng: torch.Generator) -> None:
        """Advance goal dynamics by one policy step (e.g. change the heading at random times)."""

    def get_resume_state(self) -> dict[str, torch.Tensor]:
        """Every env's current goal, for a checkpoint (copies)."""

    def set_resume_state(self, state: dict[str, torch.Tensor]) -> None:
        """Restore goals written by ``get_resume_state`` (a ValueError if they are for another number of envs)."""


def copy_resume_tensors(task, keys: tuple[str, ...]) -> dict[str, torch.Tensor]:
    """``get_resume_state`` of a task whose goals are the tensors ``keys`` of it: copies of each."""
    return {key: getattr(task, key).clone() for key in keys}


def restore_resume_tensors(task, state: dict[str, torch.Tensor], keys: tuple[str, ...], label: str) -> None:
    """``set_resume_state`` of such a task: every key present with the shape the task has now (a ValueError naming
    the key otherwise, before anything changes), then each copied onto the task's device and dtype."""
    missing = [key for key in keys if key not in state]
    if missing:
        raise ValueError(f"{label} task resume state lacks {missing}")
    for key in keys:
        expected = tuple(getattr(task, key).shape)
        if tuple(state[key].shape) != expected:
            raise ValueError(f"{label} task resume state '{key}' has shape {tuple(state[key].shape)}; this task has "
                             f"{expected} (another number of envs?)")
    for key in keys:
        current = getattr(task, key)
        setattr(task, key, state[key].to(device=current.device, dtype=current.dtype).clone())
