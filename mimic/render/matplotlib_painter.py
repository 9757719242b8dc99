"""The ``matplotlib`` backend: bones between body origins (from :class:`Skeleton` FK), end-effector markers and
their ground shadows, and the goal markers, drawn with Agg under an orthographic version of the MuJoCo shot. Pure
Python, so it draws wherever the package installs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import torch

from mimic.markers import Marker
from mimic.motion.skeleton import Skeleton
from mimic.render.camera import TrackingCamera, zero_pose
from mimic.render.style import CHARACTER_RGBA, GHOST_RGBA, is_drawn

_SKY = (0.86, 0.9, 0.95)
_GROUND = (0.62, 0.64, 0.66)
_GRID = (0.5, 0.52, 0.55)
_SHADOW = (0.3, 0.31, 0.33, 0.45)
_GRID_HALF_SPAN = 30  # m of grid drawn around the look-at point (the view spans ~10 m at most)
# Layers: ground 0, grid 1, shadows 2, ghost 3, character 4 (see MatplotlibPainter).
_ON_GROUND_Z = 1.5  # discs and arrows: over the grid, under the shadows and figures
_BEHIND_Z, _IN_FRONT_Z = 2.5, 5.0  # spheres farther from / nearer to the camera than the character's root
_CIRCLE_POINTS = 48


class MatplotlibPainter:
    """Bones as thick lines under an orthographic version of the MuJoCo shot; one figure reused for all frames."""

    name = "matplotlib"

    def __init__(self, skeleton: Skeleton, width: int, height: int, camera: TrackingCamera, ghost: bool):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.collections import LineCollection
        from matplotlib.figure import Figure
        from matplotlib.patches import Polygon

        self.skeleton = skeleton
        self._width, self._height = width, height
        dpi = 100
        self._fig = Figure(figsize=(width / dpi, height / dpi), dpi=dpi, facecolor=_SKY)
        self._canvas = FigureCanvasAgg(self._fig)
        ax = self._fig.add_axes((0.0, 0.0, 1.0, 1.0))
        ax.set_axis_off()
        self._ax, self._marker_patches = ax, []
        # The visible half-height at the look-at point of the perspective camera this view imitates.
        half_h = camera.distance * math.tan(math.radians(camera.fovy) / 2)
        ax.set_xlim(-half_h * width / height, half_h * width / height)
        ax.set_ylim(-half_h, half_h)
        self._forward, self._right, self._up = camera.basis()
        pt_per_m = height / (2 * half_h) * 72.0 / dpi  # line widths and marker sizes are in points

        parents = skeleton.parents
        has_child = {p for p in parents if p >= 0}
        self._bone_child = [b for b, p in enumerate(parents) if p >= 0]
        self._bone_parent = [parents[b] for b in self._bone_child]
        # Leaves (head, hands, feet) end in a stub to their centre of mass and a marker there.
        self._leaves = [b for b in range(skeleton.num_bodies) if b not in has_child]
        rest = skeleton.forward_kinematics(zero_pose(skeleton))[0][0].numpy()
        # The character faces +x in its rest pose, so +y is its left: left limbs are drawn lighter.
        left = [rest[b, 1] > 0.01 for b in self._bone_child] + [rest[b, 1] > 0.01 for b in self._leaves]

        self._ground = Polygon(np.zeros((4, 2)), closed=True, facecolor=_GROUND, edgecolor="none", zorder=0)
        ax.add_patch(self._ground)
        self._grid = LineCollection([], colors=[_GRID], linewidths=0.012 * pt_per_m, zorder=1)
        ax.add_collection(self._grid)

        def figure_layers(rgba, zorder):
            r, g, b, a = rgba
            lighter = (r + 0.5 * (1 - r), g + 0.5 * (1 - g), b + 0.5 * (1 - b), a)
            colors = np.array([lighter if is_left else rgba for is_left in left])
            bones = LineCollection([], colors=colors, linewidths=0.07 * pt_per_m, capstyle="round", zorder=zorder)
            shadow = LineCollection([], colors=[_SHADOW], linewidths=0.07 * pt_per_m, capstyle="round", zorder=2)
            (markers,) = ax.plot([], [], "o", color=rgba[:3], alpha=rgba[3], markersize=0.13 * pt_per_m,
                                 markeredgewidth=0, zorder=zorder + 0.5)
            ax.add_collection(bones)
            ax.add_collection(shadow)
            return bones, shadow, markers, colors

        self._layers = [figure_layers(CHARACTER_RGBA, 4)]
        if ghost:
            self._layers.insert(0, figure_layers(GHOST_RGBA, 3))  # behind the character

    def _project(self, points: np.ndarray, lookat: np.ndarray) -> np.ndarray:
        rel = points - lookat
        return np.stack([rel @ self._right, rel @ self._up], -1)

    def figure_points(self, joint_q: torch.Tensor) -> tuple[np.ndarray, np.ndarray]:
        """For frames [T, num_coords]: bone segments [T, S, 2, 3] (parent-child bones then leaf stubs), leaf
        markers [T, L, 3]."""
        pos, rot = self.skeleton.forward_kinematics(joint_q)
        com = self.skeleton.body_com_world(pos, rot)
        leaves = self._leaves
        bones = torch.stack([pos[:, self._bone_parent], pos[:, self._bone_child]], 2)
        stubs = torch.stack([pos[:, leaves], com[:, leaves]], 2)
        return torch.cat([bones, stubs], 1).numpy(), com[:, leaves].numpy()

    def prepare(self, joint_q: torch.Tensor, ghost_joint_q: torch.Tensor | None) -> None:
        """Batched FK of every frame once, before drawing."""
        self._points = [self.figure_points(q) for q in ([ghost_joint_q] if ghost_joint_q is not None else [])]
        self._points.append(self.figure_points(joint_q))
        self._root = joint_q[:, 0:3].numpy()

    def _marker_outlines(self, marker: Marker) -> list[tuple[np.ndarray, tuple, float]]:
        """(world points [P, 3] of a flat outline, rgba, z-order) for each shape that draws ``marker``; a sphere is
        its ground shadow here (its disc is drawn in the view's plane, see draw)."""
        pos = np.asarray(marker.position, dtype=np.float64)
        if marker.kind == "arrow":
            return [(_arrow_outline(pos, np.asarray(marker.tip, dtype=np.float64), marker.radius, self._forward),
                     marker.rgba, _ON_GROUND_Z)]
        ring = _ground_circle(pos, marker.radius)
        if marker.kind == "disc":
            return [(ring, marker.rgba, _ON_GROUND_Z)]
        ring[:, 2] = 0.0
        return [(ring, _SHADOW, 2)]

    def _draw_markers(self, markers: Sequence[Marker], lookat: np.ndarray, t: int) -> None:
        from matplotlib.patches import Circle, Polygon

        for patch in self._marker_patches:
            patch.remove()
        self._marker_patches = []
        for marker in filter(is_drawn, markers):
            for outline, rgba, zorder in self._marker_outlines(marker):
                self._marker_patches.append(Polygon(self._project(outline, lookat), closed=True, facecolor=rgba,
                                                    edgecolor="none", zorder=zorder))
            if marker.kind == "sphere":
                # Seen from any side, a sphere is a disc of its radius (the view is orthographic).
                behind = (np.asarray(marker.position) - self._root[t]) @ self._forward > 0.0
                centre = self._project(np.asarray(marker.position, dtype=np.float64), lookat)
                self._marker_patches.append(Circle(tuple(centre), marker.radius, facecolor=marker.rgba,
                                                   edgecolor="none", zorder=_BEHIND_Z if behind else _IN_FRONT_Z))
        for patch in self._marker_patches:
            self._ax.add_patch(patch)

    def draw(self, joint_q, ghost_joint_q, camera: TrackingCamera, t: int,
             markers: Sequence[Marker] = ()) -> np.ndarray:
        # The poses of frame t were put through FK, all frames at once, by prepare(); joint_q is not re-read.
        lookat = camera.lookat[t]
        span = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * _GRID_HALF_SPAN
        ground = np.concatenate([np.floor(lookat[:2]) + span, np.zeros((4, 1))], 1)
        self._ground.set_xy(self._project(ground, lookat))
        ticks = np.floor(lookat[:2])[:, None] + np.arange(-_GRID_HALF_SPAN, _GRID_HALF_SPAN + 1)
        lines = []
        for axis in (0, 1):
            ends = np.zeros((ticks.shape[1], 2, 3))
            ends[:, :, axis] = ticks[axis][:, None]
            ends[:, :, 1 - axis] = np.floor(lookat[1 - axis]) + np.array([-1, 1]) * _GRID_HALF_SPAN
            lines.append(ends)
        self._grid.set_segments(self._project(np.concatenate(lines), lookat))
        for (bones, shadow, leaf_markers, colors), (segments, tips) in zip(self._layers, self._points):
            seg = segments[t]
            # Painter's algorithm: far bones first, so the near arm and leg are drawn over the far ones.
            order = np.argsort(-((seg.mean(1) - lookat) @ self._forward))
            bones.set_segments(self._project(seg[order], lookat))
            bones.set_color(colors[order])
            flat = seg.copy()
            flat[..., 2] = 0.0
            shadow.set_segments(self._project(flat, lookat))
            tip = self._project(tips[t], lookat)
            leaf_markers.set_data(tip[:, 0], tip[:, 1])
        self._draw_markers(markers, lookat, t)
        self._canvas.draw()
        rgba = np.asarray(self._canvas.buffer_rgba())
        if rgba.shape[:2] != (self._height, self._width):
            raise RuntimeError(f"matplotlib drew {rgba.shape[1]}x{rgba.shape[0]}, not {self._width}x{self._height}")
        return rgba[..., :3]

    def close(self) -> None:
        self._fig.clear()


def _ground_circle(centre: np.ndarray, radius: float) -> np.ndarray:
    """[P, 3] points of the horizontal circle of ``radius`` around ``centre``."""
    angle = np.linspace(0.0, 2.0 * np.pi, _CIRCLE_POINTS, endpoint=False)
    ring = np.repeat(centre[None], _CIRCLE_POINTS, 0)
    ring[:, 0] += radius * np.cos(angle)
    ring[:, 1] += radius * np.sin(angle)
    return ring


def _arrow_outline(tail: np.ndarray, tip: np.ndarray, radius: float, forward: np.ndarray) -> np.ndarray:
    """[7, 3] outline of a flat arrow from ``tail`` to ``tip``: a shaft ``2 radius`` wide and a head, lying
    horizontally (a vertical arrow faces the camera, whose viewing direction is ``forward``)."""
    along = tip - tail
    length = float(np.linalg.norm(along))
    along = along / length
    side = np.cross(along, [0.0, 0.0, 1.0])
    if np.linalg.norm(side) < 1e-6:
        side = np.cross(along, forward)
    side /= np.linalg.norm(side)
    head = min(0.4 * length, 6.0 * radius)
    neck = tip - head * along
    shaft, barb = radius * side, 2.5 * radius * side
    return np.stack([tail + shaft, neck + shaft, neck + barb, tip, neck - barb, neck - shaft, tail - shaft])
