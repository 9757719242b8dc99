"""Headless videos of a character replaying joint coordinates, optionally beside its reference motion.

``render_video`` turns ``[T, num_coords]`` joint coordinates (Newton's layout, xyzw quaternions; see
``mimic.motion.skeleton``) into an H.264 MP4 (and optionally a GIF). Two backends draw the same shot:

* ``mujoco``: the character's MJCF geoms, lit and shadowed, through MuJoCo's offscreen OpenGL pipeline on a
  headless GL platform (EGL, else OSMesa).
* ``matplotlib``: bones between body origins (from :class:`Skeleton` FK), end-effector markers and their ground
  shadows, drawn with Agg. Pure Python, so it works wherever the package installs.

The shot: a 3/4 front view (camera in front of the +x-facing character, to its right) that follows the root in
the ground plane, over a 1 m grid so that travel is visible. The reference "ghost" is drawn translucent and offset
``ghost_offset`` (default 1 m along +y, i.e. to the character's left and behind it in this view): side by side,
both poses stay readable even when they coincide, and the ghost never hides the character. Pass
``ghost_offset=(0, 0, 0)`` to overlay them instead.

Goal markers (``mimic.markers.Marker``: a task's target, ball, desired direction), one list per frame, are drawn in
the character's frame: MuJoCo adds them to its scene as decor geoms; matplotlib paints spheres as discs (before or
behind the figures by their depth against the root) and lays discs and arrows on the ground under the figures.

One job a module: ``camera`` (the tracking shot), ``style`` (colours and what is drawn, shared by the backends),
``scene`` (the MuJoCo model of character, ghost and floor), ``gl`` (finding headless OpenGL), ``mujoco_painter``
and ``matplotlib_painter`` (one backend each), ``video`` (choosing a backend, frames in memory, MP4 and GIF).
"""

from mimic.render.camera import (
    CAMERA_AZIMUTH,
    CAMERA_DISTANCE_PER_HEIGHT,
    CAMERA_ELEVATION,
    CAMERA_FOVY,
    MARKER_MARGIN,
    TrackingCamera,
    character_height,
    tracking_camera,
    zero_pose,
)
from mimic.render.gl import RenderBackendUnavailable, headless_gl_platform
from mimic.render.matplotlib_painter import MatplotlibPainter
from mimic.render.mujoco_painter import DISC_HALF_THICKNESS, MujocoPainter
from mimic.render.scene import MujocoScene
from mimic.render.style import CHARACTER_RGBA, GHOST_RGBA
from mimic.render.video import BACKENDS, GHOST_OFFSET, RenderResult, render_frames, render_video

__all__ = [
    "BACKENDS",
    "CAMERA_AZIMUTH",
    "CAMERA_DISTANCE_PER_HEIGHT",
    "CAMERA_ELEVATION",
    "CAMERA_FOVY",
    "CHARACTER_RGBA",
    "DISC_HALF_THICKNESS",
    "GHOST_OFFSET",
    "GHOST_RGBA",
    "MARKER_MARGIN",
    "MatplotlibPainter",
    "MujocoPainter",
    "MujocoScene",
    "RenderBackendUnavailable",
    "RenderResult",
    "TrackingCamera",
    "character_height",
    "headless_gl_platform",
    "render_frames",
    "render_video",
    "tracking_camera",
    "zero_pose",
]
