"""The paper's character state as a batched observation, plus heading-frame helpers for task observations.

The heading frame of a character has its origin at the root's ground projection (root xy, z = 0) and is
rotated about +z by the root's heading (``rotations.heading_angle``: yaw of the root's +x axis). Expressing the
state in it makes the policy invariant to where the character stands on the ground and which way it faces,
while pitch and roll (balance) stay visible.
"""

from __future__ import annotations

import torch

from mimic.motion.rotations import heading_quat_inv, quat_canonical, quat_mul, quat_rotate
from mimic.motion.state import CharacterState

__all__ = [
    "mimic_observation_dim",
    "MIMIC_OBSERVATION_PARTS",
    "mimic_observation",
    "heading_frame",
    "vectors_to_heading_frame",
    "points_to_heading_frame",
    "rotations_to_heading_frame",
    "target_flag_observation",
]


def heading_frame(root_rot: torch.Tensor) -> torch.Tensor:
    """[N, 4] rotation taking world vectors into each character's heading frame."""
    return heading_quat_inv(root_rot)


def _per_item(q: torch.Tensor, x: torch.Tensor) -> torch.Tensor:
    """Reshape a [N, 4] frame rotation to broadcast over x's middle dims ([N, ..., C])."""
    return q.reshape(q.shape[:1] + (1,) * (x.dim() - 2) + q.shape[-1:])


def _rotate_into(frame: torch.Tensor, vectors: torch.Tensor) -> torch.Tensor:
    return quat_rotate(_per_item(frame, vectors), vectors)


def _relative_to_root(points: torch.Tensor, root_pos: torch.Tensor) -> torch.Tensor:
    return points - root_pos.reshape(root_pos.shape[:1] + (1,) * (points.dim() - 2) + (3,))


def vectors_to_heading_frame(vectors: torch.Tensor, root_rot: torch.Tensor) -> torch.Tensor:
    """Directions / velocities [N, ..., 3] (world) -> heading frame."""
    return _rotate_into(heading_frame(root_rot), vectors)


def points_to_heading_frame(points: torch.Tensor, root_pos: torch.Tensor, root_rot: torch.Tensor) -> torch.Tensor:
    """Points [N, ..., 3] (world) -> heading frame, relative to the root origin in all three axes (so a point
    at the root's height has z = 0; add ``root_pos[:, 2]`` back for heights above the ground)."""
    return _rotate_into(heading_frame(root_rot), _relative_to_root(points, root_pos))


def rotations_to_heading_frame(rotations: torch.Tensor, root_rot: torch.Tensor) -> torch.Tensor:
    """Orientations [N, ..., 4] (world, xyzw) -> heading frame, canonical (w >= 0)."""
    return quat_canonical(quat_mul(_per_item(heading_frame(root_rot), rotations), rotations))


def target_flag_observation(state: CharacterState, target_pos: torch.Tensor, flag: torch.Tensor) -> torch.Tensor:
    """[N, 4] goal of a task with a target point: the target [N, 3] relative to the root in the heading frame, then
    a flag [N] (hit, released) as 0 / 1."""
    rel = points_to_heading_frame(target_pos.to(state.root_pos.dtype), state.root_pos, state.root_rot)
    return torch.cat([rel, flag.to(rel.dtype).unsqueeze(-1)], dim=-1)


# The paper state's parts in the order mimic_observation writes them: (name, fixed entries, entries per body).
MIMIC_OBSERVATION_PARTS = (
    ("phase", 1, 0),
    ("root_height", 1, 0),
    ("body_positions", 0, 3),
    ("body_rotations", 0, 4),
    ("body_linear_velocities", 0, 3),
    ("body_angular_velocities", 0, 3),
)


def mimic_observation_dim(num_bodies: int) -> int:
    return sum(fixed + per_body * num_bodies for _, fixed, per_body in MIMIC_OBSERVATION_PARTS)


def mimic_observation(state: CharacterState, phase: torch.Tensor) -> torch.Tensor:
    """[N, 2 + 13 B] the paper's state (197 for the 15-body humanoid), laid out as

        [phase (1), root height (1),
         body positions relative to the root origin (3 B),
         body rotations, quaternion xyzw with w >= 0 (4 B),
         body linear velocities (3 B), body angular velocities (3 B)]

    every vector expressed in the character's heading frame, bodies in the state's order (root first). The
    root's position relative to itself is zero and stays in so that every body has the same 13 entries.
    ``phase`` [N] is passed through unchanged (in [0, 1) for the motion's phase); centering and scaling are
    left to the learner's observation normalizer. Body positions are body origins (joints), as in
    ``CharacterState``; DeepMimic used link COMs, which carry the same information for rigid links.
    """
    n = state.batch_size
    root_height = state.root_pos[:, 2:3]
    frame = heading_frame(state.root_rot)
    # One rotation for the three vector blocks: [N, 3B, 3].
    vectors = torch.cat([_relative_to_root(state.body_pos, state.root_pos), state.body_lin_vel, state.body_ang_vel], 1)
    pos, lin, ang = _rotate_into(frame, vectors).split(state.body_pos.shape[1], dim=1)
    rot = quat_canonical(quat_mul(frame.unsqueeze(1), state.body_rot))
    return torch.cat(
        [
            phase.reshape(n, 1).to(root_height.dtype),
            root_height,
            pos.reshape(n, -1),
            rot.reshape(n, -1),
            lin.reshape(n, -1),
            ang.reshape(n, -1),
        ],
        dim=-1,
    )
