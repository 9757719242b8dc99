"""Where each joint of a character lives inside ``joint_q`` / ``joint_qd``.

The per-type sizes below are the one table the project sums; :class:`mimic.motion.skeleton.Skeleton` sums it once,
reading the joint types from the MJCF, and owns the :class:`JointLayout` of its actuated joints (``skeleton.layout``).
Everything else (the character, observations, actions, rewards, the motion library, the simulator's checks) asks
the skeleton or its layout for sizes and offsets.

Layout (Newton's, and MuJoCo's qpos / qvel order with xyzw quaternions), per body in tree (MJCF) order: a free
root ``[p(3), q_xyzw(4)]`` / ``[v(3), w(3)]``, a ball's quaternion (4 coords, 3 dofs), a hinge's angle (1, 1) or
nothing for a welded body. The actuated joints are the balls and hinges, in that order; a policy action and a PD
target vector take 4 numbers per ball and 1 per hinge, i.e. share ``joint_q[:, ROOT_COORDS:]``'s layout.
Index tensors are built once so that the math modules gather whole batches without Python loops.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import TYPE_CHECKING

import torch

if TYPE_CHECKING:
    from mimic.motion.skeleton import Skeleton

FREE, BALL, HINGE, FIXED = "free", "ball", "hinge", "fixed"
JOINT_COORDS = {FREE: 7, BALL: 4, HINGE: 1, FIXED: 0}
JOINT_DOFS = {FREE: 6, BALL: 3, HINGE: 1, FIXED: 0}
ROOT_COORDS, ROOT_DOFS = JOINT_COORDS[FREE], JOINT_DOFS[FREE]
ACTUATED = (BALL, HINGE)


@dataclass(frozen=True)
class JointLayout:
    """The actuated joints (ball or hinge, body order) of a skeleton and index tensors into joint_q / joint_qd
    (absolute indices). Tensors are named ``<what>_<where>``: ``ball_q_idx[k]`` holds the 4 joint_q columns of the
    k-th ball joint, ``ball_ids[k]`` its position among the actuated joints."""

    names: tuple[str | None, ...]  # None for a joint the MJCF leaves unnamed
    types: tuple[str, ...]
    body_ids: tuple[int, ...]  # body driven by each joint
    coord_start: tuple[int, ...]  # first joint_q column of each joint
    dof_start: tuple[int, ...]  # first joint_qd column of each joint
    num_coords: int  # length of joint_q, root included
    num_dofs: int  # length of joint_qd, root included
    ball_ids: torch.Tensor  # [n_ball] actuated-joint index of each ball joint
    hinge_ids: torch.Tensor  # [n_hinge]
    ball_q_idx: torch.Tensor  # [n_ball, 4] joint_q columns (xyzw)
    hinge_q_idx: torch.Tensor  # [n_hinge]
    ball_qd_idx: torch.Tensor  # [n_ball, 3] joint_qd columns
    hinge_qd_idx: torch.Tensor  # [n_hinge]

    @staticmethod
    def of(skeleton: Skeleton, device=None) -> JointLayout:
        """The layout of ``skeleton``'s actuated joints, read off its per-body joint types and offsets."""
        bodies = [b for b, t in enumerate(skeleton.joint_types) if t in ACTUATED]
        types = tuple(skeleton.joint_types[b] for b in bodies)
        balls = [j for j, t in enumerate(types) if t == BALL]
        hinges = [j for j, t in enumerate(types) if t == HINGE]
        q_start = [skeleton.coord_start[b] for b in bodies]
        qd_start = [skeleton.dof_start[b] for b in bodies]

        def long(x):
            return torch.tensor(x, dtype=torch.long, device=device)

        return JointLayout(
            names=tuple(skeleton.joint_names[b] for b in bodies),
            types=types,
            body_ids=tuple(bodies),
            coord_start=tuple(q_start),
            dof_start=tuple(qd_start),
            num_coords=skeleton.num_coords,
            num_dofs=skeleton.num_dofs,
            ball_ids=long(balls),
            hinge_ids=long(hinges),
            ball_q_idx=long([[q_start[j] + k for k in range(4)] for j in balls]).reshape(-1, 4),
            hinge_q_idx=long([q_start[j] for j in hinges]),
            ball_qd_idx=long([[qd_start[j] + k for k in range(3)] for j in balls]).reshape(-1, 3),
            hinge_qd_idx=long([qd_start[j] for j in hinges]),
        )

    @property
    def num_joints(self) -> int:
        """Actuated joints."""
        return len(self.types)

    @property
    def num_actuated_coords(self) -> int:
        """Length of a PD target vector and of a policy action: joint_q without the root."""
        return self.num_coords - ROOT_COORDS

    @property
    def num_actuated_dofs(self) -> int:
        """Length of per-DoF gains (kp, kd, torque limits): joint_qd without the root."""
        return self.num_dofs - ROOT_DOFS

    @property
    def dofs_per_joint(self) -> tuple[int, ...]:
        return tuple(JOINT_DOFS[t] for t in self.types)

    @property
    def device(self) -> torch.device:
        return self.ball_ids.device

    def index_of(self, name: str) -> int:
        return self.names.index(name)

    def to(self, device) -> JointLayout:
        return JointLayout(
            **{
                f.name: (v.to(device) if isinstance(v := getattr(self, f.name), torch.Tensor) else v)
                for f in fields(self)
            }
        )

    def scatter(self, ball_values: torch.Tensor, hinge_values: torch.Tensor) -> torch.Tensor:
        """Per-joint values [N, J] in joint order from ball [N, n_ball] and hinge [N, n_hinge] parts."""
        out = ball_values.new_empty(ball_values.shape[0], self.num_joints)
        out[:, self.ball_ids] = ball_values
        out[:, self.hinge_ids] = hinge_values.to(out.dtype)
        return out
