"""The kinematic state of a batch of characters, shared by the motion library (reference) and the simulator
(simulated), so that rewards and observations compare like with like."""

from __future__ import annotations

from dataclasses import dataclass, fields

import torch


@dataclass
class CharacterState:
    """Full kinematic state of N characters with B bodies (see ``mimic.motion`` for conventions).

    ``joint_q`` / ``joint_qd`` use Newton's coordinate layout for the character: free root
    ``[p(3), q_xyzw(4)]`` then, per joint in tree order, a ball's quaternion (4) or a hinge's angle (1);
    velocities ``[v_com_world(3), w_world(3)]`` then a ball's angular velocity in its parent frame (3) or a
    hinge's rate (1). Positions are env-local (the env origin is subtracted).
    """

    root_pos: torch.Tensor  # [N, 3] root body origin
    root_rot: torch.Tensor  # [N, 4] xyzw
    root_lin_vel: torch.Tensor  # [N, 3] root body COM velocity, world frame
    root_ang_vel: torch.Tensor  # [N, 3] world frame
    joint_q: torch.Tensor  # [N, n_coords]
    joint_qd: torch.Tensor  # [N, n_dofs]
    body_pos: torch.Tensor  # [N, B, 3] body origins
    body_rot: torch.Tensor  # [N, B, 4] xyzw
    body_lin_vel: torch.Tensor  # [N, B, 3] body COM velocities
    body_ang_vel: torch.Tensor  # [N, B, 3]
    com_pos: torch.Tensor  # [N, 3] whole-character centre of mass
    com_vel: torch.Tensor  # [N, 3]

    @property
    def batch_size(self) -> int:
        return self.root_pos.shape[0]

    def index(self, idx) -> CharacterState:
        return CharacterState(**{f.name: getattr(self, f.name)[idx] for f in fields(self)})

    def assign_rows(self, idx, other: CharacterState) -> None:
        """Write ``other``'s characters into rows ``idx`` of every field, in place."""
        for f in fields(self):
            getattr(self, f.name)[idx] = getattr(other, f.name)

    def to(self, device) -> CharacterState:
        return CharacterState(**{f.name: getattr(self, f.name).to(device) for f in fields(self)})

    def clone(self) -> CharacterState:
        return CharacterState(**{f.name: getattr(self, f.name).clone() for f in fields(self)})

    def is_finite(self) -> torch.Tensor:
        """[N] bool: every field of that character is finite."""
        ok = torch.ones(self.batch_size, dtype=torch.bool, device=self.root_pos.device)
        for f in fields(self):
            t = getattr(self, f.name)
            ok &= torch.isfinite(t.reshape(self.batch_size, -1)).all(dim=1)
        return ok
