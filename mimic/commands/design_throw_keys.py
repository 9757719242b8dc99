"""Write the humanoid's overarm throw keys, assets/motions/keys/humanoid_throw.yaml, from the poses below.

    python scripts/design_throw_keys.py && python scripts/author_creature_clips.py humanoid_throw

No throwing clip ships with DeepMimic's data, so the throw is keyframed. Joint rotations are hard to key by hand
for an arm that swings through 150 degrees, so each key pose here says where things are instead: the root's
offsets and angles, the chest's rotation, the head's heading, and for each hand and ankle a target point and a
pole (where the elbow or knee points). Two-segment IK (mimic.authoring.limb_ik) turns the targets into shoulder,
elbow, hip and knee angles; the ankles keep the feet flat and facing +x; the result is the keys file, which
mimic.authoring.keyframes turns into the clip (interpolation, and the feet planted exactly during their stances).

The throw is toward +x, right-handed, 2.5 s: set (hands together at the chest), wind-up with the left knee raised
and the hips and shoulders turned away from the target, a stride of 0.6 m onto the left foot, the arm cocked
(elbow at shoulder height, forearm up) and laid back while the hips open, the whip (trunk rotation and lean, the
elbow extending) with the hand fastest at about 1.23 s, and the follow-through across the body to a balanced
finish. The right foot stays planted throughout.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
import roma
import torch

from mimic import ASSETS_DIR
from mimic.authoring.keyframes import ROOT_CHANNELS
from mimic.authoring.limb_ik import two_link
from mimic.cli import run_program
from mimic.motion.skeleton import Skeleton

OUT = ASSETS_DIR / "motions" / "keys" / "humanoid_throw.yaml"
DURATION_S, FPS = 2.5, 60
SKELETON = Skeleton.from_mjcf(ASSETS_DIR / "characters" / "humanoid.xml")
FLAT_ANKLE_HEIGHT = 0.05  # m, the ankle's height when the foot box (bottom 0.05 m below it) stands flat


def _offset(body: str) -> np.ndarray:
    return SKELETON.local_pos[SKELETON.body_index(body)].double().numpy()


def _euler(yaw: float, pitch: float = 0.0, roll: float = 0.0) -> np.ndarray:
    return roma.euler_to_rotmat("ZYX", torch.tensor([yaw, pitch, roll], dtype=torch.float64), degrees=True).numpy()


def _rotation(rotvec_deg) -> np.ndarray:
    return roma.rotvec_to_rotmat(torch.tensor(np.radians(rotvec_deg), dtype=torch.float64)).numpy()


def _rotvec_deg(matrix: np.ndarray) -> np.ndarray:
    return np.degrees(roma.rotmat_to_rotvec(torch.tensor(matrix)).numpy())


class Pose:
    """One key pose: the root's offsets (m) and angles (deg), the chest's rotation vector (deg, in the root frame),
    the head's world (yaw, pitch), and hand / ankle targets with their poles (see the module docstring)."""

    def __init__(self, t: float, root: dict, chest, head=(0.0, 0.0)):
        self.t, self.root, self.chest, self.head = t, root, np.asarray(chest, dtype=np.float64), head
        self.root_rot = _euler(root.get("yaw", 0.0), root.get("pitch", 0.0), root.get("roll", 0.0))
        self.root_pos = _offset("root") + np.array([root.get("forward", 0.0), root.get("sway", 0.0),
                                                    root.get("height", 0.0)])
        self.chest_rot = self.root_rot @ _rotation(self.chest)
        self.chest_pos = self.root_pos + self.root_rot @ _offset("chest")
        self.hands: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self.ankles: dict[str, tuple[np.ndarray, np.ndarray]] = {}

    def shoulder(self, side: str) -> np.ndarray:
        return self.chest_pos + self.chest_rot @ _offset(f"{side}_shoulder")

    def hand(self, side: str, offset, pole, frame: str = "chest") -> Pose:
        """The wrist at ``offset`` from the shoulder, along the chest's axes (``frame="chest"``) or the world's
        (``"world"``); ``pole`` along the same axes."""
        axes = self.chest_rot if frame == "chest" else np.eye(3)
        self.hands[side] = (self.shoulder(side) + axes @ np.asarray(offset, float), axes @ np.asarray(pole, float))
        return self

    def ankle(self, side: str, xy, height: float = FLAT_ANKLE_HEIGHT, pole=(1.0, 0.0, 0.2)) -> Pose:
        """The ankle at world ``(x, y, height)``; the knee toward world ``pole``."""
        self.ankles[side] = (np.array([xy[0], xy[1], height], dtype=np.float64), np.asarray(pole, float))
        return self

    def _reached(self, limb, what: str):
        if limb.reach > 0.005:
            print(f"t = {self.t:.3f} s: the {what} target is {100 * limb.reach:.1f} cm out of reach")
        return limb

    def joints(self) -> dict[str, np.ndarray | float]:
        """Keyframe values (mimic.authoring.keyframes): ball joints as rotation vectors (deg), hinges (deg)."""
        head = _euler(*self.head)
        out: dict[str, np.ndarray | float] = {"chest": self.chest, "neck": _rotvec_deg(self.chest_rot.T @ head)}
        for side, (target, pole) in self.hands.items():
            limb = self._reached(two_link(self.shoulder(side), target, pole, -_offset(f"{side}_elbow")[2],
                                          -_offset(f"{side}_wrist")[2], bend_toward_x=True), f"{side} hand")
            out[f"{side}_shoulder"] = _rotvec_deg(self.chest_rot.T @ limb.frame)
            out[f"{side}_elbow"] = math.degrees(limb.bend)  # the hinge's axis is -y: + flexes toward +x
        for side, (target, pole) in self.ankles.items():
            hip = self.root_pos + self.root_rot @ _offset(f"{side}_hip")
            limb = self._reached(two_link(hip, target, pole, -_offset(f"{side}_knee")[2],
                                          -_offset(f"{side}_ankle")[2], bend_toward_x=False), f"{side} ankle")
            out[f"{side}_hip"] = _rotvec_deg(self.root_rot.T @ limb.frame)
            out[f"{side}_knee"] = -math.degrees(limb.bend)  # axis -y: a negative angle swings the shank back
            shank = limb.frame @ _rotation([0.0, math.degrees(limb.bend), 0.0])
            out[f"{side}_ankle"] = _rotvec_deg(shank.T)  # the foot flat, facing +x
        return out


RIGHT_FOOT = (0.0, -0.085)  # planted
LEFT_START, LEFT_PLANT = (0.0, 0.085), (0.6, 0.07)


def poses() -> list[Pose]:
    return [
        Pose(0.00, {}, [0, 0, 0]).hand("right", (0.03, -0.03, -0.52), (-1, -0.3, 0))
        .hand("left", (0.03, 0.03, -0.52), (-1, 0.3, 0)).ankle("right", RIGHT_FOOT, pole=(1, -0.2, 0))
        .ankle("left", LEFT_START),
        # Set: both hands at the chest.
        Pose(0.35, {"height": -0.03}, [0, 5, 0]).hand("right", (0.253, 0.153, -0.2), (-0.3, -1, -0.5), "world")
        .hand("left", (0.263, -0.153, -0.18), (-0.3, 1, -0.5), "world").ankle("right", RIGHT_FOOT, pole=(1, -0.2, 0))
        .ankle("left", LEFT_START),
        # Wind-up: hips and chest turn away from the target, weight on the right leg, the left knee rises.
        Pose(0.62, {"yaw": -45, "sway": -0.04, "height": -0.02, "forward": -0.02}, [0, 0, -20], (-15, 0))
        .hand("right", (0.3, 0.12, -0.12), (-0.3, -1, -0.5)).hand("left", (0.3, -0.1, -0.1), (-0.3, 1, -0.5))
        .ankle("right", RIGHT_FOOT, pole=(0.9, -0.4, 0)).ankle("left", (0.1, -0.02), 0.38, (0.7, -0.7, 0.4)),
        # The hands break: the ball swings down past the hip.
        Pose(0.77, {"yaw": -50, "sway": -0.03, "height": -0.04, "forward": 0.04}, [-3, -3, -20], (-20, 0))
        .hand("right", (0.0, -0.1, -0.5), (-1, -0.2, 0)).hand("left", (0.2, 0.3, -0.2), (0, 1, -1))
        .ankle("right", RIGHT_FOOT, pole=(0.85, -0.5, 0)).ankle("left", (0.22, 0.04), 0.3, (1, -0.3, 0.3)),
        # Stride: the left foot reaches toward the target, the throwing arm back and down, the glove arm forward.
        Pose(0.92, {"yaw": -55, "forward": 0.12, "sway": -0.02, "height": -0.07}, [-5, -5, -20], (-25, 0))
        .hand("right", (-0.3, -0.25, -0.3), (-1, 0, -1)).hand("left", (0.15, 0.45, 0.02), (0, 1, -1))
        .ankle("right", RIGHT_FOOT, pole=(0.8, -0.5, 0)).ankle("left", (0.35, 0.08), 0.16, (1, 0, 0.2)),
        # Foot strike: the arm cocked (elbow at shoulder height, forearm up), the shoulders still closed.
        Pose(1.125, {"yaw": -30, "forward": 0.26, "height": -0.10}, [0, 0, -40], (-20, 0))
        .hand("right", (-0.054, -0.27, 0.259), (-0.2, -1, -0.1)).hand("left", (0.2, 0.42, 0.05), (0, 0, -1))
        .ankle("right", RIGHT_FOOT, pole=(0.7, -0.7, 0)).ankle("left", LEFT_PLANT, pole=(1, 0, 0.3)),
        # The hips open, the forearm lays back behind the head.
        Pose(1.21, {"yaw": 0, "forward": 0.32, "height": -0.11}, [0, 5, -35], (-10, 0))
        .hand("right", (-0.2, -0.2, 0.22), (0, -1, 0), "world").hand("left", (0.25, 0.1, -0.2), (-0.3, 1, -0.5))
        .ankle("right", RIGHT_FOOT, pole=(0.9, -0.3, 0)).ankle("left", LEFT_PLANT, pole=(1, 0, 0.3)),
        # The whip: the trunk turns and leans toward the glove side, the elbow extends over the shoulder.
        Pose(1.27, {"yaw": 15, "forward": 0.35, "height": -0.12, "pitch": 3}, [-15, 12, -5], (5, 0))
        .hand("right", (0.078, -0.27, 0.29), (0, -1, 0)).hand("left", (0.12, 0.15, -0.3), (-1, 0.5, -0.3))
        .ankle("right", RIGHT_FOOT, pole=(0.9, -0.4, 0)).ankle("left", LEFT_PLANT, pole=(1, 0, 0.3)),
        Pose(1.32, {"yaw": 22, "forward": 0.37, "height": -0.12, "pitch": 6}, [-20, 22, 0], (10, 0))
        .hand("right", (0.29, -0.26, 0.13), (0, -1, 0)).hand("left", (0.05, 0.15, -0.38), (-1, 0.4, -0.2))
        .ankle("right", RIGHT_FOOT, pole=(0.9, -0.4, 0)).ankle("left", LEFT_PLANT, pole=(1, 0, 0.3)),
        # Follow-through: the arm decelerates across the body, the chest bent over the front leg.
        Pose(1.41, {"yaw": 30, "forward": 0.38, "height": -0.13, "pitch": 10}, [0, 35, 10], (15, 10))
        .hand("right", (0.5, 0.05, -0.1), (0, -1, -0.3), "world").hand("left", (0.0, 0.12, -0.45), (-1, 0.3, 0))
        .ankle("right", RIGHT_FOOT, pole=(0.9, -0.4, 0)).ankle("left", LEFT_PLANT, pole=(1, 0, 0.3)),
        Pose(1.65, {"yaw": 30, "forward": 0.38, "height": -0.14, "pitch": 10}, [5, 38, 15], (15, 15))
        .hand("right", (0.3, 0.22, -0.38), (0.3, -1, 0)).hand("left", (-0.05, 0.12, -0.48), (-1, 0.3, 0))
        .ankle("right", RIGHT_FOOT, pole=(0.9, -0.4, 0)).ankle("left", LEFT_PLANT, pole=(1, 0, 0.3)),
        # Recovery to a balanced stance, the left foot forward.
        Pose(2.05, {"yaw": 10, "forward": 0.33, "height": -0.08, "pitch": 3}, [0, 10, 5], (0, 0))
        .hand("right", (0.05, -0.03, -0.5), (-1, -0.2, 0)).hand("left", (0.05, 0.03, -0.5), (-1, 0.2, 0))
        .ankle("right", RIGHT_FOOT, pole=(1, -0.2, 0)).ankle("left", LEFT_PLANT, pole=(1, 0, 0.3)),
        Pose(2.50, {"yaw": 0, "forward": 0.3, "height": -0.07}, [0, 0, 0])
        .hand("right", (0.02, -0.02, -0.52), (-1, -0.3, 0)).hand("left", (0.02, 0.02, -0.52), (-1, 0.3, 0))
        .ankle("right", RIGHT_FOOT, pole=(1, -0.2, 0)).ankle("left", LEFT_PLANT),
    ]


def _continuous(rotvec: np.ndarray, previous: np.ndarray | None) -> np.ndarray:
    """Of the two rotation vectors of one rotation (``v`` and ``v (1 - 360 / |v|)``), the one nearer the previous
    key's: the keys are interpolated component by component, so a flip between them would spin the joint."""
    norm = float(np.linalg.norm(rotvec))
    if previous is None or norm < 1e-9:
        return rotvec
    other = rotvec * (1.0 - 360.0 / norm)
    return other if np.linalg.norm(other - previous) < np.linalg.norm(rotvec - previous) else rotvec


def keys_yaml() -> str:
    lines = [
        "# The humanoid's overarm throw, toward +x: written by scripts/design_throw_keys.py from hand and ankle",
        "# targets (edit the poses in mimic/commands/design_throw_keys.py, not these numbers).",
        "# `python scripts/author_creature_clips.py humanoid_throw` writes assets/motions/humanoid_throw.txt.",
        "# Units as in mimic/authoring/keyframes.py:",
        "# degrees, rotation vectors relative to the rest pose; root offsets in metres.",
        "character: humanoid",
        "loop: false",
        f"duration_s: {DURATION_S:g}",
        f"fps: {FPS}",
        "feet:",
        "  - {body: right_ankle, stance: [[0.0, 1.0]], lift: 0.0}  # planted throughout",
        "  - {body: left_ankle, stance: [[0.0, 0.24], [0.45, 1.0]], lift: 0.12}  # lifts at 0.6 s, strides at 1.125 s",
        "keys:",
    ]
    previous: dict[str, np.ndarray] = {}
    for pose in poses():
        joints = []
        for name, value in pose.joints().items():
            if isinstance(value, np.ndarray):
                value = previous[name] = _continuous(value, previous.get(name))
                text = "[" + ", ".join(f"{v:.1f}" for v in value) + "]"
            else:
                text = f"{value:.1f}"
            joints.append(f"{name}: {text}")
        # Every root channel at every key: an open spline holds its first key's value before it.
        root = ", ".join(f"{k}: {pose.root.get(k, 0.0):g}" for k in ROOT_CHANNELS)
        lines.append(f"  - phase: {pose.t / DURATION_S:.4f}  # t = {pose.t:.3f} s")
        lines.append(f"    root: {{{root}}}")
        lines.append("    joints: {" + ",\n              ".join(joints) + "}")
    return "\n".join(lines) + "\n"


def _run(argv: list[str]) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=OUT, help=f"the keys file to write (default: {OUT})")
    args = parser.parse_args(argv)
    args.out.write_text(keys_yaml())
    print(f"wrote {args.out}")


def main(argv: list[str] | None = None) -> int:
    return run_program(_run, argv)
