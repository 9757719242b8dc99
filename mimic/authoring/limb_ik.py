"""Two-segment limb inverse kinematics for key poses: where a hand or a foot should be -> the limb's joint angles.

A limb hangs along -z of its frame at rest (the humanoid's arms and legs) and its middle joint (elbow, knee) is a
hinge that bends the second segment toward +x (elbow) or -x (knee) of the first segment's frame. Given the limb's
base (shoulder, hip) and a target for its end (wrist, ankle), :func:`two_link` finds the first segment's direction,
the frame's +x and the bend angle so that the end reaches the target with the middle joint toward a pole
direction. Rotations are 3x3 numpy matrices (world from limb); everything here is plain numpy, run offline.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

__all__ = ["LimbPose", "unit", "limb_frame", "two_link"]


def unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v)


def _perpendicular(v, d: np.ndarray) -> np.ndarray:
    """The unit component of ``v`` perpendicular to the unit vector ``d``."""
    v = np.asarray(v, dtype=np.float64)
    return unit(v - (v @ d) * d)


def limb_frame(down_to, x_to) -> np.ndarray:
    """The rotation taking the rest limb's -z onto ``down_to`` and its +x onto ``x_to`` (made perpendicular)."""
    d = unit(down_to)
    x = _perpendicular(x_to, d)
    z = -d
    return np.stack([x, np.cross(z, x), z], axis=1)


class LimbPose(NamedTuple):
    frame: np.ndarray  # [3, 3] world rotation of the first segment (rest -z along it)
    bend: float  # rad >= 0, the middle joint's bend
    reach: float  # m, the end's distance from the target (0 unless the target is out of reach)


def two_link(base, target, pole, first: float, second: float, bend_toward_x: bool) -> LimbPose:
    """The limb from ``base`` with segments ``first`` and ``second`` [m] whose end reaches ``target`` (or points
    at it, 0.1% short of straight, when it is out of reach), its middle joint displaced toward ``pole``.
    ``bend_toward_x``: the second segment bends toward +x of the first's frame (an elbow), else toward -x (a knee);
    the frame's +x is set accordingly."""
    base, target = np.asarray(base, dtype=np.float64), np.asarray(target, dtype=np.float64)
    to_target = target - base
    distance = float(np.linalg.norm(to_target))
    reach = min(distance, 0.999 * (first + second))
    u = unit(to_target)
    p = _perpendicular(pole, u)
    cos_base = (first**2 + reach**2 - second**2) / (2 * first * reach)
    angle = math.acos(float(np.clip(cos_base, -1.0, 1.0)))
    direction = math.cos(angle) * u + math.sin(angle) * p
    cos_middle = (first**2 + second**2 - reach**2) / (2 * first * second)
    bend = math.pi - math.acos(float(np.clip(cos_middle, -1.0, 1.0)))
    # The second segment turns back from the pole toward the target: away from the pole.
    x = _perpendicular(-p if bend_toward_x else p, direction)
    return LimbPose(limb_frame(direction, x), bend, max(0.0, distance - reach))
