"""Batched rotation helpers on xyzw quaternions (z-up world), built on roma.

roma supplies the core algebra; this module adds only what DeepMimic needs on top of it (heading frames,
shortest-arc angles, axis-angle with the paper's (angle, axis) split) and fixes one convention: xyzw.
All functions broadcast over leading dimensions and are device-agnostic.
"""

from __future__ import annotations

import math

import roma
import torch

__all__ = [
    "quat_mul",
    "quat_conj",
    "quat_rotate",
    "quat_rotate_inv",
    "quat_normalize",
    "quat_identity",
    "quat_from_axis_angle",
    "quat_to_axis_angle",
    "quat_to_rotvec",
    "quat_from_rotvec",
    "quat_angle",
    "quat_diff_angle",
    "quat_slerp",
    "quat_canonical",
    "heading_angle",
    "heading_quat",
    "heading_quat_inv",
    "yup_to_zup_quat",
    "Y_UP_TO_Z_UP",
]


def quat_mul(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Hamilton product a*b (apply b first, then a)."""
    a, b = torch.broadcast_tensors(a, b)
    return roma.quat_product(a, b)


def quat_conj(q: torch.Tensor) -> torch.Tensor:
    return roma.quat_conjugation(q)


def quat_rotate(q: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
    """Rotate vectors v [..., 3] by unit quaternions q [..., 4]."""
    # Expanded form of q v q*: cheaper than two quaternion products.
    shape = torch.broadcast_shapes(q.shape[:-1], v.shape[:-1])
    qv = q[..., :3].expand(shape + (3,))
    w = q[..., 3:4].expand(shape + (1,))
    v = v.expand(shape + (3,))
    t = 2.0 * torch.cross(qv, v, dim=-1)
    return v + w * t + torch.cross(qv, t, dim=-1)


def quat_rotate_inv(q: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
    """Rotate vectors by the inverse of unit quaternions q."""
    return quat_rotate(quat_conj(q), v)


def quat_normalize(q: torch.Tensor) -> torch.Tensor:
    return roma.quat_normalize(q)


def quat_identity(*shape: int, device=None, dtype=torch.float32) -> torch.Tensor:
    q = torch.zeros(*shape, 4, device=device, dtype=dtype)
    q[..., 3] = 1.0
    return q


def quat_from_axis_angle(axis: torch.Tensor, angle: torch.Tensor) -> torch.Tensor:
    """Quaternion of a rotation by ``angle`` [...] about ``axis`` [..., 3] (normalized here; a zero axis
    gives the identity)."""
    norm = axis.norm(dim=-1, keepdim=True)
    unit = torch.where(norm > 1e-9, axis / norm.clamp_min(1e-9), torch.zeros_like(axis))
    half = 0.5 * angle.unsqueeze(-1)
    q = torch.cat([unit * torch.sin(half), torch.cos(half)], dim=-1)
    # A zero axis means "no rotation", whatever the angle.
    ident = torch.zeros_like(q)
    ident[..., 3] = 1.0
    return torch.where(norm > 1e-9, q, ident)


def quat_to_rotvec(q: torch.Tensor) -> torch.Tensor:
    """Rotation vector (axis * angle, angle in [0, pi]) of unit quaternions."""
    return roma.unitquat_to_rotvec(q)


def quat_from_rotvec(v: torch.Tensor) -> torch.Tensor:
    return roma.rotvec_to_unitquat(v)


def quat_to_axis_angle(q: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """(axis [..., 3], angle [...]) with angle in [0, pi]; the axis is +x for the identity."""
    rv = quat_to_rotvec(q)
    angle = rv.norm(dim=-1)
    default = torch.zeros_like(rv)
    default[..., 0] = 1.0
    axis = torch.where(angle.unsqueeze(-1) > 1e-9, rv / angle.clamp_min(1e-9).unsqueeze(-1), default)
    return axis, angle


def quat_angle(q: torch.Tensor) -> torch.Tensor:
    """Rotation angle in [0, pi] of unit quaternions (shortest arc: q and -q give the same angle)."""
    w = q[..., 3].abs().clamp(max=1.0)
    xyz = q[..., :3].norm(dim=-1)
    # atan2 keeps precision near 0 where acos(w) does not.
    return 2.0 * torch.atan2(xyz, w)


def quat_diff_angle(q0: torch.Tensor, q1: torch.Tensor) -> torch.Tensor:
    """Shortest-arc angle in [0, pi] between two orientations: the angle of q0^-1 q1."""
    return quat_angle(quat_mul(quat_conj(q0), q1))


def quat_slerp(q0: torch.Tensor, q1: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
    """Spherical interpolation along the shorter arc; ``t`` [...] broadcasts against q[..., 0].

    The weights are computed on the scalar angle only, which keeps this cheap for large batches.
    """
    dot = torch.linalg.vecdot(q0, q1)
    sign = torch.where(dot < 0, -1.0, 1.0).to(q0.dtype)
    cos_theta = (dot * sign).clamp(max=1.0)
    theta = torch.acos(cos_theta)
    sin_theta = torch.sin(theta)
    # Below ~1e-4 rad, lerp weights are exact to float precision and avoid 0/0.
    small = sin_theta < 1e-4
    inv_sin = 1.0 / torch.where(small, torch.ones_like(sin_theta), sin_theta)
    w0 = torch.where(small, 1.0 - t, torch.sin((1.0 - t) * theta) * inv_sin)
    w1 = torch.where(small, t, torch.sin(t * theta) * inv_sin) * sign
    return torch.addcmul(w0[..., None] * q0, w1[..., None], q1)


def quat_canonical(q: torch.Tensor) -> torch.Tensor:
    """The representative with w >= 0 (DeepMimic's observation convention)."""
    return torch.where(q[..., 3:4] < 0, -q, q)


def heading_angle(q: torch.Tensor) -> torch.Tensor:
    """Yaw of the body's +x axis projected on the ground plane (z-up): the character's heading."""
    fwd = torch.zeros(q.shape[:-1] + (3,), device=q.device, dtype=q.dtype)
    fwd[..., 0] = 1.0
    fwd = quat_rotate(q, fwd)
    return torch.atan2(fwd[..., 1], fwd[..., 0])


def heading_quat(q: torch.Tensor) -> torch.Tensor:
    """Rotation about +z by the heading of q."""
    half = 0.5 * heading_angle(q)
    zeros = torch.zeros_like(half)
    return torch.stack([zeros, zeros, torch.sin(half), torch.cos(half)], dim=-1)


def heading_quat_inv(q: torch.Tensor) -> torch.Tensor:
    """Rotation that takes world vectors into the heading frame of q."""
    return quat_conj(heading_quat(q))


# y-up -> z-up: rotation by +90 deg about x, so (x, y, z) -> (x, -z, y).
Y_UP_TO_Z_UP = torch.tensor([math.sin(math.pi / 4), 0.0, 0.0, math.cos(math.pi / 4)], dtype=torch.float64)


def yup_to_zup_quat(q: torch.Tensor) -> torch.Tensor:
    """Re-express an orientation authored in a y-up frame in the z-up frame: R q R^-1.

    Conjugating (rather than left-multiplying) keeps local joint frames aligned with the converted world, so
    the identity pose of a y-up skeleton stays the identity pose after conversion.
    """
    r = Y_UP_TO_Z_UP.to(device=q.device, dtype=q.dtype).expand_as(q)
    return quat_mul(quat_mul(r, q), quat_conj(r))
