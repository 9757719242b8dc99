"""DeepMimic motion clips: loading, validation and the one-time conversion to mimic's conventions.

A DeepMimic clip file is JSON ``{"Loop": "wrap"|"none", "Frames": [[...], ...]}``. Each frame row is
``dt, root position (3), root quaternion wxyz (4)`` followed by one block per joint: a local quaternion wxyz (4)
for a ball joint or an angle (1) for a hinge. Which joints, in which order, and whether the file is y-up is a
property of the character, described by a :class:`ClipLayout`.

Loading converts everything once: y-up -> z-up (positions rotated, orientations conjugated), wxyz -> xyzw,
quaternions normalized and made sign-continuous over time. A :class:`MotionClip` therefore follows the
conventions of :mod:`mimic.motion` and nothing downstream needs to know the file format.
Malformed files raise :class:`ClipFormatError`, whose message names the file, the frame and the field.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from mimic.motion.clip_files import find_clip
from mimic.motion.joint_layout import BALL, HINGE
from mimic.motion.rotations import yup_to_zup_quat

__all__ = [
    "BALL",
    "HINGE",
    "ClipFormatError",
    "ClipLayout",
    "HUMANOID3D_LAYOUT",
    "TREX_LAYOUT",
    "DRAGON_LAYOUT",
    "CLIP_LAYOUTS",
    "MotionClip",
    "load_clip",
    "parse_clip",
]

_JOINT_WIDTH = {BALL: 4, HINGE: 1}
# Below this norm a stored quaternion carries no direction to normalize; it is a broken file, not noise.
_MIN_QUAT_NORM = 1e-6
_LOOP_VALUES = {"wrap": True, "none": False}


class ClipFormatError(ValueError):
    """A clip file that cannot be read as a motion clip (the message says where and why)."""


@dataclass(frozen=True)
class ClipLayout:
    """The columns of a clip frame after ``dt, root_pos(3), root_rot(4)``: one ``(name, type)`` per joint,
    type ``'ball'`` (a wxyz quaternion) or ``'hinge'`` (an angle), and the up axis the file is authored in.

    ``joints`` may be given as any sequence of pairs (e.g. lists read from YAML); it is stored as tuples.
    """

    joints: tuple[tuple[str, str], ...]
    up_axis: str = "y"

    def __post_init__(self):
        try:
            joints = tuple((str(name), str(kind)) for name, kind in self.joints)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"ClipLayout.joints must be (name, type) pairs, got {self.joints!r}") from exc
        object.__setattr__(self, "joints", joints)
        for name, kind in joints:
            if kind not in _JOINT_WIDTH:
                raise ValueError(f"ClipLayout joint {name!r}: type must be 'ball' or 'hinge', got {kind!r}")
        names = [name for name, _ in joints]
        reserved = {"dt", "root_pos", "root_rot"}
        if len(set(names)) != len(names) or reserved & set(names):
            raise ValueError(f"ClipLayout joint names must be unique and not in {sorted(reserved)}: {names}")
        if self.up_axis not in ("y", "z"):
            raise ValueError(f"ClipLayout.up_axis must be 'y' or 'z', got {self.up_axis!r}")

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(name for name, _ in self.joints)

    @property
    def joint_types(self) -> tuple[str, ...]:
        return tuple(kind for _, kind in self.joints)

    @property
    def fields(self) -> tuple[tuple[str, int, int], ...]:
        """``(field name, first column, end column)`` of every field of a frame row, in order."""
        spans = [("dt", 0, 1), ("root_pos", 1, 4), ("root_rot", 4, 8)]
        start = 8
        for name, kind in self.joints:
            spans.append((name, start, start + _JOINT_WIDTH[kind]))
            start += _JOINT_WIDTH[kind]
        return tuple(spans)

    @property
    def width(self) -> int:
        """Numbers per frame row."""
        return self.fields[-1][2]

    def field_at(self, column: int) -> tuple[str, int, int]:
        for span in self.fields:
            if span[1] <= column < span[2]:
                return span
        raise IndexError(f"column {column} is outside a {self.width}-column frame")


HUMANOID3D_LAYOUT = ClipLayout(
    joints=(
        ("chest", BALL),
        ("neck", BALL),
        ("right_hip", BALL),
        ("right_knee", HINGE),
        ("right_ankle", BALL),
        ("right_shoulder", BALL),
        ("right_elbow", HINGE),
        ("left_hip", BALL),
        ("left_knee", HINGE),
        ("left_ankle", BALL),
        ("left_shoulder", BALL),
        ("left_elbow", HINGE),
    ),
    up_axis="y",
)

# The creatures' keyframed clips are authored z-up, one block per actuated joint in the MJCF's joint order
# (assets/characters/trex.xml, dragon.xml), so clip joints map 1:1 onto simulation joints.
TREX_LAYOUT = ClipLayout(
    joints=(
        ("chest", BALL), ("neck0", BALL), ("neck1", BALL), ("head", BALL),
        ("right_shoulder", BALL), ("right_elbow", HINGE), ("left_shoulder", BALL), ("left_elbow", HINGE),
        ("tail0", BALL), ("tail1", BALL), ("tail2", BALL), ("tail3", BALL), ("tail4", BALL),
        ("right_hip", BALL), ("right_knee", HINGE), ("right_ankle", BALL),
        ("left_hip", BALL), ("left_knee", HINGE), ("left_ankle", BALL),
    ),
    up_axis="z",
)  # fmt: skip

DRAGON_LAYOUT = ClipLayout(
    joints=(
        ("chest", BALL), ("neck0", BALL), ("neck1", BALL), ("neck2", BALL), ("head", BALL),
        ("right_shoulder", BALL), ("right_elbow", HINGE), ("right_wrist", BALL),
        ("left_shoulder", BALL), ("left_elbow", HINGE), ("left_wrist", BALL),
        ("right_wing_shoulder", BALL), ("right_wing_elbow", HINGE), ("right_wing_wrist", HINGE),
        ("right_wing_tip", HINGE),
        ("left_wing_shoulder", BALL), ("left_wing_elbow", HINGE), ("left_wing_wrist", HINGE),
        ("left_wing_tip", HINGE),
        ("tail0", BALL), ("tail1", BALL), ("tail2", BALL), ("tail3", BALL), ("tail4", BALL), ("tail5", BALL),
        ("right_hip", BALL), ("right_knee", HINGE), ("right_ankle", BALL),
        ("left_hip", BALL), ("left_knee", HINGE), ("left_ankle", BALL),
    ),
    up_axis="z",
)  # fmt: skip

# Clip formats by the name a character's YAML gives as `clip_layout`.
CLIP_LAYOUTS: dict[str, ClipLayout] = {"humanoid3d": HUMANOID3D_LAYOUT, "trex": TREX_LAYOUT,
                                       "dragon": DRAGON_LAYOUT}


@dataclass(frozen=True, eq=False)
class MotionClip:
    """One motion clip in mimic's conventions (z-up, xyzw unit quaternions, SI units).

    Arrays are float64 numpy and read-only; copy them into torch with ``torch.tensor(a)`` (``torch.from_numpy``
    warns on read-only arrays). Joint arrays keep the clip's joint order, split by type.
    """

    name: str
    source: str  # file the clip was read from ("" if built in memory)
    loop: bool  # True: the clip wraps ("Loop": "wrap"); False: it plays once ("none")
    frame_times: np.ndarray  # [F] start time of each frame, frame_times[0] == 0, strictly increasing
    root_pos: np.ndarray  # [F, 3]
    root_rot: np.ndarray  # [F, 4] xyzw
    joint_names: tuple[str, ...]
    joint_types: tuple[str, ...]  # 'ball' | 'hinge', parallel to joint_names
    joint_rot: np.ndarray  # [F, n_ball, 4] xyzw local rotations of the ball joints, clip order
    hinge_angle: np.ndarray  # [F, n_hinge] radians, clip order of the hinges

    def __post_init__(self):
        arrays = ("frame_times", "root_pos", "root_rot", "joint_rot", "hinge_angle")
        for field in arrays:
            # A private read-only copy keeps the frozen clip immutable without touching the caller's arrays.
            arr = np.array(getattr(self, field), dtype=np.float64)
            arr.flags.writeable = False
            object.__setattr__(self, field, arr)
        object.__setattr__(self, "joint_names", tuple(self.joint_names))
        object.__setattr__(self, "joint_types", tuple(self.joint_types))
        if len(self.joint_types) != len(self.joint_names) or not set(self.joint_types) <= set(_JOINT_WIDTH):
            raise ValueError(f"MotionClip {self.name!r}: joint_types {self.joint_types} do not match joint_names")
        f = self.frame_times.shape[0] if self.frame_times.ndim == 1 else -1
        expected = {
            "frame_times": (f,),
            "root_pos": (f, 3),
            "root_rot": (f, 4),
            "joint_rot": (f, len(self.ball_names), 4),
            "hinge_angle": (f, len(self.hinge_names)),
        }
        for field, shape in expected.items():
            if getattr(self, field).shape != shape:
                raise ValueError(
                    f"MotionClip {self.name!r}: {field} must have shape {shape}, got {getattr(self, field).shape}"
                )
        if f < 2 or self.frame_times[0] != 0.0 or not np.all(np.diff(self.frame_times) > 0):
            raise ValueError(f"MotionClip {self.name!r}: frame_times must start at 0 and increase (>= 2 frames)")

    @property
    def num_frames(self) -> int:
        return int(self.frame_times.shape[0])

    @property
    def duration(self) -> float:
        """Time from the first to the last frame (one cycle for a looping clip)."""
        return float(self.frame_times[-1])

    @property
    def fps(self) -> float:
        """Nominal frame rate, from the median frame interval (clips may contain a few uneven frames)."""
        return float(1.0 / np.median(np.diff(self.frame_times)))

    @property
    def ball_names(self) -> tuple[str, ...]:
        return tuple(n for n, t in zip(self.joint_names, self.joint_types) if t == BALL)

    @property
    def hinge_names(self) -> tuple[str, ...]:
        return tuple(n for n, t in zip(self.joint_names, self.joint_types) if t == HINGE)

    def ball_index(self, name: str) -> int:
        """Index of ball joint ``name`` along dim 1 of ``joint_rot``."""
        return _index_of(name, self.ball_names, "ball joint", self.name)

    def hinge_index(self, name: str) -> int:
        """Index of hinge joint ``name`` along dim 1 of ``hinge_angle``."""
        return _index_of(name, self.hinge_names, "hinge joint", self.name)


def _index_of(name: str, names: tuple[str, ...], what: str, clip: str) -> int:
    try:
        return names.index(name)
    except ValueError:
        raise KeyError(f"clip {clip!r} has no {what} {name!r}; it has {list(names)}") from None


def load_clip(name_or_path: str | Path, layout: ClipLayout = HUMANOID3D_LAYOUT) -> MotionClip:
    """Read a DeepMimic clip (a path, or a name as :func:`mimic.motion.clip_files.find_clip` resolves it) into a
    :class:`MotionClip`."""
    path = find_clip(name_or_path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ClipFormatError(f"{path}: cannot read the file: {exc}") from exc
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ClipFormatError(f"{path}: not UTF-8 text (byte {exc.start})") from exc
    return parse_clip(text, layout, name=_clip_name(path), source=str(path))


def _clip_name(path: Path) -> str:
    """The name a pybullet_data clip is known by (whether reached by name or by path), else the file stem."""
    if path.parent.name == "walker":
        return f"walker/{path.stem}"
    return path.stem.removeprefix("humanoid3d_")


# ---------------------------------------------------------------------------------------------------------
# Parsing


def parse_clip(text: str, layout: ClipLayout = HUMANOID3D_LAYOUT, name: str = "clip", source: str = "") -> MotionClip:
    """Parse the JSON text of a clip; ``source`` (the file) prefixes every error message."""
    where = source or name
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ClipFormatError(f"{where}: invalid JSON at line {exc.lineno}, column {exc.colno}: {exc.msg}") from exc
    except (ValueError, RecursionError) as exc:  # e.g. an integer literal too long to convert, absurd nesting
        raise ClipFormatError(f"{where}: invalid JSON: {exc}") from exc

    if not isinstance(data, dict):
        raise ClipFormatError(f"{where}: top level must be a JSON object, got {type(data).__name__}")
    for key in ("Loop", "Frames"):
        if key not in data:
            raise ClipFormatError(f"{where}: missing field '{key}'")
    loop = data["Loop"]
    if not isinstance(loop, str) or loop not in _LOOP_VALUES:
        raise ClipFormatError(f"{where}: field 'Loop' must be \"wrap\" or \"none\", got {loop!r}")

    frames = _frames_array(data["Frames"], layout, where)
    _check_finite(frames, layout, where)
    dt = frames[:, 0]
    _check_dt(dt, layout, where)
    frame_times = np.concatenate([[0.0], np.cumsum(dt[:-1])])
    stalled = np.flatnonzero(np.diff(frame_times) <= 0.0)
    if stalled.size:  # a positive dt lost in rounding next to a huge elapsed time
        raise ClipFormatError(
            f"{where}: frame {stalled[0]}, {_describe(layout, 0)}: dt {dt[stalled[0]]:g} does not advance the "
            f"clip time {frame_times[stalled[0]]:g} s"
        )

    root_pos = frames[:, 1:4]
    quats, quat_fields = _quaternion_columns(frames, layout)
    _check_quat_norms(quats, quat_fields, layout, where)
    quats = _unit(quats)[..., [1, 2, 3, 0]]  # wxyz -> xyzw
    if layout.up_axis == "y":
        root_pos = root_pos @ _Y_UP_TO_Z_UP_MATRIX.T
        quats = yup_to_zup_quat(torch.from_numpy(quats)).numpy()
    quats = _sign_continuous(_unit(quats))

    hinge_cols = [start for (_, kind), (_, start, _) in zip(layout.joints, layout.fields[3:]) if kind == HINGE]
    return MotionClip(
        name=name,
        source=source,
        loop=_LOOP_VALUES[loop],
        frame_times=frame_times,
        root_pos=np.ascontiguousarray(root_pos),
        root_rot=np.ascontiguousarray(quats[:, 0]),
        joint_names=layout.joint_names,
        joint_types=layout.joint_types,
        joint_rot=np.ascontiguousarray(quats[:, 1:]),
        hinge_angle=np.ascontiguousarray(frames[:, hinge_cols]),
    )


# (x, y, z) -> (x, -z, y): +90 deg about x takes the file's +y (up) onto +z.
_Y_UP_TO_Z_UP_MATRIX = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


def _describe(layout: ClipLayout, column: int) -> str:
    field, start, stop = layout.field_at(column)
    cols = f"column {start}" if stop - start == 1 else f"columns {start}-{stop - 1}"
    return f"field '{field}' ({cols})"


def _frames_array(frames, layout: ClipLayout, where: str) -> np.ndarray:
    """Check the shape and types of "Frames" entry by entry (so errors can point at one number) -> [F, W]."""
    if not isinstance(frames, list):
        raise ClipFormatError(f"{where}: field 'Frames' must be a list of frames, got {type(frames).__name__}")
    if len(frames) < 2:
        raise ClipFormatError(f"{where}: field 'Frames' needs at least 2 frames, got {len(frames)}")
    width = layout.width
    out = np.empty((len(frames), width), dtype=np.float64)
    for i, row in enumerate(frames):
        if not isinstance(row, list):
            raise ClipFormatError(
                f"{where}: frame {i}, field 'Frames': a frame must be a list of numbers, got {type(row).__name__}"
            )
        if len(row) != width:
            raise ClipFormatError(
                f"{where}: frame {i}, field 'Frames': expected {width} numbers per frame, got {len(row)}"
            )
        for j, value in enumerate(row):
            # bool is an int subclass in Python, but true/false in a clip is a corrupt file, not 1/0.
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ClipFormatError(
                    f"{where}: frame {i}, {_describe(layout, j)}: expected a number, got {value!r}"
                )
            try:
                out[i, j] = value
            except OverflowError:
                raise ClipFormatError(
                    f"{where}: frame {i}, {_describe(layout, j)}: number out of float range"
                ) from None
    return out


def _check_finite(frames: np.ndarray, layout: ClipLayout, where: str) -> None:
    bad = np.argwhere(~np.isfinite(frames))
    if bad.size:
        i, j = bad[0]
        raise ClipFormatError(f"{where}: frame {i}, {_describe(layout, j)}: value is {frames[i, j]}")


def _check_dt(dt: np.ndarray, layout: ClipLayout, where: str) -> None:
    """Every interval must be positive so frame times strictly increase; the last frame's dt is ignored
    (0 in most files, a real interval in some), but a negative one is still corrupt."""
    with np.errstate(over="ignore"):  # an overflowing total is reported below, not warned about
        total = float(dt[:-1].sum())
    bad = np.flatnonzero(dt[:-1] <= 0.0)
    if bad.size:
        i = bad[0]
        what = "is negative" if dt[i] < 0 else f"is 0 (total duration {total:g} s)"
        raise ClipFormatError(f"{where}: frame {i}, {_describe(layout, 0)}: dt {what}; frame intervals must be > 0")
    if not math.isfinite(total):
        raise ClipFormatError(f"{where}: {_describe(layout, 0)}: the frame intervals add up to more than a float holds")
    if dt[-1] < 0.0:
        raise ClipFormatError(f"{where}: frame {len(dt) - 1}, {_describe(layout, 0)}: dt is negative")


def _quaternion_columns(frames: np.ndarray, layout: ClipLayout) -> tuple[np.ndarray, list[int]]:
    """[F, 1 + n_ball, 4] wxyz quaternions (root first, then ball joints) and the start column of each."""
    starts = [start for field, start, stop in layout.fields[2:] if stop - start == 4]
    quats = np.stack([frames[:, s : s + 4] for s in starts], axis=1)
    return quats, starts


def _check_quat_norms(quats: np.ndarray, starts: list[int], layout: ClipLayout, where: str) -> None:
    bad = np.argwhere(_norm(quats) < _MIN_QUAT_NORM)
    if bad.size:
        i, k = bad[0]
        raise ClipFormatError(f"{where}: frame {i}, {_describe(layout, starts[k])}: quaternion has zero length")


def _norm(q: np.ndarray) -> np.ndarray:
    """Euclidean norm over the last axis that does not overflow for entries near the float limit."""
    scale = np.abs(q).max(axis=-1, keepdims=True)
    safe = np.where(scale > 0.0, scale, 1.0)
    return np.linalg.norm(q / safe, axis=-1) * scale[..., 0]


def _unit(q: np.ndarray) -> np.ndarray:
    scale = np.abs(q).max(axis=-1, keepdims=True)  # > 0: zero quaternions were rejected before
    q = q / scale
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def _sign_continuous(quats: np.ndarray) -> np.ndarray:
    """Flip signs along time so consecutive quaternions have a non-negative dot product (interpolation then
    follows the short arc); the first frame is taken with w >= 0. quats: [F, K, 4] xyzw."""
    dots = np.einsum("fkc,fkc->fk", quats[1:], quats[:-1])
    step = np.where(dots < 0.0, -1.0, 1.0)
    first = np.where(quats[:1, :, 3] < 0.0, -1.0, 1.0)
    sign = np.cumprod(np.concatenate([first, step], axis=0), axis=0)
    return quats * sign[..., None]
