"""The reference follows the character: at each new cycle of a looping clip the reference's horizontal root is
set onto the simulated character's (DeepMimic's released ``sync_char_root_pos``), and optionally its heading
turned to the character's (``sync_char_root_rot``, off in the release).

Without it a looping clip's reference walks on by the clip's own cycle displacement, wherever the character has
got to, so every world-frame term (the root position, the paper's end effectors and COM) measures drift
accumulated over all earlier cycles instead of how well this cycle is tracked.

The sync is kept per env as a planar rigid motion of the reference, p -> R_z(yaw) p + offset (offset horizontal),
applied to every sample of the motion library before it is compared with the character. It is the identity after
a reset (the character starts on the reference), and is composed anew at each cycle boundary; the joints'
local rotations, the root's height and the clip's phase never change.
"""

from __future__ import annotations

import torch

from mimic.motion.rotations import heading_angle, quat_mul, quat_rotate
from mimic.motion.state import CharacterState

__all__ = ["yaw_quat", "planar_moved", "new_cycle", "ReferenceRootSync"]


def yaw_quat(yaw: torch.Tensor) -> torch.Tensor:
    """[..., 4] xyzw quaternions of rotations by ``yaw`` [...] rad about +z."""
    half = 0.5 * yaw
    zero = torch.zeros_like(half)
    return torch.stack([zero, zero, torch.sin(half), torch.cos(half)], dim=-1)


def planar_moved(state: CharacterState, offset: torch.Tensor, yaw: torch.Tensor | None = None) -> CharacterState:
    """``state`` moved by p -> R_z(yaw) p + offset: positions rotated and shifted, world rotations and world
    velocities rotated (``yaw`` None: a pure shift, which leaves them as they are); joint-local coordinates are
    untouched. ``offset`` [N, 3], ``yaw`` [N]."""
    if yaw is None:
        body_pos = state.body_pos + offset[:, None]
        com_pos = state.com_pos + offset
        joint_q = state.joint_q.clone()
        joint_q[:, 0:3] = state.root_pos + offset
        return CharacterState(
            root_pos=joint_q[:, 0:3], root_rot=joint_q[:, 3:7], root_lin_vel=state.root_lin_vel,
            root_ang_vel=state.root_ang_vel, joint_q=joint_q, joint_qd=state.joint_qd, body_pos=body_pos,
            body_rot=state.body_rot, body_lin_vel=state.body_lin_vel, body_ang_vel=state.body_ang_vel,
            com_pos=com_pos, com_vel=state.com_vel)
    turn = yaw_quat(yaw).to(state.root_rot.dtype)
    per_body = turn[:, None]
    joint_q, joint_qd = state.joint_q.clone(), state.joint_qd.clone()
    joint_q[:, 0:3] = quat_rotate(turn, state.root_pos) + offset
    joint_q[:, 3:7] = quat_mul(turn, state.root_rot)
    joint_qd[:, 0:3] = quat_rotate(turn, state.root_lin_vel)
    joint_qd[:, 3:6] = quat_rotate(turn, state.root_ang_vel)
    return CharacterState(
        root_pos=joint_q[:, 0:3], root_rot=joint_q[:, 3:7], root_lin_vel=joint_qd[:, 0:3],
        root_ang_vel=joint_qd[:, 3:6], joint_q=joint_q, joint_qd=joint_qd,
        body_pos=quat_rotate(per_body, state.body_pos) + offset[:, None],
        body_rot=quat_mul(per_body, state.body_rot),
        body_lin_vel=quat_rotate(per_body, state.body_lin_vel),
        body_ang_vel=quat_rotate(per_body, state.body_ang_vel),
        com_pos=quat_rotate(turn, state.com_pos) + offset,
        com_vel=quat_rotate(turn, state.com_vel))


def _wrapped(angle: torch.Tensor) -> torch.Tensor:
    """``angle`` in [-pi, pi)."""
    return torch.remainder(angle + torch.pi, 2 * torch.pi) - torch.pi


def new_cycle(durations: torch.Tensor, loop: torch.Tensor, time_before: torch.Tensor,
              time_after: torch.Tensor) -> torch.Tensor:
    """[N] bool: a looping clip (per env: its ``durations`` [N] s and ``loop`` [N] flags) crossed into a new cycle
    between clip times ``time_before`` and ``time_after`` [N] s."""
    before = torch.floor(time_before / durations)
    after = torch.floor(time_after / durations)
    return loop & (after > before)


class ReferenceRootSync:
    """Each env's planar motion of its reference (see the module docstring), on ``device``.

    ``position``: sync the horizontal root position at each new cycle; ``rotation``: also turn the reference's
    heading onto the character's. With neither the reference is never moved."""

    def __init__(self, num_envs: int, device, *, position: bool, rotation: bool):
        self.position, self.rotation = bool(position), bool(rotation)
        self.offset = torch.zeros(num_envs, 3, device=device)
        self.yaw = torch.zeros(num_envs, device=device) if self.rotation else None

    @property
    def enabled(self) -> bool:
        return self.position or self.rotation

    def reset(self, env_ids: torch.Tensor) -> None:
        """Envs ``env_ids`` start on their reference: the identity."""
        self.offset[env_ids] = 0.0
        if self.yaw is not None:
            self.yaw[env_ids] = 0.0

    def apply(self, ref: CharacterState, rows: torch.Tensor | None = None) -> CharacterState:
        """The library's reference ``ref`` as it stands for each env (``rows``: the env of each of ref's rows;
        None: one row per env, in order)."""
        if not self.enabled:
            return ref
        offset = self.offset if rows is None else self.offset[rows]
        yaw = None if self.yaw is None else (self.yaw if rows is None else self.yaw[rows])
        return planar_moved(ref, offset, yaw)

    def sync(self, due: torch.Tensor, character: CharacterState, ref: CharacterState) -> None:
        """Move the reference of the envs where ``due`` [N] is true onto the simulated ``character``: its
        horizontal root onto the character's, and with ``rotation`` its heading onto the character's (turning
        about its own root). ``ref``: the library's sample at the envs' current time, before :meth:`apply`."""
        if not self.enabled:
            return
        moved = self.apply(ref)
        root = moved.root_pos
        offset = self.offset
        if self.rotation:
            turn = _wrapped(heading_angle(character.root_rot) - heading_angle(moved.root_rot))
            turn = torch.where(due, turn, torch.zeros_like(turn))
            offset = quat_rotate(yaw_quat(turn), offset - root) + root
            self.yaw.copy_(_wrapped(self.yaw + turn))
        if self.position:
            shift = torch.zeros_like(offset)
            shift[:, 0:2] = character.root_pos[:, 0:2] - root[:, 0:2]
            offset = offset + torch.where(due[:, None], shift, torch.zeros_like(shift))
        self.offset.copy_(torch.where(due[:, None], offset, self.offset))

    def state(self) -> dict[str, torch.Tensor]:
        out = {"offset": self.offset.clone()}
        if self.yaw is not None:
            out["yaw"] = self.yaw.clone()
        return out

    def load_state(self, state: dict[str, torch.Tensor]) -> None:
        """From :meth:`state` (a checkpoint); keys it lacks (a checkpoint from before the sync) mean the identity."""
        self.offset.copy_(state.get("offset", torch.zeros_like(self.offset)).to(self.offset))
        if self.yaw is not None:
            self.yaw.copy_(state.get("yaw", torch.zeros_like(self.yaw)).to(self.yaw))
