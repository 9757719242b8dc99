"""The paper's action: PD targets for every actuated joint, a ball joint as (angle, axis) and a hinge as an
angle, in a normalized space whose bounds are [-1, 1] per component.

Per joint with limits [lo, hi] (span = hi - lo), from the released code's normalization
``a_norm = (a + offset) * scale`` with ``scale = 0.5 / span`` inverted:

* ball, 4 numbers (a_t, a_x, a_y, a_z): theta = a_t * 2 span, axis = (a_x, a_y, a_z) + axis_offset, target =
  quat_from_axis_angle(axis, theta). a = 0 is the identity whatever the axis; the default offset (0, 0, 0.2)
  (the released code's) keeps the axis defined near a = 0, and an exactly zero axis gives the identity
  rather than NaN.
* hinge, 1 number: theta = mid + a * 2 span with mid = (lo + hi) / 2, so a = 0 is the middle of the range.

The physical bounds mid +- 2 span (e.g. chest +-4.8 rad, knee [-7.85, 4.71]) are the normalized +-1. Actions
are not clamped here: the env decides whether to clip.

Each joint takes as many action numbers as it has coordinates (4 or 1), so the action and the target vector
share one layout: ``joint_q[:, 7:]``.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch

from mimic.motion.joint_layout import ROOT_COORDS, JointLayout
from mimic.motion.rotations import quat_from_axis_angle, quat_to_axis_angle

__all__ = ["ActionMap"]


class ActionMap:
    """Normalized policy actions [N, A] <-> joint PD targets [N, num_coords - 7] in joint_q layout."""

    def __init__(
        self,
        layout: JointLayout,
        limits: torch.Tensor | Sequence[Sequence[float]],
        axis_offset: Sequence[float] = (0.0, 0.0, 0.2),
        device=None,
    ):
        device = device if device is not None else layout.device
        self.layout = layout.to(device)
        limits = torch.as_tensor(limits, dtype=torch.float32, device=device)
        if limits.shape != (layout.num_joints, 2):
            raise ValueError(f"limits must be [{layout.num_joints}, 2] (lo, hi per joint), got {tuple(limits.shape)}")
        span = limits[:, 1] - limits[:, 0]
        if bool((span <= 0).any()):
            raise ValueError(f"every joint needs hi > lo, got limits {limits.tolist()}")
        self.limits = limits
        # Columns in the shared action/target layout (joint_q without the root).
        self.ball_idx = self.layout.ball_q_idx - ROOT_COORDS  # [n_ball, 4]
        self.hinge_idx = self.layout.hinge_q_idx - ROOT_COORDS  # [n_hinge]
        self.ball_angle_range = 2.0 * span[self.layout.ball_ids]  # rad per unit of a_t
        self.hinge_range = 2.0 * span[self.layout.hinge_ids]
        self.hinge_mid = 0.5 * (limits[self.layout.hinge_ids, 0] + limits[self.layout.hinge_ids, 1])
        self.axis_offset = torch.as_tensor(axis_offset, dtype=torch.float32, device=device)
        self.action_dim = layout.num_actuated_coords
        self.low = -torch.ones(self.action_dim, device=device)
        self.high = torch.ones(self.action_dim, device=device)

    def physical_bounds(self) -> tuple[torch.Tensor, torch.Tensor]:
        """[A] bounds in physical units (rad for angles, raw axis components for the axes), for reference."""
        lo, hi = self.action_to_physical(self.low), self.action_to_physical(self.high)
        return torch.minimum(lo, hi), torch.maximum(lo, hi)

    def action_to_physical(self, action: torch.Tensor) -> torch.Tensor:
        """[..., A] normalized -> (theta, axis) / hinge angle, the numbers before building quaternions."""
        out = action.clone()
        out[..., self.ball_idx[:, 0]] = action[..., self.ball_idx[:, 0]] * self.ball_angle_range
        out[..., self.ball_idx[:, 1:]] = action[..., self.ball_idx[:, 1:]] + self.axis_offset
        out[..., self.hinge_idx] = self.hinge_mid + action[..., self.hinge_idx] * self.hinge_range
        return out

    def action_to_targets(self, action: torch.Tensor) -> torch.Tensor:
        """[N, A] normalized actions -> [N, num_coords - 7] PD targets (ball quaternions xyzw, hinge angles)."""
        phys = self.action_to_physical(action)
        targets = torch.empty_like(phys)
        theta = phys[:, self.ball_idx[:, 0]]
        axis = phys[:, self.ball_idx[:, 1:]]
        targets[:, self.ball_idx] = quat_from_axis_angle(axis, theta)
        targets[:, self.hinge_idx] = phys[:, self.hinge_idx]
        return targets

    __call__ = action_to_targets

    def targets_to_action(self, targets: torch.Tensor, axis_length: float = 0.8) -> torch.Tensor:
        """[N, num_coords - 7] targets (e.g. a reference pose's ``joint_q[:, 7:]``) -> the normalized action
        that produces them. A ball's angle is taken in [0, pi] about a unit axis, and the raw axis is
        ``axis_length * unit - axis_offset``; the default 0.8 keeps every axis component inside [-1, 1] for
        the default offset, so clipping to the bounds leaves the action's targets unchanged. The identity
        has angle 0 and, by convention, the +x axis."""
        action = torch.empty_like(targets)
        axis, theta = quat_to_axis_angle(targets[:, self.ball_idx])
        action[:, self.ball_idx[:, 0]] = theta / self.ball_angle_range
        action[:, self.ball_idx[:, 1:]] = axis_length * axis - self.axis_offset
        action[:, self.hinge_idx] = (targets[:, self.hinge_idx] - self.hinge_mid) / self.hinge_range
        return action
