"""Authoring keyframed clips (the creatures' gaits, the humanoid's throw): key poses at key phases -> a clip file.

A clip is described by :class:`ClipKeys` (read from YAML by :func:`load_keys`, see assets/motions/keys/): a cycle
length, a forward speed, and key poses at phases in [0, 1) of the cycle; or, for a clip that plays once
(``loop: false``), its duration and key poses at phases in [0, 1] of it. Values a person edits, all in degrees:

* a ball joint: its rotation vector relative to the rest pose, ``[x, y, z]`` (axis times angle). For a bend about
  one axis it is that angle: on the creatures (z-up, +x forward, +y left) ``y > 0`` pitches a child pointing
  forward nose-down and swings a leg hanging down backwards, ``x > 0`` rolls toward the right, ``z > 0`` yaws left;
* a hinge: its angle about the MJCF axis (the creatures' pitch hinges: ``> 0`` swings the child forward);
* the root: ``height``, ``sway`` (lateral) and ``forward`` offsets in metres, ``pitch``, ``roll`` and ``yaw`` in
  degrees.

:func:`author_clip` turns the keys into frames:

1. every keyed channel is interpolated at the frame phases by a periodic cubic Hermite spline with Catmull-Rom
   tangents (it passes through the keys and closes the loop with a continuous slope); a clip that plays once uses
   the open spline, flat at its first and last key (:func:`clamped_hermite`);
2. left joints are mirrored onto the right, a fraction of a cycle later (a gait: feet alternate) or in phase
   (wing beats); mirroring across the sagittal plane maps a rotation vector (x, y, z) to (-x, y, -z);
3. the root moves forward (+x) at the steady speed (plus the keyed ``forward`` offset);
4. contact clean-up: per foot, a stance interval of the cycle (a clip that plays once: one or more intervals in
   order, none wrapping). The leg chains (the joints from the foot up to
   the first branching body) and the root height are corrected, smoothly over the cycle, so that each foot stands
   flat and still on the ground during its stance (at its keyed position at mid-stance), clears the ground by a
   ``lift`` bump during its swing, and no foot geom ever sinks below the ground. It is a small least-squares
   problem over the cycle (contact residuals weighted far above the deviation from the keys), solved by L-BFGS.
5. the frames are sampled at ``fps`` over one cycle, plus a closing frame equal to the first moved forward by the
   cycle's displacement, as :class:`mimic.motion.library.MotionLibrary` expects of a looping clip; a clip that
   plays once is sampled at ``fps`` from its start to its end, both included.

The output is the DeepMimic clip JSON the loader reads (z-up, wxyz quaternions, one block per actuated joint in
MJCF order, see :data:`mimic.motion.clip.TREX_LAYOUT`).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import roma
import torch
import yaml

from mimic.motion import rotations as rot
from mimic.motion.skeleton import BALL, FIXED, Skeleton

__all__ = [
    "ROOT_CHANNELS",
    "KeyframeError",
    "MirrorGroup",
    "FootKeys",
    "ClipKeys",
    "CreatureModel",
    "AuthoredClip",
    "periodic_hermite",
    "clamped_hermite",
    "mirror_rotvec",
    "hinge_mirror_sign",
    "stance_mask",
    "swing_progress",
    "interval_stance",
    "load_keys",
    "author_clip",
    "clip_json",
    "write_clip",
]

ROOT_CHANNELS = ("height", "sway", "forward", "pitch", "roll", "yaw")  # metres (3), then degrees (3)
SOURCE_SIDE, TARGET_SIDE = "left_", "right_"  # keys are authored on the left; the right is mirrored

# Clean-up weights (per squared metre / radian). Contact residuals dominate: a sole corner 1 mm off its target
# costs as much as bending a leg joint 0.3 rad away from its key, so the keys give way wherever the feet need it
# (at 1e4, the smoothing still let stance feet creep ~1.5 mm per frame just before lift-off: measured).
CONTACT_WEIGHT = 1.0e5
DELTA_WEIGHT = 1.0  # per rad^2 of leg-joint correction
ROOT_DELTA_WEIGHT = 10.0  # per m^2 of root-height correction
SMOOTH_WEIGHT = 30.0  # per (rad or m)^2 of the corrections' second difference between frames
LIMIT_WEIGHT = 1.0e3  # per rad^2 outside a hinge's MJCF range


class KeyframeError(ValueError):
    """Keys that do not describe a clip of their character (the message says which key and why)."""


@dataclass(frozen=True)
class MirrorGroup:
    """Joints (names without the side prefix) whose right side replays the left, ``shift`` cycles later."""

    joints: tuple[str, ...]
    shift: float


@dataclass(frozen=True)
class FootKeys:
    """A foot body, its stance intervals ``((touchdown, lift-off), ...)`` in phases and the height [m] its sole
    clears at mid-swing. A looping clip's foot has one interval, which may wrap past 1; a clip that plays once
    has one or more, in order, none wrapping."""

    body: str
    stance: tuple[tuple[float, float], ...]
    lift: float


@dataclass(frozen=True)
class ClipKeys:
    """Everything an authored clip is made of (see the module docstring for units and signs)."""

    name: str
    character: str
    cycle_s: float  # s, the cycle's length (a clip that plays once: its duration)
    speed: float  # m/s along +x (0 for a clip that plays once: its root travels by the `forward` channel)
    fps: float
    root: dict[str, tuple[tuple[float, float], ...]]  # channel -> ((phase, value), ...)
    joints: dict[str, tuple[tuple[float, tuple[float, ...]], ...]]  # joint -> ((phase, values), ...)
    mirror: tuple[MirrorGroup, ...] = ()
    feet: tuple[FootKeys, ...] = ()
    loop: bool = True  # False: the clip plays once

    @property
    def num_frames(self) -> int:
        """Frame intervals per cycle or clip (the written clip has one more frame: a looping clip's closing frame,
        a clip that plays once its last)."""
        return int(round(self.cycle_s * self.fps))

    def frame_phases(self) -> torch.Tensor:
        """[F] float64 phases of the frames before clean-up: one cycle without its closing frame, or the whole clip
        with both ends."""
        n = self.num_frames
        return torch.arange(n + (0 if self.loop else 1), dtype=torch.float64) / n


# ----------------------------------------------------------------------------------------------- curves


def periodic_hermite(key_phases: torch.Tensor, key_values: torch.Tensor, phases: torch.Tensor) -> torch.Tensor:
    """Periodic cubic Hermite spline through ``key_values`` [K, D] at ``key_phases`` [K] (in [0, 1), any order),
    evaluated at ``phases`` [F] (wrapped into [0, 1)) -> [F, D].

    Tangents are Catmull-Rom's for uneven spacing, (p[k+1] - p[k-1]) / (t[k+1] - t[k-1]), with the keys repeated
    one cycle before and after, so the curve and its slope are continuous across the loop. One key: a constant.
    """
    order = torch.argsort(key_phases)
    t, p = key_phases[order], key_values[order]
    k = t.shape[0]
    if k == 1:
        return p.expand(phases.shape[0], -1).clone()
    t_ext = torch.cat([t[-1:] - 1.0, t, t[:1] + 1.0])
    p_ext = torch.cat([p[-1:], p, p[:1]])
    tangents = (p_ext[2:] - p_ext[:-2]) / (t_ext[2:] - t_ext[:-2])[:, None]  # [K, D], per unit phase
    m_ext = torch.cat([tangents, tangents[:1]])
    t_seg = torch.cat([t, t[:1] + 1.0])
    p_seg = torch.cat([p, p[:1]])
    u = torch.remainder(phases, 1.0)
    u = torch.where(u < t[0], u + 1.0, u)  # phases before the first key belong to the wrapping segment
    i = (torch.searchsorted(t_seg, u, right=True) - 1).clamp(0, k - 1)
    return _hermite_segments(t_seg, p_seg, m_ext, i, u)


def _hermite_segments(t: torch.Tensor, p: torch.Tensor, m: torch.Tensor, i: torch.Tensor, u: torch.Tensor
                      ) -> torch.Tensor:
    """[F, D] cubic Hermite interpolation at phases ``u`` [F] on segments ``i`` [F] of knots ``t`` [S + 1],
    values ``p`` and slopes ``m`` [S + 1, D] (per unit phase)."""
    h = t[i + 1] - t[i]
    s = ((u - t[i]) / h)[:, None]
    h00 = 2 * s**3 - 3 * s**2 + 1
    h10 = s**3 - 2 * s**2 + s
    h01 = -2 * s**3 + 3 * s**2
    h11 = s**3 - s**2
    return h00 * p[i] + h10 * h[:, None] * m[i] + h01 * p[i + 1] + h11 * h[:, None] * m[i + 1]


def clamped_hermite(key_phases: torch.Tensor, key_values: torch.Tensor, phases: torch.Tensor) -> torch.Tensor:
    """Open cubic Hermite spline through ``key_values`` [K, D] at ``key_phases`` [K] (any order), evaluated at
    ``phases`` [F] -> [F, D], for a clip that plays once: Catmull-Rom tangents at the inner keys, zero slope at the
    first and last key (the motion starts and ends at rest), the end values held outside the keys. One key: a
    constant."""
    order = torch.argsort(key_phases)
    t, p = key_phases[order], key_values[order]
    k = t.shape[0]
    if k == 1:
        return p.expand(phases.shape[0], -1).clone()
    tangents = torch.zeros_like(p)
    tangents[1:-1] = (p[2:] - p[:-2]) / (t[2:] - t[:-2])[:, None]
    u = phases.clamp(float(t[0]), float(t[-1]))
    i = (torch.searchsorted(t, u, right=True) - 1).clamp(0, k - 2)
    return _hermite_segments(t, p, tangents, i, u)


def mirror_rotvec(v: torch.Tensor) -> torch.Tensor:
    """The rotation vector [..., 3] of the mirror image across the sagittal (x-z) plane: a rotation vector is a
    pseudovector, so reflecting y -> -y flips its x and z components."""
    return v * torch.tensor([-1.0, 1.0, -1.0], dtype=v.dtype, device=v.device)


def hinge_mirror_sign(source_axis, target_axis) -> float:
    """+1 or -1: the factor that turns a source hinge angle into its mirror's, given both MJCF axes."""
    mirrored = np.array([-source_axis[0], source_axis[1], -source_axis[2]], dtype=np.float64)
    dot = float(mirrored @ np.asarray(target_axis, dtype=np.float64))
    if abs(abs(dot) - 1.0) > 1e-6:
        raise KeyframeError(f"hinge axes {tuple(source_axis)} and {tuple(target_axis)} are not mirror images")
    return math.copysign(1.0, dot)


def stance_mask(phases: torch.Tensor, stance: tuple[float, float]) -> torch.Tensor:
    """[F] bool: the phase lies in the (possibly wrapping) closed stance interval (touchdown, lift-off)."""
    on, off = stance
    duty = (off - on) % 1.0
    return torch.remainder(phases - on, 1.0) <= duty + 1e-9


def swing_progress(phases: torch.Tensor, stance: tuple[float, float]) -> torch.Tensor:
    """[F] progress through the swing in [0, 1] (0 at lift-off, 1 at touchdown); 0 during stance."""
    on, off = stance
    duty = (off - on) % 1.0
    since_touchdown = torch.remainder(phases - on, 1.0)
    return ((since_touchdown - duty) / (1.0 - duty)).clamp(0.0, 1.0)


def interval_stance(phases: torch.Tensor, intervals: tuple[tuple[float, float], ...], loop: bool
                    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """A foot's stance over ``phases`` [F]: (in stance [F] bool, swing progress [F] in [0, 1], the (unwrapped)
    phase of the middle of each frame's stance interval [F], meaningful in stance only). A looping clip's foot
    has one interval, which may wrap (:func:`stance_mask`, :func:`swing_progress`); a clip that plays once has
    intervals in order, and a swing runs between two of them (none before the first or after the last)."""
    if loop:
        (on, off), = intervals
        duty = (off - on) % 1.0
        mid = phases - torch.remainder(phases - on, 1.0) + 0.5 * duty
        return stance_mask(phases, (on, off)), swing_progress(phases, (on, off)), mid
    on = torch.zeros_like(phases, dtype=torch.bool)
    progress = torch.zeros_like(phases)
    mid = torch.zeros_like(phases)
    for n, (a, b) in enumerate(intervals):
        inside = (phases >= a - 1e-9) & (phases <= b + 1e-9)
        on |= inside
        mid = torch.where(inside, torch.full_like(phases, 0.5 * (a + b)), mid)
        if n + 1 < len(intervals):
            nxt = intervals[n + 1][0]
            between = (phases > b) & (phases < nxt)
            progress = torch.where(between, (phases - b) / (nxt - b), progress)
    return on, progress, mid


# ----------------------------------------------------------------------------------------------- keys (YAML)


def _number(value, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise KeyframeError(f"{where}: expected a number, got {value!r}")
    return float(value)


def _phase(value, where: str) -> float:
    p = _number(value, where)
    if not 0.0 <= p < 1.0:
        raise KeyframeError(f"{where}: a phase must be in [0, 1), got {p:g}")
    return p


def load_keys(path: str | Path) -> ClipKeys:
    """Read the keys of a clip from YAML (the clip is named after the file's stem)."""
    path = Path(path)
    data = yaml.safe_load(path.read_text())
    where = str(path)
    if not isinstance(data, dict):
        raise KeyframeError(f"{where}: top level must be a mapping")
    loop = data.get("loop", True)
    if not isinstance(loop, bool):
        raise KeyframeError(f"{where}: loop must be true or false, got {loop!r}")
    # A looping clip has a cycle and a speed; a clip that plays once has a duration, its root keyed (`forward`).
    length_key, required = ("cycle_s", ("speed",)) if loop else ("duration_s", ())
    for key in ("character", length_key, *required, "fps", "keys"):
        if key not in data:
            raise KeyframeError(f"{where}: missing field '{key}'")
    unknown = set(data) - {"character", length_key, *required, "fps", "keys", "mirror", "feet", "loop"}
    if unknown:
        raise KeyframeError(f"{where}: unknown fields {sorted(unknown)}")
    cycle_s = _number(data[length_key], f"{where}: {length_key}")
    fps = _number(data["fps"], f"{where}: fps")
    if cycle_s <= 0 or fps <= 0 or abs(cycle_s * fps - round(cycle_s * fps)) > 1e-6 or round(cycle_s * fps) < 4:
        raise KeyframeError(f"{where}: {length_key} x fps must be a whole number of frames >= 4, got "
                            f"{cycle_s * fps:g}")
    phase_of = _phase if loop else _clip_phase

    root: dict[str, list] = {}
    joints: dict[str, list] = {}
    if not isinstance(data["keys"], list) or not data["keys"]:
        raise KeyframeError(f"{where}: 'keys' must be a non-empty list of key poses")
    for n, key in enumerate(data["keys"]):
        kw = f"{where}: keys[{n}]"
        if not isinstance(key, dict) or "phase" not in key or set(key) - {"phase", "root", "joints"}:
            raise KeyframeError(f"{kw}: a key pose is {{phase, root, joints}}, got {key!r}")
        phase = phase_of(key["phase"], f"{kw}.phase")
        for channel, value in (key.get("root") or {}).items():
            if channel not in ROOT_CHANNELS:
                raise KeyframeError(f"{kw}.root: unknown channel '{channel}' (channels: {list(ROOT_CHANNELS)})")
            root.setdefault(channel, []).append((phase, _number(value, f"{kw}.root.{channel}")))
        for joint, value in (key.get("joints") or {}).items():
            values = value if isinstance(value, list) else [value]
            joints.setdefault(str(joint), []).append(
                (phase, tuple(_number(v, f"{kw}.joints.{joint}") for v in values)))
    for table in (root, joints):
        for channel, keys in table.items():
            phases = [p for p, _ in keys]
            if len(set(phases)) != len(phases):
                raise KeyframeError(f"{where}: channel '{channel}' is keyed twice at the same phase")

    mirror = []
    for n, group in enumerate(data.get("mirror") or []):
        if not isinstance(group, dict) or set(group) != {"joints", "shift"}:
            raise KeyframeError(f"{where}: mirror[{n}] must be {{joints: [...], shift: cycles}}, got {group!r}")
        shift = _number(group["shift"], f"{where}: mirror[{n}].shift")
        if not loop and shift != 0.0:
            raise KeyframeError(f"{where}: mirror[{n}].shift must be 0 in a clip that plays once (no cycle to shift "
                                f"along), got {shift:g}")
        mirror.append(MirrorGroup(tuple(str(j) for j in group["joints"]), shift))
    feet = []
    for n, foot in enumerate(data.get("feet") or []):
        if not isinstance(foot, dict) or set(foot) != {"body", "stance", "lift"}:
            raise KeyframeError(f"{where}: feet[{n}] must be {{body, stance: [touchdown, lift-off], lift}}")
        stance = _stance(foot["stance"], loop, f"{where}: feet[{n}].stance")
        feet.append(FootKeys(str(foot["body"]), stance, _number(foot["lift"], f"{where}: feet[{n}].lift")))
    return ClipKeys(
        name=path.stem,
        character=str(data["character"]),
        cycle_s=cycle_s,
        speed=_number(data["speed"], f"{where}: speed") if loop else 0.0,
        fps=fps,
        root={c: tuple(k) for c, k in root.items()},
        joints={j: tuple(k) for j, k in joints.items()},
        mirror=tuple(mirror),
        feet=tuple(feet),
        loop=loop,
    )


def _clip_phase(value, where: str) -> float:
    p = _number(value, where)
    if not 0.0 <= p <= 1.0:
        raise KeyframeError(f"{where}: a phase of a clip that plays once must be in [0, 1], got {p:g}")
    return p


def _stance(value, loop: bool, where: str) -> tuple[tuple[float, float], ...]:
    """Stance intervals: a looping clip's one ``[touchdown, lift-off]`` (it may wrap); a clip that plays once
    ``[[touchdown, lift-off], ...]`` in order, or one such pair."""
    if loop:
        if not isinstance(value, list) or len(value) != 2:
            raise KeyframeError(f"{where} must be [touchdown, lift-off] phases")
        on, off = (_phase(v, where) for v in value)
        if on == off:
            raise KeyframeError(f"{where}: touchdown and lift-off coincide")
        return ((on, off),)
    pairs = value if isinstance(value, list) and value and isinstance(value[0], list) else [value]
    out: list[tuple[float, float]] = []
    for pair in pairs:
        if not isinstance(pair, list) or len(pair) != 2:
            raise KeyframeError(f"{where} must be [[touchdown, lift-off], ...] phases")
        on, off = (_clip_phase(v, where) for v in pair)
        if not on < off or (out and on <= out[-1][1]):
            raise KeyframeError(f"{where}: intervals must be in order, each with touchdown < lift-off and after the "
                                f"last one's lift-off, got {pairs}")
        out.append((on, off))
    return tuple(out)


# ----------------------------------------------------------------------------------------------- the character


@dataclass(frozen=True)
class CreatureModel:
    """What authoring needs from a character's MJCF: its skeleton, actuated joints, hinge axes and ranges, the
    rest root height and the corners of each body's box geoms (feet must be boxes)."""

    skeleton: Skeleton
    hinge_axes: dict[str, tuple[float, float, float]]
    hinge_ranges: dict[str, tuple[float, float]]  # rad; absent for unlimited hinges
    rest_root: tuple[float, float, float]
    box_corners: dict[str, np.ndarray]  # body -> [8 x boxes, 3] corners in the body frame

    @classmethod
    def from_mjcf(cls, path: str | Path) -> CreatureModel:
        import mujoco

        model = mujoco.MjModel.from_xml_path(str(path))
        skeleton = Skeleton.from_mujoco(model, source=str(path))
        axes, ranges = {}, {}
        for j in range(model.njnt):
            if int(model.jnt_type[j]) != int(mujoco.mjtJoint.mjJNT_HINGE):
                continue
            name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j)
            axes[name] = tuple(float(a) for a in model.jnt_axis[j])
            if model.jnt_limited[j]:
                ranges[name] = (float(model.jnt_range[j, 0]), float(model.jnt_range[j, 1]))
        corners: dict[str, list] = {}
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=np.float64)
        for g in range(model.ngeom):
            if int(model.geom_type[g]) != int(mujoco.mjtGeom.mjGEOM_BOX):
                continue
            w, x, y, z = model.geom_quat[g]
            local = rot.quat_rotate(torch.tensor([x, y, z, w], dtype=torch.float64),
                                    torch.tensor(signs * model.geom_size[g], dtype=torch.float64))
            body = skeleton.body_names[int(model.geom_bodyid[g]) - 1]
            corners.setdefault(body, []).append(local.numpy() + model.geom_pos[g])
        return cls(
            skeleton=skeleton,
            hinge_axes=axes,
            hinge_ranges=ranges,
            rest_root=tuple(float(v) for v in model.body_pos[1]),
            box_corners={b: np.concatenate(c) for b, c in corners.items()},
        )

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Actuated joints, MJCF order (= the clip layout's order)."""
        return self.skeleton.layout.names

    @property
    def joint_types(self) -> tuple[str, ...]:
        return self.skeleton.layout.types

    @property
    def joint_bodies(self) -> tuple[int, ...]:
        """Skeleton body of each actuated joint."""
        return self.skeleton.layout.body_ids

    def leg_chain(self, foot: str) -> list[str]:
        """Joints from the foot up to (and including) the first joint whose parent body branches: the leg the
        contact clean-up may bend (hip or shoulder, knee or elbow, ankle or wrist)."""
        sk = self.skeleton
        children = [0] * sk.num_bodies
        for p in sk.parents:
            if p >= 0:
                children[p] += 1
        b, chain = sk.body_index(foot), []
        while sk.parents[b] >= 0:
            chain.append(sk.body_names[b])
            if children[sk.parents[b]] > 1 or sk.parents[sk.parents[b]] < 0:
                break
            b = sk.parents[b]
        joint_of_body = {sk.body_names[b]: n for n, b in zip(self.joint_names, self.joint_bodies)}
        return [joint_of_body[name] for name in reversed(chain) if name in joint_of_body]


# ----------------------------------------------------------------------------------------------- authoring


@dataclass(frozen=True)
class AuthoredClip:
    """An authored cycle or clip that plays once: ``joint_q`` [F + 1, num_coords] (skeleton layout; a cycle's last
    row closes the loop) and how well the contact clean-up did."""

    keys: ClipKeys
    joint_q: torch.Tensor
    max_stance_error: float  # m, largest distance of a stance foot's sole corner from its planted target
    min_sole_height: float  # m, lowest foot-geom point over all frames (negative: penetration)


class _Channels:
    """The keyed and mirrored joint channels of a clip, as one vector per phase: a ball's rotation vector (3) or
    a hinge angle (1) per actuated joint, in radians, in MJCF joint order."""

    def __init__(self, keys: ClipKeys, model: CreatureModel):
        self.keys, self.model = keys, model
        self.width = {n: 3 if t == BALL else 1 for n, t in zip(model.joint_names, model.joint_types)}
        starts = np.cumsum([0] + [self.width[n] for n in model.joint_names])
        self.cols = {n: (int(s), int(s) + self.width[n]) for n, s in zip(model.joint_names, starts)}
        self.dim = int(starts[-1])
        for joint, joint_keys in keys.joints.items():
            if joint not in self.width:
                raise KeyframeError(f"{keys.name}: unknown joint '{joint}' (joints of {keys.character}: "
                                    f"{list(model.joint_names)})")
            for phase, values in joint_keys:
                if len(values) != self.width[joint]:
                    raise KeyframeError(f"{keys.name}: joint '{joint}' at phase {phase:g} needs "
                                        f"{self.width[joint]} value(s) (degrees), got {len(values)}")
        self.mirrored: dict[str, tuple[str, float, float]] = {}  # target -> (source, shift, hinge sign)
        for group in keys.mirror:
            for base in group.joints:
                src, dst = SOURCE_SIDE + base, TARGET_SIDE + base
                for j in (src, dst):
                    if j not in self.width:
                        raise KeyframeError(f"{keys.name}: mirror names '{base}', but {keys.character} has no "
                                            f"joint '{j}'")
                if dst in keys.joints:
                    raise KeyframeError(f"{keys.name}: '{dst}' is keyed and also mirrored from '{src}'")
                sign = 1.0
                if self.width[src] == 1:
                    sign = hinge_mirror_sign(model.hinge_axes[src], model.hinge_axes[dst])
                self.mirrored[dst] = (src, group.shift, sign)

    def at(self, phases: torch.Tensor) -> torch.Tensor:
        """[F, dim] channel values (radians) at ``phases``; unkeyed joints hold the rest pose (zeros)."""
        out = torch.zeros(phases.shape[0], self.dim, dtype=torch.float64)
        for joint, (a, b) in self.cols.items():
            source, shift, sign = joint, 0.0, 1.0
            if joint in self.mirrored:
                source, shift, sign = self.mirrored[joint]
            if source not in self.keys.joints:
                continue
            kp = torch.tensor([p for p, _ in self.keys.joints[source]], dtype=torch.float64)
            kv = torch.tensor([v for _, v in self.keys.joints[source]], dtype=torch.float64)
            value = torch.deg2rad(_spline(self.keys)(kp, kv, phases - shift))
            if joint in self.mirrored:
                value = mirror_rotvec(value) if b - a == 3 else sign * value
            out[:, a:b] = value
        return out


def _spline(keys: ClipKeys):
    return periodic_hermite if keys.loop else clamped_hermite


def _root_channel(keys: ClipKeys, channel: str, phases: torch.Tensor) -> torch.Tensor:
    if channel not in keys.root:
        return torch.zeros_like(phases)
    kp = torch.tensor([p for p, _ in keys.root[channel]], dtype=torch.float64)
    kv = torch.tensor([[v] for _, v in keys.root[channel]], dtype=torch.float64)
    return _spline(keys)(kp, kv, phases)[:, 0]


def _joint_q(model: CreatureModel, values: torch.Tensor, root_pos: torch.Tensor, root_rot: torch.Tensor,
             cols: dict[str, tuple[int, int]]) -> torch.Tensor:
    """[F, num_coords] skeleton coordinates from channel values [F, dim] and the root pose."""
    sk = model.skeleton
    parts = [None] * sk.num_bodies
    for name, kind, body in zip(model.joint_names, model.joint_types, model.joint_bodies):
        a, b = cols[name]
        parts[body] = rot.quat_from_rotvec(values[:, a:b]) if kind == BALL else values[:, a:b]
    parts[0] = torch.cat([root_pos, root_rot], 1)
    missing = [sk.body_names[b] for b, p in enumerate(parts) if p is None and sk.joint_types[b] != FIXED]
    if missing:
        raise KeyframeError(f"bodies {missing} have joints the model does not list")
    return torch.cat([p for p in parts if p is not None], 1)


def _keyed_pose(keys: ClipKeys, model: CreatureModel, channels: _Channels, phases: torch.Tensor):
    """(channel values [F, dim], root position [F, 3], root rotation [F, 4]) of the keys alone, the root
    moving forward with the phase (unwrapped: phase 1.25 is a quarter into the second cycle)."""
    values = channels.at(phases)
    x0, y0, z0 = model.rest_root
    root_pos = torch.stack([x0 + keys.speed * keys.cycle_s * phases + _root_channel(keys, "forward", phases),
                            y0 + _root_channel(keys, "sway", phases),
                            z0 + _root_channel(keys, "height", phases)], 1)
    euler = torch.stack([_root_channel(keys, c, phases) for c in ("yaw", "pitch", "roll")], 1)
    root_rot = roma.euler_to_unitquat("ZYX", euler, degrees=True)
    return values, root_pos, root_rot


def _foot_points(model: CreatureModel, sk_pos, sk_rot, feet: list[str]) -> torch.Tensor:
    """[F, n_feet, P, 3] world corners of every foot's boxes."""
    out = []
    for foot in feet:
        b = model.skeleton.body_index(foot)
        corners = torch.tensor(model.box_corners[foot], dtype=sk_pos.dtype)
        out.append(sk_pos[:, b, None] + rot.quat_rotate(sk_rot[:, b, None], corners[None]))
    return torch.stack(out, 1)


def _all_feet(keys: ClipKeys, channels: _Channels) -> list[FootKeys]:
    """The authored feet plus the mirror image of each foot whose leg is mirrored (stance shifted likewise)."""
    feet = list(keys.feet)
    for foot in keys.feet:
        target = TARGET_SIDE + foot.body.removeprefix(SOURCE_SIDE)
        if foot.body.startswith(SOURCE_SIDE) and target in channels.mirrored:
            shift = channels.mirrored[target][1]
            feet.append(FootKeys(target, tuple(tuple((p + shift) % 1.0 for p in pair) for pair in foot.stance),
                                 foot.lift))
    return feet


def author_clip(keys: ClipKeys, model: CreatureModel, iterations: int = 400) -> AuthoredClip:
    """Interpolate, mirror, move and clean up the keys into one looping cycle, or the clip that plays once (see
    the module docstring)."""
    channels = _Channels(keys, model)
    sk = model.skeleton
    phases = keys.frame_phases()
    n = phases.shape[0]
    values, root_pos, root_rot = _keyed_pose(keys, model, channels, phases)
    feet = _all_feet(keys, channels)
    for foot in feet:
        if foot.body not in model.box_corners:
            raise KeyframeError(f"{keys.name}: foot '{foot.body}' has no box geom to stand on")
    names = [f.body for f in feet]
    stride = keys.speed * keys.cycle_s

    # Planted targets: each stance puts the foot flat (rest orientation) where the keys have it at mid-stance.
    per_foot = [interval_stance(phases, f.stance, keys.loop) for f in feet]
    stance = torch.stack([on for on, _, _ in per_foot], 1)  # [F, n_feet]
    corners = [torch.tensor(model.box_corners[f], dtype=torch.float64) for f in names]
    if len({c.shape for c in corners}) != 1:
        raise KeyframeError(f"{keys.name}: every foot needs the same number of boxes")
    corners = torch.stack(corners)  # [n_feet, P, 3]
    bottom = corners[..., 2] <= corners[..., 2].amin(-1, keepdim=True) + 1e-9  # [n_feet, P] sole corners
    mid = torch.stack([m for _, _, m in per_foot], 1)  # [F, n_feet] unwrapped phase of each frame's stance middle
    mid_values, mid_root, mid_rot = _keyed_pose(keys, model, channels, mid.reshape(-1))
    mid_pos, _ = sk.forward_kinematics(_joint_q(model, mid_values, mid_root, mid_rot, channels.cols))
    foot_ids = [sk.body_index(f) for f in names]
    mid_pos = mid_pos.reshape(n, len(feet), sk.num_bodies, 3)[:, torch.arange(len(feet)), foot_ids]  # [F, nf, 3]
    targets = mid_pos[:, :, None, :2] + corners[None, :, :, :2]  # [F, nf, P, 2]

    # Start from the keyed heights lowered (or raised) as a whole so the stance soles are at the ground on average.
    pos, quat = sk.forward_kinematics(_joint_q(model, values, root_pos, root_rot, channels.cols))
    sole_z = _foot_points(model, pos, quat, names)[..., 2].amin(-1)  # [F, nf]
    root_pos = root_pos.clone()
    root_pos[:, 2] -= sole_z[stance].mean()

    clearance = torch.stack([f.lift * torch.sin(math.pi * progress) for f, (_, progress, _) in zip(feet, per_foot)], 1)
    leg_cols = sorted({c for f in names for j in model.leg_chain(f) for c in range(*channels.cols[j])})
    leg_cols = torch.tensor(leg_cols, dtype=torch.long)
    hinge_limits = [(channels.cols[j][0], lo, hi) for j, (lo, hi) in model.hinge_ranges.items()]
    delta = torch.zeros(n, len(leg_cols), dtype=torch.float64, requires_grad=True)
    dz = torch.zeros(n, dtype=torch.float64, requires_grad=True)

    def pose(delta, dz):
        v = values.index_add(1, leg_cols, delta)
        p = torch.cat([root_pos[:, :2], (root_pos[:, 2] + dz)[:, None]], 1)
        return v, p

    def second_difference(x):
        if keys.loop:
            return torch.roll(x, 1, 0) - 2 * x + torch.roll(x, -1, 0)
        return x[:-2] - 2 * x[1:-1] + x[2:]

    def objective():
        v, p = pose(delta, dz)
        body_pos, body_rot = sk.forward_kinematics(_joint_q(model, v, p, root_rot, channels.cols))
        points = _foot_points(model, body_pos, body_rot, names)  # [F, nf, P, 3]
        on = stance[:, :, None] & bottom[None]
        planted = ((points[..., :2] - targets) ** 2).sum(-1) + points[..., 2] ** 2
        loss = CONTACT_WEIGHT * (planted * on).sum()
        loss = loss + CONTACT_WEIGHT * (torch.relu(-points[..., 2]) ** 2).sum()
        lift = torch.relu(clearance[:, :, None] - points[..., 2]) * ~stance[:, :, None]
        loss = loss + CONTACT_WEIGHT * (lift**2).sum()
        for col, lo, hi in hinge_limits:
            loss = loss + LIMIT_WEIGHT * (torch.relu(v[:, col] - hi) ** 2 + torch.relu(lo - v[:, col]) ** 2).sum()
        loss = loss + DELTA_WEIGHT * (delta**2).sum() + ROOT_DELTA_WEIGHT * (dz**2).sum()
        return loss + SMOOTH_WEIGHT * ((second_difference(delta) ** 2).sum() + (second_difference(dz) ** 2).sum())

    optimizer = torch.optim.LBFGS([delta, dz], lr=1.0, max_iter=iterations, history_size=50,
                                  tolerance_grad=1e-10, tolerance_change=1e-14, line_search_fn="strong_wolfe")

    def closure():
        optimizer.zero_grad()
        loss = objective()
        loss.backward()
        return loss

    optimizer.step(closure)
    with torch.no_grad():
        v, p = pose(delta, dz)
        body_pos, body_rot = sk.forward_kinematics(_joint_q(model, v, p, root_rot, channels.cols))
        points = _foot_points(model, body_pos, body_rot, names)
        on = stance[:, :, None] & bottom[None]
        err = torch.sqrt(((points[..., :2] - targets) ** 2).sum(-1) + points[..., 2] ** 2)[on]
        joint_q = _joint_q(model, v, p, root_rot, channels.cols)
        if keys.loop:
            closing = joint_q[:1].clone()
            closing[:, 0] += stride
            joint_q = torch.cat([joint_q, closing])
    return AuthoredClip(keys=keys, joint_q=joint_q, max_stance_error=float(err.max()) if err.numel() else 0.0,
                        min_sole_height=float(points[..., 2].min()))


# ----------------------------------------------------------------------------------------------- output


def clip_json(clip: AuthoredClip, model: CreatureModel, decimals: int = 6) -> str:
    """The DeepMimic clip JSON of an authored cycle: rows ``dt, root p, root q wxyz, per joint q wxyz | angle``."""
    sk = model.skeleton
    q = clip.joint_q
    dt = 1.0 / clip.keys.fps
    rows = []
    for f in range(q.shape[0]):
        row = [dt, *q[f, 0:3].tolist()]
        x, y, z, w = q[f, 3:7].tolist()
        row += [w, x, y, z]
        for kind, body in zip(model.joint_types, model.joint_bodies):
            s = sk.coord_start[body]
            if kind == BALL:
                x, y, z, w = q[f, s : s + 4].tolist()
                row += [w, x, y, z]
            else:
                row.append(float(q[f, s]))
        # dt at full precision: rounded, 30 intervals of 0.033333 s would shorten a 1 s cycle by 10 us.
        rows.append("[" + ", ".join([repr(dt)] + [_short(v, decimals) for v in row[1:]]) + "]")
    loop = "wrap" if clip.keys.loop else "none"
    return f'{{\n"Loop": "{loop}",\n"Frames": [\n' + ",\n".join(rows) + "\n]\n}\n"


def _short(value: float, decimals: int) -> str:
    """``value`` rounded to ``decimals`` places without trailing zeros (and without a "-0")."""
    text = f"{round(value, decimals) + 0.0:.{decimals}f}".rstrip("0").rstrip(".")
    return "0" if text in ("", "-0") else text


def write_clip(path: str | Path, clip: AuthoredClip, model: CreatureModel) -> Path:
    path = Path(path)
    text = clip_json(clip, model)
    json.loads(text)  # the writer's own output must parse
    path.write_text(text)
    return path
