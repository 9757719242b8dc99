"""Retargeting a BVH motion (:mod:`mimic.authoring.bvh`) onto a mimic character, as a BVH map in
``conf/bvh/<name>.yaml`` (:class:`BvhMapCfg`) says: which BVH joint each of the character's bodies follows.

Pipeline (:func:`retarget_bvh`), the steps after the first two those of :func:`mimic.authoring.retarget.retarget_clip`:

1. the file's axes onto mimic's (the map's ``up_axis`` and ``forward_axis``: the rest pose then stands z-up and
   faces +x, as the characters do);
2. rotations by world orientation: a mapped body takes the world rotation of its BVH joint, times the rest
   alignment of the two skeletons, and its joint the local rotation that this leaves relative to its parent, as
   the character actually posed it (a hinge takes the twist about its axis, so its children stay right in the
   world). BVH joints the map skips (a CMU file's LHipJoint, LowerBack, Spine, fingers) only add to the world
   rotations; bodies it skips hold their rest pose. The rest alignment of a body with exactly one mapped child
   (a limb: hip, knee, shoulder, elbow) is the smallest rotation turning the character's rest bone (body to
   child) onto the file's (their joints): a T-pose's arms become the characters' arms-down rest. The root, the
   chest (three children) and the leaves (feet, head) keep the orientation the file's axes give them, i.e. the
   rest pose is taken to stand upright on flat feet, as mocap T- and A-poses do;
3. joint limits: hinges into the MJCF ranges within the YAML ``limits``, ball rotation angles below the largest
   angle of their YAML ``limits`` (:func:`mimic.authoring.retarget.clamp_joint_limits`);
4. scale by height: the hip centre follows the file's, times ``target hip height / file hip height`` (hip
   centre above the lowest sole at rest; the file's sole is the lowest of its foot joints and End Sites), which
   also makes the file's length unit irrelevant;
5. feet on the floor: a foot is in contact where the character's own sole, carried by the file's foot joint
   (scaled, oriented as the character's foot will be), is within ``contact_height`` of the lowest such sole point
   of the whole clip and slower than ``contact_speed``; the file's own toes would say more than the character can
   do when its foot is longer (its toe tip stays down after a shorter foot has left the floor). The root height
   is then shifted so the character's soles touch z = 0 at contacts and stay above it everywhere
   (:func:`mimic.authoring.retarget.put_feet_on_floor`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Dict, List

import numpy as np
import torch
from omegaconf import MISSING, OmegaConf

from mimic import CONF_DIR
from mimic.authoring.bvh import AXES, BvhMotion, axes_rotation, reorient
from mimic.authoring.retarget import (
    RetargetError,
    RetargetKinematics,
    RetargetResult,
    RetargetSettings,
    clamp_joint_limits,
    clip_from_joint_q,
    clip_joint_bodies,
    detect_contacts,
    hip_center_offset,
    leg_length,
    load_kinematics,
    put_feet_on_floor,
    rest_fk,
    scale_root_path,
    sole_positions,
)
from mimic.config import spec, typed_section
from mimic.errors import ConfigError
from mimic.motion import rotations as rot
from mimic.motion.clip import CLIP_LAYOUTS, ClipLayout
from mimic.motion.joint_layout import BALL, FREE, HINGE
from mimic.motion.skeleton import Skeleton

__all__ = [
    "BVH_MAP_DIR",
    "BvhMapCfg",
    "BvhTarget",
    "bvh_map_path",
    "load_bvh_map",
    "bvh_target",
    "source_skeleton",
    "source_joint_q",
    "rest_sole_height",
    "minimal_rotation",
    "hinge_twist",
    "rest_alignment",
    "followed_rotation",
    "transfer_rotations",
    "retarget_bvh",
    "limit_hits",
]

BVH_MAP_DIR = CONF_DIR / "bvh"


@dataclass
class BvhMapCfg:
    """How a BVH skeleton maps onto the mimic characters (``conf/bvh/<name>.yaml``)."""

    up_axis: str = spec(MISSING, choices=AXES)  # the file's up direction (+y for most mocap)
    forward_axis: str = spec(MISSING, choices=AXES)  # the direction its rest pose faces
    bodies: Dict[str, str] = MISSING  # character body -> the BVH joint whose world rotation it follows
    feet: List[str] = MISSING  # the characters' foot bodies (their BVH joints carry the soles that touch the floor)
    hips: List[str] = MISSING  # the characters' hip bodies (their midpoint's height scales the motion)
    contact_height: float = spec(MISSING, gt=0)  # [m] a sole this close to the clip's lowest sole point ...
    contact_speed: float = spec(MISSING, gt=0)  # [m/s] ... and slower than this touches the floor
    smooth_time: float = spec(MISSING, gt=0)  # [s] Gaussian smoothing of the root height correction


@dataclass(frozen=True)
class BvhTarget:
    """A character as retargeting onto it needs it."""

    name: str
    kinematics: RetargetKinematics  # hinge ranges: the MJCF's within the YAML limits
    clip_joints: Mapping[str, str]  # clip joint -> the body its joint drives
    layout: ClipLayout  # the character's clip format
    ball_caps: Mapping[str, float]  # ball body -> largest rotation angle [rad] (the largest of its YAML limits)


def bvh_map_path(name: str | Path) -> Path:
    """The file of BVH map ``name``: ``conf/bvh/<name>.yaml``, or ``name`` itself if it is a .yaml path."""
    path = Path(name)
    if path.suffix not in (".yaml", ".yml"):
        path = BVH_MAP_DIR / f"{name}.yaml"
    if not path.is_file():
        known = sorted(p.stem for p in BVH_MAP_DIR.glob("*.yaml"))
        raise ConfigError(f"no BVH map '{name}' ({path}); the maps in {BVH_MAP_DIR}: {known}, or give a .yaml path")
    return path


def load_bvh_map(name: str | Path) -> BvhMapCfg:
    """BVH map ``name`` (:func:`bvh_map_path`) as a checked :class:`BvhMapCfg`."""
    path = bvh_map_path(name)
    return typed_section(OmegaConf.load(path), BvhMapCfg, str(path))


def bvh_target(character, feet: Sequence[str], label: str = "the BVH map") -> BvhTarget:
    """The :class:`BvhTarget` of a :class:`mimic.envs.character.Character` with foot bodies ``feet`` (a map's,
    named ``label`` in errors)."""
    try:
        kin = load_kinematics(character.mjcf_path, feet)
    except RetargetError as exc:
        raise ConfigError(f"{label}: feet {list(feet)} on character '{character.name}': {exc}") from None
    hinge_range, ball_caps = dict(kin.hinge_range), {}
    for j, kind in enumerate(character.joint_types):
        body = character.body_names[character.layout.body_ids[j]]
        lo, hi = (float(v) for v in character.joint_limits[j])
        if kind == HINGE:
            mjcf_lo, mjcf_hi = hinge_range.get(body, (lo, hi))
            hinge_range[body] = (max(lo, mjcf_lo), min(hi, mjcf_hi))
        else:
            ball_caps[body] = max(abs(lo), abs(hi))
    return BvhTarget(name=character.name, kinematics=replace(kin, hinge_range=hinge_range),
                     clip_joints=clip_joint_bodies(character), layout=CLIP_LAYOUTS[character.clip_layout],
                     ball_caps=ball_caps)


# ---------------------------------------------------------------------------------------------------------
# The file's skeleton


def source_skeleton(motion: BvhMotion) -> Skeleton:
    """The BVH tree as a :class:`Skeleton` (a free root, ball joints, identity rest frames) for its FK."""
    j = len(motion.joint_names)
    types = (FREE,) + (BALL,) * (j - 1)
    f64 = lambda a: torch.tensor(np.asarray(a), dtype=torch.float64)  # noqa: E731
    return Skeleton(
        body_names=motion.joint_names,
        joint_names=motion.joint_names,
        parents=motion.parents,
        joint_types=types,
        local_pos=f64(motion.offsets),
        local_rot=f64(np.tile([0.0, 0.0, 0.0, 1.0], (j, 1))),
        hinge_axis=f64(np.zeros((j, 3))),
        body_mass=f64(np.ones(j)),
        body_com=f64(np.zeros((j, 3))),
        coord_start=tuple([0] + [7 + 4 * i for i in range(j - 1)]),
        dof_start=tuple([0] + [6 + 3 * i for i in range(j - 1)]),
    )


def source_joint_q(motion: BvhMotion) -> torch.Tensor:
    """[F, 7 + 4 (J - 1)] the motion's frames in :func:`source_skeleton`'s joint_q layout."""
    rotations = torch.tensor(motion.rotations)
    return torch.cat([torch.tensor(motion.root_pos), rotations[:, 0], rotations[:, 1:].flatten(1)], dim=1)


def rest_sole_height(motion: BvhMotion, feet: Sequence[int]) -> float:
    """Height of the lowest joint or End Site from the foot joints ``feet`` down, in the rest pose with the
    root at the origin (``motion`` in mimic's axes: z up): where the file's soles are."""
    rest_pos, rest_rot = rest_fk(source_skeleton(motion))
    lowest = []
    for foot in feet:
        joints = motion.subtree(foot)
        ends = [j for j in joints if j in motion.end_sites]
        offsets = torch.tensor(np.stack([np.zeros(3)] * len(joints) + [motion.end_sites[j] for j in ends]))
        lowest.append(float(_points_world(rest_pos, rest_rot, joints + ends, offsets)[..., 2].min()))
    return min(lowest)


def _points_world(pos: torch.Tensor, body_rot: torch.Tensor, ids: list[int], offsets: torch.Tensor) -> torch.Tensor:
    """[F, P, 3] world positions of points at ``offsets`` [P, 3] in the frames of joints ``ids``."""
    return pos[:, ids] + rot.quat_rotate(body_rot[:, ids], offsets.to(pos).expand(pos.shape[0], -1, -1))


# ---------------------------------------------------------------------------------------------------------
# Rotations


def minimal_rotation(u: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
    """[4] xyzw: the smallest rotation turning direction ``u`` [3] onto direction ``v`` [3] (a half turn about an
    axis perpendicular to ``u`` when they are opposite)."""
    u, v = u / u.norm(), v / v.norm()
    axis, cos = torch.linalg.cross(u, v), torch.dot(u, v)
    if float(cos) < -1.0 + 1e-12:
        helper = torch.eye(3, dtype=u.dtype)[int(torch.argmin(u.abs()))]
        return torch.cat([torch.nn.functional.normalize(torch.linalg.cross(u, helper), dim=0), u.new_zeros(1)])
    q = torch.cat([axis, (1.0 + cos)[None]])
    return q / q.norm()


def hinge_twist(q: torch.Tensor, axis: torch.Tensor) -> torch.Tensor:
    """[...] the angle (in (-pi, pi]) of the rotation about unit ``axis`` [3] in rotations ``q`` [..., 4] (the
    twist of their swing-twist decomposition)."""
    angle = 2.0 * torch.atan2((q[..., :3] * axis.to(q)).sum(-1), q[..., 3])
    return torch.atan2(torch.sin(angle), torch.cos(angle))


def rest_alignment(motion: BvhMotion, target: Skeleton, sources: Sequence[int]) -> torch.Tensor:
    """[B, 4] per target body, the world rotation turning its rest bone onto its BVH joint's rest bone: for a
    body with exactly one mapped child (``sources[b]``: the BVH joint of body b, -1 if none), the smallest
    rotation from (body -> child) to (their joints); identity for the others. ``motion`` in mimic's axes."""
    src_rest = rest_fk(source_skeleton(motion))[0][0]
    dst_rest = rest_fk(target)[0][0]
    out = rot.quat_identity(target.num_bodies, dtype=torch.float64)
    for b in range(1, target.num_bodies):
        kids = [c for c, p in enumerate(target.parents) if p == b and sources[c] >= 0]
        if sources[b] < 0 or len(kids) != 1:
            continue
        u = dst_rest[kids[0]] - dst_rest[b]
        v = src_rest[sources[kids[0]]] - src_rest[sources[b]]
        if float(u.norm()) > 1e-9 and float(v.norm()) > 1e-9:
            out[b] = minimal_rotation(u, v)
    return out


def followed_rotation(source_rot: torch.Tensor, align: torch.Tensor, rest_rot: torch.Tensor) -> torch.Tensor:
    """[F, 4] world rotation of a body following a BVH joint of world rotation ``source_rot`` [F, 4]: that times
    the body's rest alignment ``align`` [4] times its own rest orientation ``rest_rot`` [4]."""
    return rot.quat_mul(source_rot, rot.quat_mul(align, rest_rot).expand(source_rot.shape[0], 4))


def transfer_rotations(source_rot: torch.Tensor, target: Skeleton, sources: Sequence[int],
                       align: torch.Tensor) -> torch.Tensor:
    """[F, C] the target's joint_q (root position zero) whose mapped bodies take the world rotations
    ``source_rot[:, sources[b]]`` [F, J, 4] times ``align[b]`` (times their own rest orientation): each joint the
    rotation relative to its parent as posed so far (a hinge its twist about its axis), unmapped ones identity."""
    f = source_rot.shape[0]
    q = torch.zeros(f, target.num_coords, dtype=torch.float64)
    rest_rot = rest_fk(target)[1][0]
    identity = rot.quat_identity(f, dtype=torch.float64)
    posed = [None] * target.num_bodies  # world rotation of each body as the joint_q poses it
    for b, kind in enumerate(target.joint_types):
        s = target.coord_start[b]
        mapped = sources[b] >= 0
        desired = followed_rotation(source_rot[:, sources[b]], align[b], rest_rot[b]) if mapped else None
        if kind == FREE:
            q[:, 3:7] = desired if mapped else identity
            posed[b] = q[:, 3:7]
            continue
        base = rot.quat_mul(posed[target.parents[b]], target.local_rot[b].double().expand(f, 4))
        local = rot.quat_mul(rot.quat_conj(base), desired) if mapped else identity
        if kind == BALL:
            q[:, s : s + 4] = local
        elif kind == HINGE:
            axis = target.hinge_axis[b].double()
            q[:, s] = hinge_twist(local, axis)
            local = rot.quat_from_axis_angle(axis.expand(f, 3), q[:, s])
        else:  # welded: its parent's rotation carries it
            local = identity
        posed[b] = rot.quat_mul(base, local)
    return q


# ---------------------------------------------------------------------------------------------------------
# Retargeting


def _sources(bvh_map: BvhMapCfg, motion: BvhMotion, target: BvhTarget, label: str) -> list[int]:
    """The BVH joint index of every target body (-1: not mapped); map errors name ``label`` and the key."""
    bodies = target.kinematics.skeleton.body_names
    left_out = set(target.layout.joint_names) - set(target.clip_joints)  # clip joints the character lacks
    sources = [-1] * len(bodies)
    for body, joint in bvh_map.bodies.items():
        if body not in bodies:
            if body in left_out:
                continue  # Atlas has no neck: a humanoid map's neck entry is not for it
            raise ConfigError(f"{label}: bodies.{body}: character '{target.name}' has no body '{body}' (its bodies: "
                              f"{', '.join(bodies)})")
        if joint not in motion.joint_names:
            raise ConfigError(f"{label}: bodies.{body} is BVH joint '{joint}', which {motion.source or 'the BVH'} "
                              f"does not have (its joints: {', '.join(motion.joint_names)})")
        sources[bodies.index(body)] = motion.joint_names.index(joint)
    for key, names in (("bodies", [bodies[0]]), ("feet", bvh_map.feet), ("hips", bvh_map.hips)):
        missing = [n for n in names if n not in bodies or sources[bodies.index(n)] < 0]
        if missing or not names:
            raise ConfigError(f"{label}: {key}: {missing or 'none given'} must be bodies of character "
                              f"'{target.name}' that `bodies` maps to BVH joints (the root '{bodies[0]}' too)")
    return sources


def retarget_bvh(motion: BvhMotion, bvh_map: BvhMapCfg, target: BvhTarget, loop: bool, name: str,
                 label: str = "the BVH map") -> RetargetResult:
    """``motion`` (as read from its file) on ``target`` as a clip of the target's layout, named ``name``; ``loop``:
    the clip wraps. ``label`` names the map in errors (its file)."""
    motion = reorient(motion, axes_rotation(bvh_map.up_axis, bvh_map.forward_axis))
    sk = target.kinematics.skeleton
    sources = _sources(bvh_map, motion, target, label)
    feet = [sources[sk.body_index(b)] for b in bvh_map.feet]
    hips = [sources[sk.body_index(b)] for b in bvh_map.hips]
    settings = RetargetSettings(feet=bvh_map.feet, hips=bvh_map.hips, contact_height=bvh_map.contact_height,
                                contact_speed=bvh_map.contact_speed, smooth_time=bvh_map.smooth_time,
                                ball_max_angle=target.ball_caps)
    src_pos, src_rot = source_skeleton(motion).forward_kinematics(source_joint_q(motion))
    rest_rot = rest_fk(sk)[1][0]

    # 2. rotations, 3. limits.
    align = rest_alignment(motion, sk, sources)
    dst_q = transfer_rotations(src_rot, sk, sources, align)
    clamp_joint_limits(dst_q, target.kinematics, settings)

    # 4. the hip centre's path, scaled by the ratio of hip heights.
    src_rest = rest_fk(source_skeleton(motion))[0][0]
    src_leg = float(src_rest[hips, 2].mean()) - rest_sole_height(motion, feet)
    if not src_leg > 0.0:
        raise ConfigError(f"{label}: in {motion.source or 'the BVH'}'s rest pose the hips are not above the feet "
                          f"(check up_axis / forward_axis and hips / feet)")
    ratio = leg_length(target.kinematics, settings.hips) / src_leg
    hip_path = src_pos[:, hips].mean(dim=1)
    dst_q[:, 0:3] = scale_root_path(hip_path, dst_q[:, 3:7], torch.zeros(3, dtype=torch.float64),
                                    hip_center_offset(sk, settings.hips), ratio)

    # 5. contacts: the character's own soles carried by the file's foot joints, in the character's scale, their
    #    heights above the lowest of the clip (a file's foot longer than the character's keeps its toe tip down
    #    after the character's toes have left the floor).
    kin = target.kinematics
    foot_rot = torch.stack([followed_rotation(src_rot[:, s], align[b], rest_rot[b])
                            for s, b in zip(feet, kin.foot_ids)], dim=1)
    points = sole_positions(ratio * src_pos[:, feet], foot_rot, range(len(feet)), kin.sole_points)
    points[..., 2] -= points[..., 2].min()
    times = torch.tensor(motion.frame_times)
    contacts = detect_contacts(points, times, settings.contact_height, settings.contact_speed, periodic=loop)
    offset, sole_height, between = put_feet_on_floor(dst_q, contacts, times, loop, 1.0 / motion.frame_time, kin,
                                                     settings)
    clip = clip_from_joint_q(dst_q, sk, target.layout, target.clip_joints, motion.frame_times, loop, name)
    return RetargetResult(clip=clip, joint_q=dst_q, contacts=contacts, sole_height=sole_height,
                          sole_height_between=between, height_offset=offset, leg_ratio=ratio)


def limit_hits(joint_q: torch.Tensor, target: BvhTarget, tol: float = 1e-6) -> dict[str, int]:
    """Body -> the number of frames of ``joint_q`` [F, C] in which its joint sits at one of its limits (the
    clamped frames, after :func:`retarget_bvh`), for the joints that do."""
    sk, hits = target.kinematics.skeleton, {}
    for b, kind in enumerate(sk.joint_types):
        s, body = sk.coord_start[b], sk.body_names[b]
        if kind == HINGE and body in target.kinematics.hinge_range:
            lo, hi = target.kinematics.hinge_range[body]
            n = int(((joint_q[:, s] <= lo + tol) | (joint_q[:, s] >= hi - tol)).sum())
        elif kind == BALL and body in target.ball_caps:
            n = int((rot.quat_angle(joint_q[:, s : s + 4]) >= target.ball_caps[body] - tol).sum())
        else:
            continue
        if n:
            hits[body] = n
    return hits
