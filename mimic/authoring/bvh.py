"""BVH motion files: reading them (the hierarchy and the channels through ``bvhio``), writing them, and a clip of a
mimic character as a BVH.

A BVH file is a joint tree (each joint's OFFSET from its parent, its CHANNELS, an End Site at each leaf) and one
line of channel values per frame; a joint's rotation channels are Euler angles in degrees, applied in the order
they are listed about the axes of the joint's own, already rotated frame (``Zrotation Xrotation Yrotation`` is
R = Rz Rx Ry). Rest frames do not exist: at zero angles every joint frame is the file's frame.

:class:`BvhMotion` holds a file as numbers: the tree, the root path and each joint's local rotation per frame
(xyzw quaternions, float64), in the file's own axes and length unit. :func:`reorient` turns it into another
frame (:func:`axes_rotation`: the file's up and forward axes onto mimic's z up, x forward). :func:`read_bvh` reads
a file (``bvhio``, after checks of its own where ``bvhio`` would hang or misread: a short MOTION section, a frame
line with too few or too many numbers, an unknown channel); :func:`write_bvh` writes one, its Euler angles
computed in float64 (``bvhio``'s writer computes them in float32 and loses up to 8e-4 rad near gimbal lock).
:func:`clip_to_bvh` exports a DeepMimic clip of a mimic character: its bodies are the joints (hinges as rotations
about their axis), End Sites at the far side of the leaf bodies' geoms. Malformed files raise
:class:`BvhFormatError`, one line naming the file and what is wrong.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import roma
import torch

from mimic.errors import UserError
from mimic.motion import rotations as rot
from mimic.motion.clip import ClipFormatError, MotionClip
from mimic.motion.library import frames_joint_q
from mimic.motion.skeleton import Skeleton

__all__ = [
    "AXES",
    "BvhFormatError",
    "BvhMotion",
    "axes_rotation",
    "reorient",
    "euler_from_quat",
    "read_bvh",
    "format_bvh",
    "write_bvh",
    "clip_to_bvh",
]

AXES = ("+x", "-x", "+y", "-y", "+z", "-z")
_CHANNELS = {f"{axis}{kind}" for axis in "XYZ" for kind in ("position", "rotation")}
# What write_bvh writes: the order of most mocap files (CMU, Mixamo), R = Rz Rx Ry.
_WRITE_ORDER = "ZXY"
# Frame intervals of a clip closer than this [s] are one BVH frame time (DeepMimic's files round dt to 1e-6).
_FRAME_TIME_TOLERANCE = 1e-5


class BvhFormatError(ClipFormatError, UserError):
    """A BVH file that cannot be read as a motion (the message names the file and what is wrong)."""


@dataclass(frozen=True, eq=False)
class BvhMotion:
    """A BVH file as numbers, in some frame (the file's own until :func:`reorient`) and length unit."""

    joint_names: tuple[str, ...]
    parents: tuple[int, ...]  # -1 for the root; a parent comes before its children (the file's order)
    offsets: np.ndarray  # [J, 3] joint origin in its parent's frame (the root's OFFSET, which frames do not use)
    frame_time: float  # [s]
    root_pos: np.ndarray  # [F, 3] root position per frame
    rotations: np.ndarray  # [F, J, 4] xyzw local rotation of every joint (the root's: in the file frame)
    end_sites: Mapping[int, np.ndarray] = field(default_factory=dict)  # leaf joint -> End Site offset [3]
    source: str = ""  # the file it was read from

    def __post_init__(self):
        j = len(self.joint_names)
        f = np.shape(self.root_pos)[0]
        if len(self.parents) != j or np.shape(self.offsets) != (j, 3) or np.shape(self.rotations) != (f, j, 4):
            raise ValueError(f"BvhMotion: {j} joints need {j} parents, offsets [{j}, 3] and rotations [F, {j}, 4]")
        if any(p >= i for i, p in enumerate(self.parents)) or self.parents[:1] != (-1,):
            raise ValueError(f"BvhMotion: the root comes first and every parent before its children: {self.parents}")

    @property
    def num_frames(self) -> int:
        return int(np.shape(self.root_pos)[0])

    @property
    def frame_times(self) -> np.ndarray:
        return np.arange(self.num_frames, dtype=np.float64) * self.frame_time

    def children(self, joint: int) -> list[int]:
        return [c for c, p in enumerate(self.parents) if p == joint]

    def subtree(self, joint: int) -> list[int]:
        """``joint`` and every joint below it, in file order."""
        inside = [joint]
        for c in range(joint + 1, len(self.parents)):
            if self.parents[c] in inside:
                inside.append(c)
        return inside

    def index(self, name: str) -> int:
        try:
            return self.joint_names.index(name)
        except ValueError:
            raise KeyError(f"{self.source or 'the BVH'} has no joint '{name}'; its joints: "
                           f"{', '.join(self.joint_names)}") from None


# ---------------------------------------------------------------------------------------------------------
# Frames


def _axis_vector(axis: str) -> np.ndarray:
    if axis not in AXES:
        raise ValueError(f"an axis is one of {list(AXES)}, got {axis!r}")
    v = np.zeros(3)
    v["xyz".index(axis[1])] = 1.0 if axis[0] == "+" else -1.0
    return v


def axes_rotation(up_axis: str, forward_axis: str) -> np.ndarray:
    """[3, 3] rotation taking a file's coordinates into mimic's (z up, x forward, y left) when the file's up is
    ``up_axis`` and its rest pose faces ``forward_axis`` (e.g. ``"+y"``, ``"+z"``); its transpose goes back."""
    up, forward = _axis_vector(up_axis), _axis_vector(forward_axis)
    if abs(float(up @ forward)) > 0.0:
        raise ValueError(f"up axis {up_axis} and forward axis {forward_axis} must be perpendicular")
    return np.stack([forward, np.cross(up, forward), up])


def reorient(motion: BvhMotion, matrix: np.ndarray, scale: float = 1.0) -> BvhMotion:
    """``motion`` in the frame ``matrix`` [3, 3] rotates it into (positions rotated, rotations conjugated), lengths
    times ``scale``."""
    m = np.asarray(matrix, dtype=np.float64)
    q = roma.rotmat_to_unitquat(torch.tensor(m))  # xyzw, as mimic's
    rotations = torch.tensor(motion.rotations)
    qm = q.expand(rotations.shape)
    turned = rot.quat_mul(rot.quat_mul(qm, rotations), rot.quat_conj(qm)).numpy()
    return BvhMotion(joint_names=motion.joint_names, parents=motion.parents,
                     offsets=scale * motion.offsets @ m.T, frame_time=motion.frame_time,
                     root_pos=scale * motion.root_pos @ m.T, rotations=turned,
                     end_sites={j: scale * m @ e for j, e in motion.end_sites.items()}, source=motion.source)


def euler_from_quat(q: np.ndarray, order: str) -> np.ndarray:
    """[..., 3] angles (rad) (a, b, c) with R(q) = R_order[0](a) R_order[1](b) R_order[2](c), the intrinsic
    reading of a BVH CHANNELS line, from unit quaternions [..., 4] xyzw; at gimbal lock c = 0.

    The middle angle comes from atan2 of the matrix entry and its cosine, not from asin, which keeps it
    accurate next to the lock."""
    if sorted(order) != ["X", "Y", "Z"]:
        raise ValueError(f"an Euler order is a permutation of XYZ, got {order!r}")
    i, j, k = ("XYZ".index(a) for a in order)
    s = 1.0 if (j - i) % 3 == 1 else -1.0  # cyclic orders (XYZ, YZX, ZXY) and the others differ in sign
    m = roma.unitquat_to_rotmat(torch.as_tensor(np.asarray(q, dtype=np.float64))).numpy()
    cos_b = np.hypot(m[..., i, i], m[..., i, j])
    b = np.arctan2(s * m[..., i, k], cos_b)
    lock = cos_b < 1e-9
    a = np.where(lock, np.arctan2(s * m[..., k, j], m[..., j, j]), np.arctan2(-s * m[..., j, k], m[..., k, k]))
    c = np.where(lock, 0.0, np.arctan2(-s * m[..., i, j], m[..., i, i]))
    return np.stack([a, b, c], axis=-1)


# ---------------------------------------------------------------------------------------------------------
# Reading


def _motion_lines(text: str, where: str) -> tuple[int, float, list[tuple[int, list[str]]]]:
    """(frame count, frame time, [(line number, tokens)] of each frame) of the MOTION section, checked so that
    ``bvhio`` reads exactly these frames (it loops forever on a file that ends early)."""
    lines = [(n, line.split()) for n, line in enumerate(text.splitlines(), start=1)]
    lines = [(n, tokens) for n, tokens in lines if tokens]
    if not lines or lines[0][1] != ["HIERARCHY"]:
        raise BvhFormatError(f"{where}: the first line must be 'HIERARCHY'")
    start = next((i for i, (_, tokens) in enumerate(lines) if tokens == ["MOTION"]), None)
    if start is None:
        raise BvhFormatError(f"{where}: no 'MOTION' line: the file has no frames (or is cut short)")
    head = lines[start + 1 : start + 3]
    if len(head) < 2 or head[0][1][:1] != ["Frames:"] or head[1][1][:2] != ["Frame", "Time:"]:
        raise BvhFormatError(f"{where}: 'MOTION' must be followed by 'Frames: N' and 'Frame Time: T' lines")
    (count_line, count_tokens), (time_line, time_tokens) = head
    try:
        count = int(count_tokens[1]) if len(count_tokens) == 2 else None
    except ValueError:
        count = None
    if count is None or count < 2:
        raise BvhFormatError(f"{where}: line {count_line}: 'Frames:' needs a whole number >= 2, got "
                             f"{' '.join(count_tokens[1:])!r}")
    try:
        frame_time = float(time_tokens[2]) if len(time_tokens) == 3 else math.nan
    except ValueError:
        frame_time = math.nan
    if not (math.isfinite(frame_time) and frame_time > 0.0):
        raise BvhFormatError(f"{where}: line {time_line}: 'Frame Time:' needs a number > 0 (seconds), got "
                             f"{' '.join(time_tokens[2:])!r}")
    frames = lines[start + 3 :]
    if len(frames) != count:
        raise BvhFormatError(f"{where}: 'Frames: {count}' (line {count_line}) but the file has {len(frames)} frame "
                             f"lines")
    for n, tokens in frames:
        for t in tokens:
            try:
                ok = math.isfinite(float(t))
            except ValueError:
                ok = False
            if not ok:
                raise BvhFormatError(f"{where}: line {n}: frame value {t!r} is not a finite number")
    return count, frame_time, frames


def _bvhio():
    """The ``bvhio`` module; its ``import glm`` warns that PyGLM will rename itself, which is bvhio's business."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", category=PendingDeprecationWarning, message=".*glm")
        try:
            import bvhio
        except ImportError:
            raise UserError("reading BVH files needs bvhio: pip install -e \".[authoring]\" (bvhio==1.5.4)") from None
    return bvhio


def _hierarchy(path: Path, where: str):
    """The root ``bvhio.BvhJoint`` of the file's hierarchy (no frames), its problems as BvhFormatError."""
    try:
        return _bvhio().readAsBvh(str(path), loadKeyFrames=False).Root
    except SyntaxError as exc:  # its line numbers restart at each joint; the line's text says where
        raise BvhFormatError(f"{where}: HIERARCHY: {exc.msg}, at '{(exc.text or '').strip()}'") from None
    except (IndexError, ValueError) as exc:  # a ROOT / JOINT line without a name, a line cut short
        raise BvhFormatError(f"{where}: malformed HIERARCHY section ({type(exc).__name__}: {exc})") from None


def _check_channels(joints, frames, where: str) -> None:
    names = [joint.Name for joint in joints]
    for joint in joints:
        unknown = [c for c in joint.Channels if c not in _CHANNELS]
        if unknown:
            raise BvhFormatError(f"{where}: joint '{joint.Name}' has unknown channel(s) {unknown}; a channel is "
                                 f"one of {sorted(_CHANNELS)}")
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise BvhFormatError(f"{where}: joint names must be unique; repeated: {repeated}")
    width = sum(len(joint.Channels) for joint in joints)
    for n, tokens in frames:
        if len(tokens) != width:
            raise BvhFormatError(f"{where}: line {n}: {len(tokens)} frame values, but the CHANNELS of the "
                                 f"hierarchy add up to {width}")


def read_bvh(path: str | Path) -> BvhMotion:
    """The motion of a BVH file, in the file's axes and unit. Position channels of joints other than the root are
    not read (exporters that write them repeat the OFFSET there); the root's position is its channels' values."""
    path = Path(path)
    where = str(path)
    if not path.is_file():
        raise FileNotFoundError(f"no BVH file {where}")
    try:
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise BvhFormatError(f"{where}: not UTF-8 text (byte {exc.start})") from None
    count, frame_time, frames = _motion_lines(text, where)
    joints = [joint for joint, _, _ in _hierarchy(path, where).layout()]
    _check_channels(joints, frames, where)

    root = _bvhio().readAsBvh(str(path)).Root  # checked above: every frame line has the hierarchy's numbers
    joints = [joint for joint, _, _ in root.layout()]
    ids = {id(joint): j for j, joint in enumerate(joints)}
    parents = [-1] * len(joints)
    for j, joint in enumerate(joints):
        for child in joint.Children:
            parents[ids[id(child)]] = j
    rotations = np.array([[[k.Rotation.x, k.Rotation.y, k.Rotation.z, k.Rotation.w] for k in joint.Keyframes]
                          for joint in joints], dtype=np.float64).transpose(1, 0, 2)
    return BvhMotion(
        joint_names=tuple(joint.Name for joint in joints),
        parents=tuple(parents),
        offsets=np.array([list(joint.Offset) for joint in joints], dtype=np.float64),
        frame_time=frame_time,
        root_pos=np.array([list(k.Position) for k in root.Keyframes], dtype=np.float64),
        rotations=rotations / np.linalg.norm(rotations, axis=-1, keepdims=True),
        end_sites={j: np.array(list(joint.EndSite), dtype=np.float64) for j, joint in enumerate(joints)
                   if not joint.Children},
        source=where,
    )


# ---------------------------------------------------------------------------------------------------------
# Writing


def _numbers(values) -> str:
    return " ".join(f"{float(v):.6f}" for v in values)


def format_bvh(motion: BvhMotion) -> str:
    """The BVH text of ``motion``: rotation channels ``Zrotation Xrotation Yrotation`` on every joint, positions on
    the root only."""
    rotation_channels = " ".join(f"{axis}rotation" for axis in _WRITE_ORDER)
    lines = ["HIERARCHY"]

    def joint(j: int, depth: int) -> None:
        pad = "  " * depth
        lines.append(f"{pad}{'ROOT' if j == 0 else 'JOINT'} {motion.joint_names[j]}")
        lines.append(f"{pad}{{")
        lines.append(f"{pad}  OFFSET {_numbers(motion.offsets[j])}")
        if j == 0:
            lines.append(f"{pad}  CHANNELS 6 Xposition Yposition Zposition {rotation_channels}")
        else:
            lines.append(f"{pad}  CHANNELS 3 {rotation_channels}")
        children = motion.children(j)
        for c in children:
            joint(c, depth + 1)
        if not children:
            end = motion.end_sites.get(j, np.zeros(3))
            lines.extend([f"{pad}  End Site", f"{pad}  {{", f"{pad}    OFFSET {_numbers(end)}", f"{pad}  }}"])
        lines.append(f"{pad}}}")

    joint(0, 0)
    degrees = np.degrees(euler_from_quat(motion.rotations, _WRITE_ORDER))  # [F, J, 3]
    frames = np.concatenate([motion.root_pos, degrees.reshape(motion.num_frames, -1)], axis=1)
    lines += ["MOTION", f"Frames: {motion.num_frames}", f"Frame Time: {motion.frame_time:.9g}"]
    lines += [_numbers(row) for row in frames]
    return "\n".join(lines) + "\n"


def write_bvh(motion: BvhMotion, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(format_bvh(motion))
    return path


# ---------------------------------------------------------------------------------------------------------
# A mimic clip as a BVH


def _far_side(model, body: int) -> np.ndarray:
    """[3] point of the body's geoms farthest from its origin (the mean of the ties: the middle of a foot box's
    front bottom edge), in the body frame; zero for a body without geoms (or whose geoms sit on its origin)."""
    signs = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1], indexing="ij")).reshape(3, -1).T
    corners = []
    for g in np.flatnonzero(model.geom_bodyid == body):
        center, half = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]
        w, x, y, z = model.geom_quat[g]
        local = torch.tensor(center + signs * half)
        corners.append(model.geom_pos[g] + rot.quat_rotate(torch.tensor([x, y, z, w]).expand(8, 4), local).numpy())
    if not corners:
        return np.zeros(3)
    points = np.concatenate(corners)
    dist = np.linalg.norm(points, axis=1)
    return points[dist >= dist.max() - 1e-9].mean(axis=0)


def clip_to_bvh(clip: MotionClip, mjcf_path: str | Path, joint_map: Mapping[str, str], unit: float = 0.01,
                up_axis: str = "+y", forward_axis: str = "+x") -> BvhMotion:
    """``clip`` played by the character of ``mjcf_path`` (clip joint -> body by ``joint_map``) as a BVH motion:
    one BVH joint per body (welded ones too), named after it; lengths in ``unit`` metres (0.01: centimetres);
    written with ``up_axis`` up and the character's forward (+x) along ``forward_axis`` (the defaults are
    DeepMimic's own y-up frame). The frames must be evenly spaced: a BVH has one frame time."""
    import mujoco

    dt = np.diff(clip.frame_times)
    if float(dt.max() - dt.min()) > _FRAME_TIME_TOLERANCE:
        raise ValueError(f"clip '{clip.name}': frame intervals from {dt.min():g} to {dt.max():g} s; a BVH has one "
                         f"frame time (resample the clip first)")
    model = mujoco.MjModel.from_xml_path(str(mjcf_path))
    skeleton = Skeleton.from_mujoco(model, source=str(mjcf_path))
    q = torch.tensor(frames_joint_q(clip, skeleton, joint_map))
    # A BVH joint has no rest frame: its rotation is the body's rest rotation times its joint's.
    rest = skeleton.local_rot.double().expand(q.shape[0], -1, -1)
    local = rot.quat_mul(rest, skeleton.local_rotations(q))
    local[:, 0] = q[:, 3:7]  # the root's free joint carries its world rotation; its MJCF quat only seeds qpos0
    offsets = skeleton.local_pos.double().numpy().copy()
    offsets[0] = 0.0  # the root's position is all in its channels
    leaves = [b for b in range(skeleton.num_bodies) if b not in skeleton.parents]
    in_mimic_frame = BvhMotion(
        joint_names=skeleton.body_names,
        parents=skeleton.parents,
        offsets=offsets,
        frame_time=float(np.median(dt)),
        root_pos=q[:, 0:3].numpy(),
        rotations=local.numpy(),
        end_sites={b: _far_side(model, b + 1) for b in leaves},  # MuJoCo's body 0 is the world
        source=clip.source,
    )
    return reorient(in_mimic_frame, axes_rotation(up_axis, forward_axis).T, scale=1.0 / unit)
