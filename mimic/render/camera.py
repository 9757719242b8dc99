"""The shot both backends draw: a camera of fixed orientation whose look-at point follows the character's root in
the ground plane, at a distance scaled to the character's height, backing off where goal markers would leave the
picture. The matplotlib painter imitates it orthographically, so one camera frames both backends alike.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
import torch

from mimic.markers import Marker
from mimic.motion.skeleton import BALL, FREE, Skeleton

# The shot, shared by both backends. Azimuth is MuJoCo's: the viewing direction's angle in the ground plane from
# +x toward +y; 135 deg looks along (-1, 1, 0), i.e. from the character's front right.
CAMERA_AZIMUTH = 135.0  # deg
CAMERA_ELEVATION = -15.0  # deg, looking down
CAMERA_FOVY = 45.0  # deg, MuJoCo's default
CAMERA_DISTANCE_PER_HEIGHT = 3.0  # in character heights: a standing character fills ~40% of the frame height
MARKER_MARGIN = 0.9  # the camera backs off until every goal marker lies within this fraction of the half-frame


@dataclass(frozen=True)
class TrackingCamera:
    """A camera of fixed orientation whose look-at point follows the character, one point per frame."""

    lookat: np.ndarray  # [T, 3]
    distance: float
    azimuth: float = CAMERA_AZIMUTH
    elevation: float = CAMERA_ELEVATION
    fovy: float = CAMERA_FOVY

    def basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(forward, right, up) unit vectors, the convention of MuJoCo's free camera."""
        az, el = math.radians(self.azimuth), math.radians(self.elevation)
        forward = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
        right = np.cross(forward, [0.0, 0.0, 1.0])
        right /= np.linalg.norm(right)
        return forward, right, np.cross(right, forward)


def zero_pose(skeleton: Skeleton) -> torch.Tensor:
    """[1, num_coords] joint coordinates of the MJCF's rest pose with the root at the origin."""
    q = torch.zeros(1, skeleton.num_coords)
    for b, t in enumerate(skeleton.joint_types):
        if t in (FREE, BALL):
            q[0, skeleton.coord_start[b] + (6 if t == FREE else 3)] = 1.0  # w of an identity xyzw quaternion
    return q


def character_height(skeleton: Skeleton) -> float:
    """Vertical extent of the body origins and centres of mass in the rest pose."""
    pos, rot = skeleton.forward_kinematics(zero_pose(skeleton))
    z = torch.cat([pos, skeleton.body_com_world(pos, rot)], 1)[0, :, 2]
    return float(z.max() - z.min())


def tracking_camera(
    skeleton: Skeleton, root_pos: np.ndarray, ghost_root_pos: np.ndarray | None = None,
    markers: Sequence[Sequence[Marker]] | None = None, aspect: float = 4.0 / 3.0,
) -> TrackingCamera:
    """Follow the root in the ground plane (the midpoint of character and ghost when there is one) at a fixed
    height, so the ground grid scrolls by with the character's travel and vertical motion stays visible. The
    distance is a multiple of the character's height, or more where a frame's goal ``markers`` (a throw's far
    target) would otherwise leave the picture (of width / height ``aspect``)."""
    xy = root_pos[:, :2] if ghost_root_pos is None else 0.5 * (root_pos[:, :2] + ghost_root_pos[:, :2])
    height = character_height(skeleton)
    z = np.full((len(xy), 1), 0.55 * height)
    camera = TrackingCamera(lookat=np.concatenate([xy, z], 1), distance=CAMERA_DISTANCE_PER_HEIGHT * height)
    if not markers or _distance_to_show(camera, markers, aspect) <= camera.distance:
        return camera
    # Some marker is out of the shot: look at the middle of the ground rectangle that holds the character's place
    # and every marker relative to it (the same shift in every frame, so the shot still follows the character),
    # and back off until all are in the picture.
    rel = [np.zeros(2)] + [np.asarray(p, dtype=np.float64)[:2] - camera.lookat[t, :2]
                           for t, frame in enumerate(markers) for p in _marker_points(frame)]
    rel = np.stack(rel)
    shift = np.append(0.5 * (rel.min(0) + rel.max(0)), 0.0)
    camera = replace(camera, lookat=camera.lookat + shift)
    return replace(camera, distance=max(camera.distance, _distance_to_show(camera, markers, aspect)))


def _marker_points(markers: Sequence[Marker]) -> list[tuple[float, float, float]]:
    return [p for m in markers for p in (m.position, m.tip) if p is not None]


def _distance_to_show(camera: TrackingCamera, markers: Sequence[Sequence[Marker]], aspect: float) -> float:
    """The least distance at which every marker of every frame lies inside MARKER_MARGIN of the half-frame, for
    both the perspective camera and the orthographic view that the matplotlib backend draws."""
    forward, right, up = camera.basis()
    half_h = MARKER_MARGIN * math.tan(math.radians(camera.fovy) / 2)
    needed = 0.0
    for t, frame in enumerate(markers):
        for marker in frame:
            rel = np.asarray(_marker_points([marker]), dtype=np.float64) - camera.lookat[t]
            across = np.maximum(np.abs(rel @ right) / aspect, np.abs(rel @ up)) + marker.radius
            # Perspective: a point at depth -delta (nearer than the look-at point) needs that much more distance.
            needed = max(needed, float(np.max(across / half_h + np.maximum(0.0, -(rel @ forward)))))
    return needed
