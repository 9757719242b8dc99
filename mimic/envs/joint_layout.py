"""Where each joint of a character lives inside ``joint_q`` / ``joint_qd`` (Newton's layout, see
``mimic.motion.state.CharacterState``), as index tensors built once so that the math modules gather whole
batches without Python loops.

Layout: a free root ``[p(3), q_xyzw(4)]`` / ``[v(3), w(3)]``, then per actuated joint in tree (MJCF) order a
ball's quaternion (4 coords, 3 dofs) or a hinge's angle (1 coord, 1 dof).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Sequence

import torch

from mimic.motion.skeleton import JOINT_COORDS, JOINT_DOFS, ROOT_COORDS, ROOT_DOFS

_ACTUATED = ("ball", "hinge")


@dataclass(frozen=True)
class JointLayout:
    """Index tensors for the non-root joints of one character (all indices absolute into joint_q/joint_qd).

    Attributes are named ``<what>_<where>``: e.g. ``ball_q_idx[k]`` holds the 4 joint_q columns of the k-th
    ball joint, ``ball_ids[k]`` its position in the joint list.
    """

    types: tuple[str, ...]
    names: tuple[str, ...]
    ball_ids: torch.Tensor  # [n_ball] joint index of each ball joint
    hinge_ids: torch.Tensor  # [n_hinge]
    ball_q_idx: torch.Tensor  # [n_ball, 4] joint_q columns (xyzw)
    hinge_q_idx: torch.Tensor  # [n_hinge]
    ball_qd_idx: torch.Tensor  # [n_ball, 3] joint_qd columns
    hinge_qd_idx: torch.Tensor  # [n_hinge]

    @staticmethod
    def from_types(types: Sequence[str], names: Sequence[str] | None = None, device=None) -> "JointLayout":
        """``types``: "ball" or "hinge" per joint in MJCF order; ``names`` default to ``joint<i>``."""
        types = tuple(types)
        bad = [t for t in types if t not in _ACTUATED]
        if bad:
            raise ValueError(f"unknown joint types {bad}; expected 'ball' or 'hinge'")
        names = tuple(names) if names is not None else tuple(f"joint{i}" for i in range(len(types)))
        if len(names) != len(types):
            raise ValueError(f"{len(names)} joint names for {len(types)} joint types")
        q_at, qd_at = ROOT_COORDS, ROOT_DOFS
        q_start, qd_start = [], []
        for t in types:
            q_start.append(q_at)
            qd_start.append(qd_at)
            q_at += JOINT_COORDS[t]
            qd_at += JOINT_DOFS[t]
        balls = [j for j, t in enumerate(types) if t == "ball"]
        hinges = [j for j, t in enumerate(types) if t == "hinge"]

        def long(x):
            return torch.tensor(x, dtype=torch.long, device=device)

        return JointLayout(
            types=types,
            names=names,
            ball_ids=long(balls),
            hinge_ids=long(hinges),
            ball_q_idx=long([[q_start[j] + k for k in range(4)] for j in balls]).reshape(-1, 4),
            hinge_q_idx=long([q_start[j] for j in hinges]),
            ball_qd_idx=long([[qd_start[j] + k for k in range(3)] for j in balls]).reshape(-1, 3),
            hinge_qd_idx=long([qd_start[j] for j in hinges]),
        )

    @property
    def num_joints(self) -> int:
        return len(self.types)

    @property
    def num_coords(self) -> int:
        """Length of joint_q, root included."""
        return ROOT_COORDS + sum(JOINT_COORDS[t] for t in self.types)

    @property
    def num_dofs(self) -> int:
        """Length of joint_qd, root included."""
        return ROOT_DOFS + sum(JOINT_DOFS[t] for t in self.types)

    @property
    def device(self) -> torch.device:
        return self.ball_ids.device

    def index_of(self, name: str) -> int:
        return self.names.index(name)

    def to(self, device) -> "JointLayout":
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
