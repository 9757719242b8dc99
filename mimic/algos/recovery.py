"""Push recovery of a composite policy: walk, get pushed, (fall,) get up and walk on.

``mimic.composite_runner.play_composite`` records a :class:`CompositeRollout`; :func:`recovery_outcome` judges it
per trial: ``fell`` (the root dropped below ``down_height`` after the push), ``upright`` (the root above
``upright_height`` at the end), ``walking`` (the centre of mass moved at ``walk_speed`` or faster over the ground,
averaged over the last ``walk_window_s``) and ``recovered`` (upright and walking at the end: it got up, if it fell,
and walked on).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

__all__ = ["CompositeRollout", "recovery_outcome", "acting_shares"]


@dataclass
class CompositeRollout:
    root_height: torch.Tensor  # [T + 1, N] m, from the reset on
    com_xy: torch.Tensor  # [T + 1, N, 2] m, the centre of mass on the ground plane
    acting: torch.Tensor  # [T, N] the expert that acted at each step
    joint_q: torch.Tensor | None  # [T + 1, coords] of the recorded env (for a video), or None


def recovery_outcome(rollout: CompositeRollout, push_step: int, policy_hz: float, *, down_height: float,
                     upright_height: float, walk_speed: float, walk_window_s: float) -> dict[str, torch.Tensor]:
    """Per trial ([N] bool): ``fell``, ``upright``, ``walking``, ``recovered`` (see the module docstring)."""
    window = max(1, int(round(walk_window_s * policy_hz)))
    if window >= rollout.com_xy.shape[0]:
        raise ValueError(f"the walk window ({window} steps) is longer than the rollout ({rollout.com_xy.shape[0] - 1})")
    fell = (rollout.root_height[push_step:] < down_height).any(dim=0)
    upright = rollout.root_height[-1] > upright_height
    speed = (rollout.com_xy[-1] - rollout.com_xy[-1 - window]).norm(dim=-1) * (policy_hz / window)
    walking = speed >= walk_speed
    return {"fell": fell, "upright": upright, "walking": walking, "recovered": upright & walking}


def acting_shares(acting: torch.Tensor, names: list[str]) -> dict[str, float]:
    """Share of all steps (over every env) each expert acted, by name."""
    return {name: float((acting == i).float().mean()) for i, name in enumerate(names)}
