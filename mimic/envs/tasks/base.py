"""The interface a task (target heading, strike, ...) offers MimicEnv: goal observations, a task reward mixed
with the imitation reward as w_I r_I + w_G r_G, and its own per-env reset and per-step update.

A task may also show its goal in a video (:class:`GoalDisplay`: markers and a caption for one env);
:func:`goal_markers` and :func:`goal_caption` give nothing for a task that does not."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import torch

from mimic.markers import Marker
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


@runtime_checkable
class ClipSelector(Protocol):
    """A task that decides which clip each env imitates (the skill selector): the env's clip follows
    ``requested``, started at the time ``switch_times`` gives."""

    requested: torch.Tensor  # [N] long: the clip each env is asked to perform

    def request(self, env_ids: torch.Tensor, skills: torch.Tensor | int) -> None:
        """Ask envs ``env_ids`` for clip(s) ``skills``; the env follows at the end of its next step."""

    def switch_times(self, old_phase: torch.Tensor, new_durations: torch.Tensor) -> torch.Tensor:
        """[N] float64 time in the new clip at which a switch from a clip at ``old_phase`` starts it."""


@runtime_checkable
class GoalDisplay(Protocol):
    """A task that shows its goal in a video of one env (scripts/replay.py)."""

    def goal_markers(self, state: CharacterState, env_id: int, ground: float) -> list[Marker]:
        """What to draw of env ``env_id``'s goal now, env-local; ``ground``: the ground height under its root."""

    def goal_caption(self, state: CharacterState, env_id: int) -> str | None:
        """A line of text about env ``env_id``'s goal now (e.g. target and actual speed), or None."""


def goal_markers(task, state: CharacterState, env_id: int, ground: float) -> list[Marker]:
    """``task.goal_markers`` (see :class:`GoalDisplay`); [] without a task or for one that draws no goal."""
    return task.goal_markers(state, env_id, ground) if isinstance(task, GoalDisplay) else []


def goal_caption(task, state: CharacterState, env_id: int) -> str | None:
    """``task.goal_caption`` (see :class:`GoalDisplay`); None without a task or for one that writes none."""
    return task.goal_caption(state, env_id) if isinstance(task, GoalDisplay) else None


def saved_tensors(task, keys: tuple[str, ...]) -> dict[str, torch.Tensor]:
    """Copies of the task's tensor attributes ``keys`` (a ``get_resume_state``)."""
    return {key: getattr(task, key).clone() for key in keys}


def restore_tensors(task, keys: tuple[str, ...], state: dict[str, torch.Tensor], what: str) -> None:
    """Set the task's tensor attributes ``keys`` from ``state`` (a ``set_resume_state``), on its device and in its
    dtypes; a ValueError naming ``what`` before anything changes if one is missing or has another shape."""
    missing = [key for key in keys if key not in state]
    if missing:
        raise ValueError(f"{what} resume state lacks {missing}")
    for key in keys:
        expected = tuple(getattr(task, key).shape)
        if tuple(state[key].shape) != expected:
            raise ValueError(f"{what} resume state '{key}' has shape {tuple(state[key].shape)}; this task has "
                             f"{expected}")
    for key in keys:
        current = getattr(task, key)
        setattr(task, key, state[key].to(device=current.device, dtype=current.dtype).clone())
