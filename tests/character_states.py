"""Random but self-consistent CharacterState batches for the pure-math tests (no simulator, no clips)."""

from __future__ import annotations

import functools
import math

import roma
import torch

from mimic import ASSETS_DIR
from mimic.motion.joint_layout import JointLayout
from mimic.motion.rotations import quat_from_axis_angle, quat_mul, quat_rotate
from mimic.motion.skeleton import Skeleton
from mimic.motion.state import CharacterState

# The humanoid's actuated joints in MJCF order, and its 15 bodies (root first).
HUMANOID_JOINTS = [
    "chest", "neck", "right_shoulder", "right_elbow", "left_shoulder", "left_elbow",
    "right_hip", "right_knee", "right_ankle", "left_hip", "left_knee", "left_ankle",
]
HUMANOID_BODIES = 15
HUMANOID_EE = [5, 8, 11, 14]


@functools.cache
def humanoid_layout() -> JointLayout:
    """The humanoid's joint layout, as its skeleton reads it from the MJCF."""
    return Skeleton.from_mjcf(ASSETS_DIR / "characters" / "humanoid.xml").layout


@functools.cache
def humanoid_joint_weights() -> dict[str, float]:
    """The humanoid's reward_joint_weights ('root' and every joint), as its character config gives them."""
    from mimic.envs.character import load_character

    return load_character("humanoid").reward_joint_weights


def random_state(layout: JointLayout, n: int = 4, num_bodies: int = HUMANOID_BODIES, seed: int = 0) -> CharacterState:
    g = torch.Generator().manual_seed(seed)

    def randn(*shape):
        return torch.randn(*shape, generator=g)

    def unitquat(*shape):
        return roma.quat_normalize(randn(*shape, 4))

    body_pos = randn(n, num_bodies, 3)
    body_pos[..., 2] += 1.0
    body_rot = unitquat(n, num_bodies)
    joint_q = torch.empty(n, layout.num_coords)
    joint_q[:, :3] = body_pos[:, 0]
    joint_q[:, 3:7] = body_rot[:, 0]
    joint_q[:, layout.ball_q_idx] = unitquat(n, len(layout.ball_ids))
    joint_q[:, layout.hinge_q_idx] = torch.rand(n, len(layout.hinge_ids), generator=g) * 2.0 - 1.0
    body_lin_vel, body_ang_vel = randn(n, num_bodies, 3), randn(n, num_bodies, 3)
    joint_qd = randn(n, layout.num_dofs)
    joint_qd[:, :3] = body_lin_vel[:, 0]
    joint_qd[:, 3:6] = body_ang_vel[:, 0]
    return CharacterState(
        root_pos=body_pos[:, 0].clone(),
        root_rot=body_rot[:, 0].clone(),
        root_lin_vel=body_lin_vel[:, 0].clone(),
        root_ang_vel=body_ang_vel[:, 0].clone(),
        joint_q=joint_q,
        joint_qd=joint_qd,
        body_pos=body_pos,
        body_rot=body_rot,
        body_lin_vel=body_lin_vel,
        body_ang_vel=body_ang_vel,
        com_pos=body_pos.mean(1),
        com_vel=body_lin_vel.mean(1),
    )


def axis_angle(axis, angle: float) -> torch.Tensor:
    return quat_from_axis_angle(torch.as_tensor(axis, dtype=torch.float32), torch.tensor(angle))


def move_whole_character(state: CharacterState, rot: torch.Tensor, shift: torch.Tensor) -> CharacterState:
    """The same pose and motion after a rigid world transform p -> rot p + shift (local joints unchanged)."""
    s = state.clone()
    r1, r2 = rot.expand(s.batch_size, 4), rot.expand(s.batch_size, 1, 4)
    s.root_pos = quat_rotate(r1, state.root_pos) + shift
    s.root_rot = quat_mul(r1, state.root_rot)
    s.root_lin_vel = quat_rotate(r1, state.root_lin_vel)
    s.root_ang_vel = quat_rotate(r1, state.root_ang_vel)
    s.body_pos = quat_rotate(r2, state.body_pos) + shift
    s.body_rot = quat_mul(r2, state.body_rot)
    s.body_lin_vel = quat_rotate(r2, state.body_lin_vel)
    s.body_ang_vel = quat_rotate(r2, state.body_ang_vel)
    s.com_pos = quat_rotate(r1, state.com_pos) + shift
    s.com_vel = quat_rotate(r1, state.com_vel)
    s.joint_q[:, :3], s.joint_q[:, 3:7] = s.root_pos, s.root_rot
    s.joint_qd[:, :3], s.joint_qd[:, 3:6] = s.root_lin_vel, s.root_ang_vel
    return s


YAW_QUARTER = axis_angle([0.0, 0.0, 1.0], math.pi / 2)
