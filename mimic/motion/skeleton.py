"""A character's joint tree, read from its MJCF, and batched forward kinematics in torch.

The Skeleton is the one description of a character's structure that the reference (motion library) and the
simulation both use: bodies, parents, rest offsets, masses and COMs as MuJoCo's compiler reads them from the MJCF,
each body's joint type and its offsets into joint_q / joint_qd (the layout of :mod:`mimic.motion.joint_layout`:
a free root ``[p(3), q(4)]``, then per body in tree order a ball joint's quaternion (4 coords, 3 DoFs), a hinge's
angle (1, 1) or nothing for a welded body), and the :class:`JointLayout` of its actuated joints.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np
import torch

from mimic.motion import rotations as rot
from mimic.motion.joint_layout import BALL, FIXED, FREE, HINGE, JOINT_COORDS, JOINT_DOFS, JointLayout

__all__ = ["Skeleton", "SkeletonError", "FREE", "BALL", "HINGE", "FIXED"]


class SkeletonError(ValueError):
    """The MJCF describes a tree this library cannot simulate as a DeepMimic character."""


@dataclass(frozen=True)
class Skeleton:
    body_names: tuple[str, ...]
    joint_names: tuple[str | None, ...]  # per body: its joint's name (None for a welded body)
    parents: tuple[int, ...]  # -1 for the root
    joint_types: tuple[str, ...]  # per body: free (root only), ball, hinge or fixed
    local_pos: torch.Tensor  # [B, 3] body origin in the parent body frame
    local_rot: torch.Tensor  # [B, 4] body frame in the parent frame at the zero pose
    hinge_axis: torch.Tensor  # [B, 3] hinge axis in the body frame (zeros for other joints)
    body_mass: torch.Tensor  # [B]
    body_com: torch.Tensor  # [B, 3] centre of mass in the body frame
    coord_start: tuple[int, ...]  # per body, index into joint_q
    dof_start: tuple[int, ...]  # per body, index into joint_qd

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_mjcf(cls, path: str | Path) -> Skeleton:
        import mujoco  # only needed to parse; FK itself is pure torch

        path = Path(path)
        try:
            model = mujoco.MjModel.from_xml_path(str(path))
        except Exception as exc:  # mujoco raises ValueError with the XML problem
            raise SkeletonError(f"{path}: MuJoCo could not load the MJCF: {exc}") from exc
        return cls.from_mujoco(model, source=str(path))

    @classmethod
    def from_mujoco(cls, model, source: str = "<model>") -> Skeleton:
        import mujoco

        names, joint_names, parents, types = [], [], [], []
        pos, quat, axes, mass, com = [], [], [], [], []
        # MuJoCo body 0 is the world; a character is bodies 1..nbody-1 with body 1 its root.
        for b in range(1, model.nbody):
            name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b)
            if not name:
                raise SkeletonError(f"{source}: body {b} has no name; every body needs one")
            njnt = int(model.body_jntnum[b])
            jname = None
            parent = int(model.body_parentid[b]) - 1
            if njnt == 0:
                jtype, axis = FIXED, np.zeros(3)
            elif njnt == 1:
                j = int(model.body_jntadr[b])
                jt = int(model.jnt_type[j])
                jtype = {
                    int(mujoco.mjtJoint.mjJNT_FREE): FREE,
                    int(mujoco.mjtJoint.mjJNT_BALL): BALL,
                    int(mujoco.mjtJoint.mjJNT_HINGE): HINGE,
                }.get(jt)
                if jtype is None:
                    raise SkeletonError(f"{source}: body '{name}' has a slide joint; only free/ball/hinge are "
                                        "supported")
                jname = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) or None  # configs need names, FK not
                if np.abs(model.jnt_pos[j]).max() > 1e-9:
                    raise SkeletonError(f"{source}: joint of body '{name}' is not at its body origin (pos must be "
                                        "0 0 0)")
                axis = model.jnt_axis[j].copy() if jtype == HINGE else np.zeros(3)
            else:
                raise SkeletonError(f"{source}: body '{name}' has {njnt} joints; one joint per body is supported")
            if (jtype == FREE) != (b == 1):
                raise SkeletonError(f"{source}: the free joint must be on the root body (body '{name}')")
            if b > 1 and parent < 0:
                raise SkeletonError(f"{source}: body '{name}' is a second root; one character per MJCF")
            names.append(name)
            joint_names.append(jname)
            parents.append(parent)
            types.append(jtype)
            pos.append(model.body_pos[b])
            w, x, y, z = model.body_quat[b]
            quat.append([x, y, z, w])
            axes.append(axis)
            mass.append(model.body_mass[b])
            com.append(model.body_ipos[b])
        coord_start, dof_start, c, d = [], [], 0, 0
        for t in types:
            coord_start.append(c)
            dof_start.append(d)
            c += JOINT_COORDS[t]
            d += JOINT_DOFS[t]
        f32 = lambda a: torch.tensor(np.asarray(a), dtype=torch.float32)  # noqa: E731
        return cls(
            body_names=tuple(names),
            joint_names=tuple(joint_names),
            parents=tuple(parents),
            joint_types=tuple(types),
            local_pos=f32(pos),
            local_rot=f32(quat),
            hinge_axis=f32(axes),
            body_mass=f32(mass),
            body_com=f32(com),
            coord_start=tuple(coord_start),
            dof_start=tuple(dof_start),
        )

    # ------------------------------------------------------------------ sizes and lookups
    @property
    def num_bodies(self) -> int:
        return len(self.body_names)

    @property
    def num_coords(self) -> int:
        return sum(JOINT_COORDS[t] for t in self.joint_types)

    @property
    def num_dofs(self) -> int:
        return sum(JOINT_DOFS[t] for t in self.joint_types)

    @property
    def total_mass(self) -> float:
        return float(self.body_mass.sum())

    @functools.cached_property
    def layout(self) -> JointLayout:
        """The actuated joints' layout, its index tensors on the skeleton's device."""
        return JointLayout.of(self, device=self.local_pos.device)

    def body_index(self, name: str) -> int:
        try:
            return self.body_names.index(name)
        except ValueError:
            raise KeyError(f"no body '{name}' in the skeleton; bodies: {', '.join(self.body_names)}") from None

    def to(self, device) -> Skeleton:
        kw = {f.name: getattr(self, f.name) for f in fields(self)}  # not the cached layout: rebuilt on the device
        return Skeleton(**{k: (v.to(device) if isinstance(v, torch.Tensor) else v) for k, v in kw.items()})

    # ------------------------------------------------------------------ kinematics
    def local_rotations(self, joint_q: torch.Tensor) -> torch.Tensor:
        """[N, B, 4] rotation of each body's joint (identity for welded bodies; the root's world rotation)."""
        n = joint_q.shape[0]
        out = rot.quat_identity(n, self.num_bodies, device=joint_q.device, dtype=joint_q.dtype)
        for b, t in enumerate(self.joint_types):
            s = self.coord_start[b]
            if t == FREE:
                out[:, b] = joint_q[:, 3:7]
            elif t == BALL:
                out[:, b] = joint_q[:, s : s + 4]
            elif t == HINGE:
                axis = self.hinge_axis[b].to(joint_q).expand(n, 3)
                out[:, b] = rot.quat_from_axis_angle(axis, joint_q[:, s])
        return out

    def forward_kinematics(self, joint_q: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """World body origins [N, B, 3] and rotations [N, B, 4] from joint coordinates [N, num_coords]."""
        return self.forward_kinematics_local(joint_q[:, 0:3], self.local_rotations(joint_q))

    def forward_kinematics_local(
        self, root_pos: torch.Tensor, local_rot: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """FK from the root position [N, 3] and per-body joint rotations [N, B, 4] (root: world rotation)."""
        offs = self.local_pos.to(root_pos)
        rest = self.local_rot.to(root_pos)
        pos = [None] * self.num_bodies
        wrot = [None] * self.num_bodies
        for b, p in enumerate(self.parents):
            if p < 0:
                # A free joint's coordinates are the root's world pose (MJCF body pos/quat only seed qpos0).
                pos[b] = root_pos
                wrot[b] = local_rot[:, b]
            else:
                pos[b] = pos[p] + rot.quat_rotate(wrot[p], offs[b])
                wrot[b] = rot.quat_mul(wrot[p], rot.quat_mul(rest[b], local_rot[:, b]))
        return torch.stack(pos, dim=1), torch.stack(wrot, dim=1)

    def body_com_world(self, body_pos: torch.Tensor, body_rot: torch.Tensor) -> torch.Tensor:
        """[N, B, 3] world position of each body's centre of mass."""
        return body_pos + rot.quat_rotate(body_rot, self.body_com.to(body_pos))

    def center_of_mass(self, body_pos: torch.Tensor, body_rot: torch.Tensor) -> torch.Tensor:
        """[N, 3] whole-character centre of mass from body origins [N, B, 3] and rotations [N, B, 4]."""
        m = self.body_mass.to(body_pos)
        return (self.body_com_world(body_pos, body_rot) * m[:, None]).sum(1) / m.sum()

    def center_of_mass_velocity(self, body_com_vel: torch.Tensor) -> torch.Tensor:
        """[N, 3] whole-character COM velocity from the bodies' COM velocities [N, B, 3]."""
        m = self.body_mass.to(body_com_vel)
        return (body_com_vel * m[:, None]).sum(1) / m.sum()
