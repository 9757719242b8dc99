"""Retargeting a clip authored for one character onto another whose joints share names, rest frames and hinge
axes (the humanoid3d clips onto Atlas): the local joint rotations are copied, the root path is scaled by the
leg-length ratio, joint angles are clamped into the target's limits and the root height is corrected so the
target's soles touch the floor whenever the source's feet do.

Pipeline (:func:`retarget_clip`), all on joint coordinates in :mod:`mimic.motion.skeleton`'s layout:

1. copy the root rotation and every mapped joint's local rotation / hinge angle (valid because both skeletons have
   identity rest frames and equal hinge axes, which :func:`check_compatible` verifies);
2. scale the root path: the hip centre (midpoint of the hip joints) of the target follows the source's, times
   ``leg ratio = target hip-to-sole / source hip-to-sole`` in all three axes, which scales the stride and the
   pelvis height alike;
3. clamp hinges into the target MJCF's ranges and ball rotation angles below optional per-joint caps;
4. detect foot contacts in the source clip (lowest sole point near the floor and nearly still),
   then shift the target root vertically: at contact frames so the lowest contacting sole is at z = 0, in between
   interpolated over time, smoothed with a Gaussian, and finally lifted (smoothly) wherever a sole would still be
   below the floor, at a frame or between two: the soles are also checked on a sub-frame grid of the motion as
   the motion library plays it (slerped rotations, lerped root; a fast backflip's interpolated foot swings up to
   15 mm lower than at either frame), and the per-frame lift is chosen so that its interpolation clears them.

Looping clips are treated as periodic (their last frame is the first frame of the next cycle) so the correction
keeps the loop closed. :func:`format_clip` writes a :class:`MotionClip` back to DeepMimic's JSON, inverting the
loader's conversions, so a retargeted clip is an ordinary clip file.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from mimic.motion import rotations as rot
from mimic.motion.clip import BALL, HINGE, ClipLayout, MotionClip
from mimic.motion.library import InterpolatedPose, frames_joint_q
from mimic.motion.skeleton import Skeleton

__all__ = [
    "RetargetError",
    "RetargetSettings",
    "RetargetKinematics",
    "RetargetResult",
    "load_kinematics",
    "check_compatible",
    "box_sole_points",
    "sole_positions",
    "lowest_sole",
    "rest_fk",
    "hip_center_offset",
    "leg_length",
    "scale_root_path",
    "clamp_ball_angles",
    "detect_contacts",
    "gaussian_smooth",
    "interpolate_gaps",
    "floor_offset",
    "interval_sole_heights",
    "clip_from_joint_q",
    "clip_joint_bodies",
    "clamp_joint_limits",
    "put_feet_on_floor",
    "retarget_clip",
    "format_clip",
    "write_clip",
]


class RetargetError(ValueError):
    """Skeletons or settings that the joint-copy retargeting cannot handle."""


@dataclass(frozen=True)
class RetargetSettings:
    """How to retarget (``retarget:`` in a character YAML). Body names are shared by source and target.

    Attributes:
        feet: foot bodies (their box geoms' undersides are the soles), e.g. ``("right_ankle", "left_ankle")``.
        hips: hip bodies; their midpoint is the point whose path is scaled, their height above the soles the leg.
        contact_height: a source foot is in contact while its lowest sole point is below this height [m]...
        contact_speed: ...and that point moves slower than this [m/s] (horizontal speed).
        smooth_time: standard deviation of the Gaussian that smooths the root height correction [s].
        ball_max_angle: optional cap [rad] on the rotation angle of named ball joints of the target.
        floor_substeps: each frame interval is checked for soles below the floor at this many equal steps (its
            interior points; 32 on the 16 frames/s backflip is one check per 2 ms).
    """

    feet: tuple[str, ...]
    hips: tuple[str, ...]
    contact_height: float = 0.02
    contact_speed: float = 1.0
    smooth_time: float = 0.05
    ball_max_angle: Mapping[str, float] = field(default_factory=dict)
    floor_substeps: int = 32

    def __post_init__(self):
        object.__setattr__(self, "feet", tuple(self.feet))
        object.__setattr__(self, "hips", tuple(self.hips))
        object.__setattr__(self, "ball_max_angle", dict(self.ball_max_angle))
        if not self.feet or not self.hips:
            raise RetargetError("RetargetSettings needs at least one foot and one hip body")
        for key in ("contact_height", "contact_speed", "smooth_time"):
            if not float(getattr(self, key)) > 0.0:
                raise RetargetError(f"RetargetSettings.{key} must be > 0, got {getattr(self, key)}")
        if int(self.floor_substeps) < 1:
            raise RetargetError(f"RetargetSettings.floor_substeps must be >= 1, got {self.floor_substeps}")


@dataclass(frozen=True)
class RetargetKinematics:
    """What retargeting needs of one character: its skeleton, its soles and its hinge ranges."""

    skeleton: Skeleton
    foot_ids: tuple[int, ...]  # body index of each foot, in RetargetSettings.feet order
    sole_points: torch.Tensor  # [K, P, 3] candidate lowest points of each foot, in the foot's body frame
    hinge_range: dict[str, tuple[float, float]]  # limited hinges of the MJCF: body name -> (lo, hi) rad
    ball_range: dict[str, float]  # limited ball joints of the MJCF: body name -> max angle rad


@dataclass(frozen=True)
class RetargetResult:
    clip: MotionClip  # the retargeted clip (target layout, mimic conventions)
    joint_q: torch.Tensor  # [F, C] the target's joint coordinates per frame (float64)
    contacts: torch.Tensor  # [F, K] bool, source feet in contact
    sole_height: torch.Tensor  # [F, K] lowest sole point of each target foot after the correction [m]
    sole_height_between: torch.Tensor  # [F-1, S-1] lowest sole point of either foot inside each frame interval,
    #                                    at fractions 1/S .. (S-1)/S (S = floor_substeps), after the correction [m]
    height_offset: torch.Tensor  # [F] root height correction that was added [m]
    leg_ratio: float


# ---------------------------------------------------------------------------------------------------------
# Characters


def box_sole_points(model, body_name: str) -> np.ndarray:
    """[8 n_box, 3] corners of the box geoms of a body, in its frame: whatever the foot's orientation, its lowest
    point is one of them. mujoco ``model`` (MjModel)."""
    import mujoco

    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body_name)
    if body < 0:
        raise RetargetError(f"no body '{body_name}' in the MJCF")
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=np.float64)
    corners = []
    for g in range(model.ngeom):
        if model.geom_bodyid[g] != body or model.geom_type[g] != mujoco.mjtGeom.mjGEOM_BOX:
            continue
        w, x, y, z = model.geom_quat[g]
        local = torch.tensor(signs * model.geom_size[g])
        q = torch.tensor([x, y, z, w], dtype=torch.float64).expand(8, 4)
        corners.append(model.geom_pos[g] + rot.quat_rotate(q, local).numpy())
    if not corners:
        raise RetargetError(f"foot body '{body_name}' has no box geom to stand on")
    return np.concatenate(corners)


def load_kinematics(mjcf_path: str | Path, feet: Sequence[str]) -> RetargetKinematics:
    import mujoco

    model = mujoco.MjModel.from_xml_path(str(mjcf_path))
    skeleton = Skeleton.from_mujoco(model, source=str(mjcf_path))
    soles = [box_sole_points(model, foot) for foot in feet]
    if len({s.shape for s in soles}) != 1:
        raise RetargetError(f"{mjcf_path}: the feet {list(feet)} must have the same number of box geoms")
    hinge_range, ball_range = {}, {}
    for j in range(model.njnt):
        if not model.jnt_limited[j]:
            continue
        body = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, int(model.jnt_bodyid[j]))
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE:
            hinge_range[body] = (float(model.jnt_range[j, 0]), float(model.jnt_range[j, 1]))
        elif model.jnt_type[j] == mujoco.mjtJoint.mjJNT_BALL:
            ball_range[body] = float(model.jnt_range[j, 1])  # MuJoCo: a ball's range is (0, max angle)
    return RetargetKinematics(
        skeleton=skeleton,
        foot_ids=tuple(skeleton.body_index(f) for f in feet),
        sole_points=torch.tensor(np.stack(soles)),
        hinge_range=hinge_range,
        ball_range=ball_range,
    )


def check_compatible(source: Skeleton, target: Skeleton, pairs: Sequence[tuple[str, str]]) -> None:
    """Copying local rotations is only a retargeting if the joints mean the same thing on both skeletons:
    same type, identity rest frames, same hinge axis. ``pairs``: (source body, target body) driven by one clip
    joint."""
    for src_name, dst_name in pairs:
        name = dst_name
        s, t = source.body_index(src_name), target.body_index(dst_name)
        if source.joint_types[s] != target.joint_types[t]:
            raise RetargetError(
                f"joint '{name}' is a {source.joint_types[s]} on the source and a {target.joint_types[t]} on the target"
            )
        for sk, b, which in ((source, s, "source"), (target, t, "target")):
            if rot.quat_angle(sk.local_rot[b].double()) > 1e-6:
                raise RetargetError(f"body '{name}' of the {which} skeleton has a rotated rest frame")
        if not torch.allclose(source.hinge_axis[s], target.hinge_axis[t], atol=1e-6):
            raise RetargetError(
                f"hinge '{name}': axis {source.hinge_axis[s].tolist()} on the source, "
                f"{target.hinge_axis[t].tolist()} on the target"
            )


# ---------------------------------------------------------------------------------------------------------
# Kinematic measures (pure, batched over frames)


def sole_positions(body_pos: torch.Tensor, body_rot: torch.Tensor, foot_ids: Sequence[int],
                   sole_points: torch.Tensor) -> torch.Tensor:
    """[F, K, P, 3] world positions of the sole points of each foot from FK ``body_pos/rot`` [F, B, 3|4]."""
    ids = list(foot_ids)
    pos, q = body_pos[:, ids, None], body_rot[:, ids, None]
    return pos + rot.quat_rotate(q, sole_points.to(body_pos))


def lowest_sole(soles: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """(height [F, K], index [F, K] of the point) of the lowest sole point of each foot, soles [F, K, P, 3]."""
    return soles[..., 2].min(dim=-1)


def rest_fk(skeleton: Skeleton) -> tuple[torch.Tensor, torch.Tensor]:
    """Body positions [1, B, 3] and rotations [1, B, 4] (float64) at the zero pose, root at the origin."""
    q = torch.zeros(1, skeleton.num_coords, dtype=torch.float64)
    q[0, 6] = 1.0
    for b, t in enumerate(skeleton.joint_types):
        if t == "ball":
            q[0, skeleton.coord_start[b] + 3] = 1.0
    return skeleton.forward_kinematics(q)


def hip_center_offset(skeleton: Skeleton, hips: Sequence[str]) -> torch.Tensor:
    """[3] midpoint of the hip joints in the root frame (rest pose, so it is fixed in the root body)."""
    pos, _ = rest_fk(skeleton)
    return pos[0, [skeleton.body_index(h) for h in hips]].mean(0)


def leg_length(kin: RetargetKinematics, hips: Sequence[str]) -> float:
    """Rest-pose height of the hip centre above the lowest sole point [m]."""
    pos, body_rot = rest_fk(kin.skeleton)
    sole_z, _ = lowest_sole(sole_positions(pos, body_rot, kin.foot_ids, kin.sole_points))
    return float(hip_center_offset(kin.skeleton, hips)[2] - sole_z.min())


def scale_root_path(root_pos: torch.Tensor, root_rot: torch.Tensor, source_hip: torch.Tensor,
                    target_hip: torch.Tensor, ratio: float) -> torch.Tensor:
    """[F, 3] target root positions whose hip centre is the source's hip centre scaled by ``ratio`` about the
    world origin (stride, lateral sway and height alike). ``source_hip`` / ``target_hip`` [3]: hip centre in the
    root frame of each skeleton; ``root_rot`` [F, 4] is shared."""
    hip_world = root_pos + rot.quat_rotate(root_rot, source_hip.to(root_pos))
    return ratio * hip_world - rot.quat_rotate(root_rot, target_hip.to(root_pos))


def clamp_ball_angles(q: torch.Tensor, max_angle: torch.Tensor) -> torch.Tensor:
    """Unit quaternions [..., 4] with their rotation angle capped at ``max_angle`` [...] (same axis)."""
    axis, angle = rot.quat_to_axis_angle(q)
    capped = rot.quat_from_axis_angle(axis, torch.minimum(angle, max_angle.to(angle)))
    # Keep the sign of the input so the clip stays sign-continuous over time.
    capped = torch.where((capped * q).sum(-1, keepdim=True) < 0, -capped, capped)
    return torch.where((angle > max_angle.to(angle))[..., None], capped, q)


def _central_difference(x: torch.Tensor, t: torch.Tensor, periodic: bool) -> torch.Tensor:
    """d x / d t along dim 0 for samples x [F, ...] at times t [F]; one-sided at the ends unless ``periodic``
    (then frame F-1 is frame 0 of the next cycle and x is assumed shifted consistently)."""
    v = torch.empty_like(x)
    expand = (-1,) + (1,) * (x.dim() - 1)
    if x.shape[0] < 3:
        d = (x[1] - x[0]) / (t[1] - t[0])
        return d.expand_as(x).clone()
    v[1:-1] = (x[2:] - x[:-2]) / (t[2:] - t[:-2]).view(expand)
    if periodic:
        # Across the seam: frame F-2 -> (F-1 == 0) -> 1, with the cycle's own displacement already in x.
        v0 = (x[1] - x[-2] + (x[-1] - x[0])) / (t[1] - t[0] + t[-1] - t[-2])
        v[0], v[-1] = v0, v0
    else:
        v[0] = (x[1] - x[0]) / (t[1] - t[0])
        v[-1] = (x[-1] - x[-2]) / (t[-1] - t[-2])
    return v


def detect_contacts(soles: torch.Tensor, frame_times: torch.Tensor, height_tol: float, speed_tol: float,
                    periodic: bool = False) -> torch.Tensor:
    """[F, K] bool: foot k touches the ground at frame f. ``soles`` [F, K, P, 3] sole points over a clip.

    A foot is in contact while its lowest point is below ``height_tol`` (the clip's floor is z = 0; mocap feet
    also dip below it, by up to 7 cm in the run's landings) and that point's horizontal speed is below
    ``speed_tol``: a planted heel or toe barely moves, a foot skimming the ground in swing does. The speed is that
    of the point that is lowest at the frame, so a foot rolling from heel to toe stays in contact."""
    vel = _central_difference(soles[..., :2], frame_times.to(soles), periodic)  # [F, K, P, 2]
    height, idx = lowest_sole(soles)
    speed = torch.gather(vel.norm(dim=-1), -1, idx[..., None])[..., 0]
    return (height < height_tol) & (speed < speed_tol)


# ---------------------------------------------------------------------------------------------------------
# The height correction (1-D signals over frames)


def gaussian_smooth(x: torch.Tensor, sigma_frames: float, periodic: bool) -> torch.Tensor:
    """[F] signal smoothed by a Gaussian of ``sigma_frames``; periodic signals wrap (their last sample is the
    first of the next period and is set equal to it), others repeat their end values."""
    if sigma_frames <= 0.0:
        return x.clone()
    base = x[:-1] if periodic else x
    n = base.shape[0]
    radius = int(math.ceil(3.0 * sigma_frames))
    k = torch.arange(-radius, radius + 1, dtype=x.dtype, device=x.device)
    kernel = torch.exp(-0.5 * (k / sigma_frames) ** 2)
    kernel = kernel / kernel.sum()
    idx = torch.arange(n, device=x.device)[:, None] + k.long()[None, :]
    idx = idx.remainder(n) if periodic else idx.clamp(0, n - 1)
    out = (base[idx] * kernel).sum(-1)
    return torch.cat([out, out[:1]]) if periodic else out


def interpolate_gaps(values: torch.Tensor, known: torch.Tensor, times: torch.Tensor, periodic: bool) -> torch.Tensor:
    """[F] ``values`` kept where ``known`` [F] and linearly interpolated in time in between; before the first
    and after the last known sample they hold (or, if ``periodic``, interpolate across the seam)."""
    if not bool(known.any()):
        raise RetargetError("interpolate_gaps needs at least one known sample")
    t = times.to(values)
    if periodic:
        period = t[-1] - t[0]
        kt, kv = t[:-1][known[:-1]], values[:-1][known[:-1]]
        if kt.numel() == 0:  # only the seam frame is known; it is frame 0 of the next cycle
            kt, kv = t[:1], values[-1:]
        kt = torch.cat([kt[-1:] - period, kt, kt[:1] + period])
        kv = torch.cat([kv[-1:], kv, kv[:1]])
    else:
        kt, kv = t[known], values[known]
    j = torch.searchsorted(kt, t, right=True).clamp(1, kt.numel()) - 1
    j1 = (j + 1).clamp(max=kt.numel() - 1)
    span = kt[j1] - kt[j]
    w = torch.where(span > 0, (t - kt[j]) / torch.where(span > 0, span, torch.ones_like(span)), torch.zeros_like(t))
    out = kv[j] + w.clamp(0, 1) * (kv[j1] - kv[j])
    out = torch.where(t < kt[0], kv[0], out)
    return torch.where(known, values, out)


def _interval_weights(alphas: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    return 1.0 - alphas, alphas


def _lerp_frames(x: torch.Tensor, alphas: torch.Tensor) -> torch.Tensor:
    """[F-1, S] a per-frame signal x [F] linearly interpolated at fractions ``alphas`` [S] of each frame interval
    (what a per-frame root height shift becomes between frames, where the library lerps the root)."""
    w0, w1 = _interval_weights(alphas)
    return w0 * x[:-1, None] + w1 * x[1:, None]


def _raise_to_floor(lift: torch.Tensor, need: torch.Tensor, need_between: torch.Tensor | None,
                    alphas: torch.Tensor | None, iterations: int = 50) -> torch.Tensor:
    """The per-frame ``lift`` [F] raised (never lowered) until it reaches ``need`` [F] at every frame and its
    linear interpolation reaches ``need_between`` [F-1, S] at fractions ``alphas`` [S] of every frame interval.

    At frames that is a maximum, as before; inside an interval the shortfall is made good where it is largest,
    each time with the least raise of the interval's two end frames (in proportion to their interpolation
    weights, so a shortfall next to a frame raises mostly that frame), and any shortfall those rounds leave is
    finally closed by raising both end frames alike, which guarantees the constraint."""
    lift = torch.maximum(lift, need)
    if need_between is None or need_between.numel() == 0:
        return lift
    w0, w1 = _interval_weights(alphas.to(lift))
    norm = w0 * w0 + w1 * w1

    def shortfall():
        short, at = (need_between - _lerp_frames(lift, alphas.to(lift))).max(dim=1)
        return short.clamp(min=0.0), at

    def frame_raise(r0, r1):
        r = torch.zeros_like(lift)
        r[:-1] = r0
        r[1:] = torch.maximum(r[1:], r1)
        return r

    for _ in range(iterations):
        short, at = shortfall()
        if not bool((short > 0.0).any()):
            return lift
        lift = lift + frame_raise(short * w0[at] / norm[at], short * w1[at] / norm[at])
    short, _ = shortfall()
    return lift + frame_raise(short, short)


def floor_offset(sole_height: torch.Tensor, contacts: torch.Tensor, frame_times: torch.Tensor, loop: bool,
                 smooth_frames: float, lift_passes: int = 4, between: torch.Tensor | None = None,
                 alphas: torch.Tensor | None = None) -> torch.Tensor:
    """[F] vertical root shift that puts the lowest contacting sole at z = 0 at contact frames, varies smoothly in
    between, and never leaves any sole below z = 0. ``sole_height`` [F, K]: lowest sole point of each foot before
    the shift; ``contacts`` [F, K] bool. Optionally ``between`` [F-1, S]: the lowest sole point of either foot,
    before the shift, at fractions ``alphas`` [S] (in (0, 1)) of each frame interval of the interpolated motion;
    the shift is linearly interpolated there (the library lerps the root), and that too stays off the floor.

    The shift is the contact targets interpolated over time and smoothed; where that would leave a sole below the
    floor the missing lift is itself smoothed and re-imposed a few times, so it rises and falls gradually, and
    the last pass imposes it exactly (see :func:`_raise_to_floor`), which guarantees the floor. For a loop the
    smoothed shift is periodic; only that exact floor constraint may differ between frame 0 and the seam frame, as
    much as the source's own poses differ there (mocap loops do not close exactly)."""
    if (between is None) != (alphas is None):
        raise RetargetError("floor_offset: pass both `between` and `alphas`, or neither")
    big = torch.finfo(sole_height.dtype).max
    need = -sole_height.min(dim=1).values  # shift that puts the lowest sole of either foot at 0
    any_contact = contacts.any(dim=1)
    if loop:  # the seam frame is frame 0 of the next cycle: it takes frame 0's contacts
        any_contact = any_contact.clone()
        any_contact[-1] = any_contact[0]
    contact_target = -torch.where(contacts, sole_height, torch.full_like(sole_height, big)).min(dim=1).values
    if loop:
        contact_target = contact_target.clone()
        contact_target[-1] = contact_target[0] if any_contact[0] else contact_target[-1]
    if bool(any_contact.any()):
        target = interpolate_gaps(torch.where(any_contact, contact_target, need), any_contact, frame_times, loop)
    else:
        target = need
    shift = gaussian_smooth(target, smooth_frames, loop)
    need_between = None if between is None else -between - _lerp_frames(shift, alphas.to(shift))
    lift = _raise_to_floor(torch.zeros_like(shift), need - shift, need_between, alphas)
    for _ in range(lift_passes):
        lift = _raise_to_floor(gaussian_smooth(lift, smooth_frames, loop), need - shift, need_between, alphas)
    return shift + lift


def interval_sole_heights(joint_q: torch.Tensor, frame_times: torch.Tensor, kin: RetargetKinematics,
                          alphas: torch.Tensor) -> torch.Tensor:
    """[F-1, S, K] lowest sole point of each foot at fractions ``alphas`` [S] of every frame interval of the
    motion through the frames ``joint_q`` [F, C], interpolated as :class:`mimic.motion.library.MotionLibrary`
    plays it (slerp of the root and ball rotations, lerp of the root position and hinge angles) and put through
    FK exactly."""
    q = joint_q.double()
    f = q.shape[0]
    if f < 2 or alphas.numel() == 0:
        return torch.zeros(max(f - 1, 0), alphas.numel(), len(kin.foot_ids), dtype=q.dtype)
    t = torch.as_tensor(frame_times, dtype=q.dtype)
    nxt = torch.cat([torch.arange(1, f), torch.tensor([f - 1])])
    dt = torch.cat([t[1:] - t[:-1], t.new_ones(1)])
    pose = InterpolatedPose(kin.skeleton, q, nxt, dt)
    a = alphas.to(q)
    interval = torch.arange(f - 1).repeat_interleave(a.numel())
    out = pose(interval, a.repeat(f - 1))
    height, _ = lowest_sole(sole_positions(out["body_pos"], out["body_rot"], kin.foot_ids, kin.sole_points))
    return height.view(f - 1, a.numel(), -1)


# ---------------------------------------------------------------------------------------------------------
# Clips


def clip_from_joint_q(joint_q: torch.Tensor, skeleton: Skeleton, layout: ClipLayout, joint_map: Mapping[str, str],
                      frame_times, loop: bool, name: str) -> MotionClip:
    """The clip (in ``layout``'s joints) of per-frame joint coordinates [F, C]: clip joints in ``joint_map``
    (clip joint -> body) take the body's joint, the others the identity / zero angle."""
    q = joint_q.detach().double().cpu().numpy()
    f = q.shape[0]
    balls, hinges = [], []
    for clip_joint, kind in layout.joints:
        body = joint_map.get(clip_joint)
        if body is None:
            (balls if kind == BALL else hinges).append(
                np.tile([0.0, 0.0, 0.0, 1.0], (f, 1)) if kind == BALL else np.zeros(f))
            continue
        b = skeleton.body_index(body)
        if skeleton.joint_types[b] != kind:
            raise RetargetError(f"clip joint '{clip_joint}' is a {kind}, body '{body}' a {skeleton.joint_types[b]}")
        s = skeleton.coord_start[b]
        if kind == BALL:
            balls.append(q[:, s : s + 4])
        else:
            hinges.append(q[:, s])
    return MotionClip(
        name=name,
        source="",
        loop=loop,
        frame_times=np.asarray(frame_times, dtype=np.float64),
        root_pos=q[:, 0:3],
        root_rot=q[:, 3:7],
        joint_names=layout.joint_names,
        joint_types=layout.joint_types,
        joint_rot=np.stack(balls, axis=1) if balls else np.zeros((f, 0, 4)),
        hinge_angle=np.stack(hinges, axis=1) if hinges else np.zeros((f, 0)),
    )


def clip_joint_bodies(character) -> dict[str, str]:
    """Clip joint -> the body its MJCF joint drives, of a :class:`mimic.envs.character.Character`."""
    return {clip_joint: character.body_names[character.layout.body_ids[j]]
            for clip_joint, j in character.clip_joint_map.items()}


def clamp_joint_limits(joint_q: torch.Tensor, target: RetargetKinematics, settings: RetargetSettings) -> None:
    """Clamp, in place, the hinges of ``joint_q`` [F, C] into ``target``'s ranges and its ball rotation angles
    below the smaller of the MJCF range and ``settings.ball_max_angle``."""
    sk = target.skeleton
    for b, kind in enumerate(sk.joint_types):
        s, body = sk.coord_start[b], sk.body_names[b]
        if kind == HINGE and body in target.hinge_range:
            lo, hi = target.hinge_range[body]
            joint_q[:, s] = joint_q[:, s].clamp(lo, hi)
        elif kind == BALL:
            caps = [c for c in (target.ball_range.get(body), settings.ball_max_angle.get(body)) if c is not None]
            if caps:
                cap = torch.full((joint_q.shape[0],), min(caps), dtype=joint_q.dtype)
                joint_q[:, s : s + 4] = clamp_ball_angles(joint_q[:, s : s + 4], cap)


def put_feet_on_floor(joint_q: torch.Tensor, contacts: torch.Tensor, frame_times: torch.Tensor, loop: bool,
                      fps: float, target: RetargetKinematics, settings: RetargetSettings,
                      ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Shift the root height of ``joint_q`` [F, C] (in place) so that ``target``'s soles touch the floor at the
    ``contacts`` [F, K] and stay above it elsewhere, between frames included (:func:`floor_offset`). Returns
    (the shift [F], the lowest sole of each foot [F, K] and of either foot between frames [F-1, S-1], both after
    the shift)."""
    pos, body_rot = target.skeleton.forward_kinematics(joint_q)
    height, _ = lowest_sole(sole_positions(pos, body_rot, target.foot_ids, target.sole_points))
    # ...and between frames, as the library interpolates them: a fast swing dips below both of its frames.
    n_sub = int(settings.floor_substeps)
    alphas = torch.arange(1, n_sub, dtype=torch.float64) / n_sub
    between = interval_sole_heights(joint_q, frame_times, target, alphas).min(dim=-1).values
    offset = floor_offset(height, contacts, frame_times, loop, settings.smooth_time * fps,
                          between=between, alphas=alphas)
    joint_q[:, 2] += offset
    return offset, height + offset[:, None], between + _lerp_frames(offset, alphas)


def retarget_clip(clip: MotionClip, source: RetargetKinematics, target: RetargetKinematics,
                  source_map: Mapping[str, str], target_map: Mapping[str, str], layout: ClipLayout,
                  settings: RetargetSettings, name: str | None = None) -> RetargetResult:
    """Retarget ``clip`` (authored for ``source``, clip joints -> source bodies by ``source_map``) onto
    ``target`` (clip joints -> target bodies by ``target_map``), written in the target's clip ``layout``."""
    check_compatible(source.skeleton, target.skeleton, [(source_map[j], target_map[j]) for j in target_map
                                                        if j in source_map])
    src_q = torch.tensor(frames_joint_q(clip, source.skeleton, source_map))
    times = torch.tensor(clip.frame_times)

    # 1. copy rotations: the target's joint_q from the clip's joints, as the motion library would build it.
    dst_q = torch.tensor(frames_joint_q(clip, target.skeleton, target_map))
    sk = target.skeleton
    # 3. joint limits.
    clamp_joint_limits(dst_q, target, settings)

    # 2. scale the root path by the leg-length ratio.
    ratio = leg_length(target, settings.hips) / leg_length(source, settings.hips)
    src_hip = hip_center_offset(source.skeleton, settings.hips)
    dst_hip = hip_center_offset(sk, settings.hips)
    dst_q[:, 0:3] = scale_root_path(src_q[:, 0:3], src_q[:, 3:7], src_hip, dst_hip, ratio)

    # 4. feet on the floor where the source's are.
    src_pos, src_rot = source.skeleton.forward_kinematics(src_q)
    contacts = detect_contacts(sole_positions(src_pos, src_rot, source.foot_ids, source.sole_points), times,
                               settings.contact_height, settings.contact_speed, periodic=clip.loop)
    offset, sole_height, between = put_feet_on_floor(dst_q, contacts, times, clip.loop, clip.fps, target, settings)

    out = clip_from_joint_q(dst_q, sk, layout, target_map, clip.frame_times, clip.loop, name or clip.name)
    return RetargetResult(clip=out, joint_q=dst_q, contacts=contacts, sole_height=sole_height,
                          sole_height_between=between, height_offset=offset, leg_ratio=ratio)


# (x, y, z) z-up -> y-up: the inverse of the loader's +90 deg about x.
_Z_UP_TO_Y_UP_MATRIX = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])


def format_clip(clip: MotionClip, layout: ClipLayout, decimals: int = 8) -> str:
    """DeepMimic JSON text of ``clip`` in ``layout`` (the inverse of :func:`mimic.motion.clip.parse_clip`):
    back to the layout's up axis and to wxyz, one row per frame with its dt (the last frame's is 0)."""
    if clip.joint_names != layout.joint_names or clip.joint_types != layout.joint_types:
        raise RetargetError(f"clip '{clip.name}' joints {clip.joint_names} are not the layout's {layout.joint_names}")
    pos = clip.root_pos
    quats = np.concatenate([clip.root_rot[:, None], clip.joint_rot], axis=1)  # [F, 1 + n_ball, 4] xyzw
    if layout.up_axis == "y":
        pos = pos @ _Z_UP_TO_Y_UP_MATRIX.T
        r = rot.Y_UP_TO_Z_UP.expand(quats.shape)
        q = torch.tensor(quats)
        quats = rot.quat_mul(rot.quat_mul(rot.quat_conj(r), q), r).numpy()
    quats = quats[..., [3, 0, 1, 2]]  # xyzw -> wxyz
    dt = np.append(np.diff(clip.frame_times), 0.0)
    ball_i = hinge_i = 0
    columns = [dt[:, None], pos, quats[:, 0]]
    for kind in clip.joint_types:
        if kind == BALL:
            ball_i += 1
            columns.append(quats[:, ball_i])
        else:
            columns.append(clip.hinge_angle[:, hinge_i : hinge_i + 1])
            hinge_i += 1
    frames = np.round(np.concatenate(columns, axis=1), decimals)
    rows = ",\n".join("  " + json.dumps([float(v) for v in row]) for row in frames)
    loop = "wrap" if clip.loop else "none"
    return f'{{\n"Loop": "{loop}",\n"Frames": [\n{rows}\n]\n}}\n'


def write_clip(clip: MotionClip, layout: ClipLayout, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(format_clip(clip, layout))
    return path
