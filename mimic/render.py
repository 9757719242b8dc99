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
"""

from __future__ import annotations

import functools
import math
import os
import subprocess
import sys
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import torch

from mimic.captions import caption_frame
from mimic.markers import Marker
from mimic.motion.skeleton import BALL, FREE, HINGE, Skeleton

BACKENDS = ("mujoco", "matplotlib")
GHOST_OFFSET = (0.0, 1.0, 0.0)  # m, world frame

# The shot, shared by both backends. Azimuth is MuJoCo's: the viewing direction's angle in the ground plane from
# +x toward +y; 135 deg looks along (-1, 1, 0), i.e. from the character's front right.
CAMERA_AZIMUTH = 135.0  # deg
CAMERA_ELEVATION = -15.0  # deg, looking down
CAMERA_FOVY = 45.0  # deg, MuJoCo's default
CAMERA_DISTANCE_PER_HEIGHT = 3.0  # in character heights: a standing character fills ~40% of the frame height
MARKER_MARGIN = 0.9  # the camera backs off until every goal marker lies within this fraction of the half-frame

CHARACTER_RGBA = (0.86, 0.52, 0.24, 1.0)
GHOST_RGBA = (0.32, 0.58, 0.95, 0.3)


class RenderBackendUnavailable(RuntimeError):
    """The requested backend cannot draw on this machine (e.g. no headless OpenGL for MuJoCo)."""


@dataclass(frozen=True)
class RenderResult:
    path: Path  # the MP4
    backend: str  # which backend drew it
    frames: int
    gif_path: Path | None = None


# ---------------------------------------------------------------------------------------------------------
# Camera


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


# ---------------------------------------------------------------------------------------------------------
# MuJoCo backend


class MujocoScene:
    """The character MJCF (and a translucent ghost copy) on a floor, as one MuJoCo model; no OpenGL involved.

    Both copies are attached to one ``MjSpec`` under the prefixes ``character/`` and ``ghost/``; collisions are
    switched off because the scene is only ever posed (``mj_forward``), never simulated.
    """

    def __init__(self, mjcf_path: str | Path, ghost: bool = False, width: int = 640, height: int = 480,
                 ground=None):
        """``ground``: a terrain heightfield to draw (``mimic.envs.sim.backend.GroundField``: heights [rows, cols],
        cell, origin of vertex (0, 0), floor), the floor plane lowered to its ``floor``; None: the plane at 0."""
        import mujoco

        self.skeleton = Skeleton.from_mjcf(mjcf_path)
        spec = mujoco.MjSpec()
        spec.visual.global_.offwidth = width
        spec.visual.global_.offheight = height
        spec.visual.quality.shadowsize = 2048
        spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
        spec.visual.headlight.diffuse = [0.45, 0.45, 0.45]
        spec.add_texture(
            name="sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX, builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
            rgb1=[0.62, 0.74, 0.86], rgb2=[0.95, 0.96, 0.98], width=256, height=1536,
        )
        spec.add_texture(
            name="grid", type=mujoco.mjtTexture.mjTEXTURE_2D, builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
            rgb1=[0.6, 0.63, 0.66], rgb2=[0.52, 0.55, 0.58], mark=mujoco.mjtMark.mjMARK_EDGE,
            markrgb=[0.4, 0.42, 0.45], width=512, height=512,
        )
        textures = [""] * int(mujoco.mjtTextureRole.mjNTEXROLE)
        textures[int(mujoco.mjtTextureRole.mjTEXROLE_RGB)] = "grid"
        # texuniform with texrepeat 1 makes each checker square 1 m: a ruler for the character's travel.
        spec.add_material(name="grid", textures=textures, texuniform=True, texrepeat=[1.0, 1.0])
        spec.worldbody.add_geom(
            name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[200.0, 200.0, 0.1], material="grid",
            # Under a terrain: 1 cm below its floor, so that the two never fight over the same pixels.
            contype=0, conaffinity=0, pos=[0.0, 0.0, 0.0 if ground is None else float(ground.floor) - 0.01],
        )
        if ground is not None:
            self._add_ground(mujoco, spec, ground)

        character = self._copy(mujoco, mjcf_path, CHARACTER_RGBA)
        # A light that rides above the character keeps its shadow in the shadow map however far it walks.
        character.worldbody.first_body().add_light(
            name="key", type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL, mode=mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM,
            pos=[1.5, -1.5, 4.0],
            dir=[-0.35, 0.35, -1.0], castshadow=True, diffuse=[0.55, 0.55, 0.55],
        )
        spec.attach(character, prefix="character/", frame=spec.worldbody.add_frame())
        self.has_ghost = ghost
        if ghost:
            spec.attach(self._copy(mujoco, mjcf_path, GHOST_RGBA), prefix="ghost/", frame=spec.worldbody.add_frame())
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        self._mujoco = mujoco
        self._src, self._dst = self._qpos_map("character/")
        if ghost:
            self._ghost_src, self._ghost_dst = self._qpos_map("ghost/")

    @staticmethod
    def _add_ground(mujoco, spec, ground) -> None:
        """The heightfield as MuJoCo's: elevations ``low + data * (high - low)`` on vertices ``cell`` apart."""
        heights = np.asarray(ground.heights, dtype=np.float64)
        rows, cols = heights.shape
        low, high = float(heights.min()), float(heights.max())
        span = max(high - low, 1e-3)
        hx, hy = 0.5 * (cols - 1) * ground.cell, 0.5 * (rows - 1) * ground.cell
        spec.add_hfield(name="terrain", nrow=rows, ncol=cols, size=[hx, hy, span, 0.05],
                        userdata=((heights - low) / span).astype(np.float32).flatten().tolist())
        spec.worldbody.add_geom(
            name="terrain", type=mujoco.mjtGeom.mjGEOM_HFIELD, hfieldname="terrain", material="grid",
            pos=[ground.origin[0] + hx, ground.origin[1] + hy, low], contype=0, conaffinity=0,
        )

    @staticmethod
    def _copy(mujoco, mjcf_path, rgba) -> "mujoco.MjSpec":
        spec = mujoco.MjSpec.from_file(str(mjcf_path))
        for geom in spec.geoms:
            geom.rgba = list(rgba)
            geom.material = ""  # a material colour would override the rgba that tells the copies apart
            geom.contype = 0
            geom.conaffinity = 0
        return spec

    def _qpos_map(self, prefix: str) -> tuple[np.ndarray, np.ndarray]:
        """Index arrays with ``qpos[dst] = joint_q[src]`` for one copy: same coordinates, but MuJoCo's
        quaternions are wxyz where ours are xyzw."""
        mujoco, sk = self._mujoco, self.skeleton
        src, dst = [], []
        for b, (name, jtype) in enumerate(zip(sk.body_names, sk.joint_types)):
            if jtype not in (FREE, BALL, HINGE):
                continue
            body = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, prefix + name)
            adr = int(self.model.jnt_qposadr[self.model.body_jntadr[body]])
            s = sk.coord_start[b]
            if jtype == FREE:
                src += [s, s + 1, s + 2]
                dst += [adr, adr + 1, adr + 2]
                s, adr = s + 3, adr + 3
            if jtype in (FREE, BALL):
                src += [s + 3, s, s + 1, s + 2]  # w, x, y, z
                dst += [adr, adr + 1, adr + 2, adr + 3]
            else:
                src.append(s)
                dst.append(adr)
        return np.array(src), np.array(dst)

    def set_pose(self, joint_q: np.ndarray, ghost_joint_q: np.ndarray | None = None) -> None:
        """Pose the copies from one frame of joint coordinates each ([num_coords], xyzw) and run mj_forward."""
        self.data.qpos[self._dst] = joint_q[self._src]
        if self.has_ghost:
            if ghost_joint_q is None:
                raise ValueError("this scene has a ghost: pass ghost_joint_q")
            self.data.qpos[self._ghost_dst] = ghost_joint_q[self._ghost_src]
        self._mujoco.mj_forward(self.model, self.data)

    def body_ids(self, prefix: str = "character/") -> list[int]:
        """MuJoCo body ids of one copy's bodies, in skeleton order."""
        return [self._mujoco.mj_name2id(self.model, self._mujoco.mjtObj.mjOBJ_BODY, prefix + n)
                for n in self.skeleton.body_names]

    def body_xpos(self, prefix: str = "character/") -> np.ndarray:
        """[B, 3] world origins of one copy's bodies, in skeleton order."""
        return self.data.xpos[self.body_ids(prefix)].copy()

    def body_xquat(self, prefix: str = "character/") -> np.ndarray:
        """[B, 4] world orientations of one copy's bodies, in skeleton order, as MuJoCo's wxyz quaternions."""
        return self.data.xquat[self.body_ids(prefix)].copy()


_PROBE = """
import sys, mujoco, importlib
ctx = importlib.import_module("mujoco." + sys.argv[1]).GLContext(8, 8)
ctx.make_current()
con = mujoco.MjrContext(mujoco.MjModel.from_xml_string("<mujoco/>"), mujoco.mjtFontScale.mjFONTSCALE_100)
con.free()
ctx.free()
"""


@functools.cache
def _gl_platform_works(platform: str) -> bool:
    """Whether MuJoCo can make a GL context on ``platform``, tried in a child process: PyOpenGL binds one
    platform per process for good, so a failed in-process attempt would rule out the next platform too."""
    env = dict(os.environ, MUJOCO_GL=platform, PYOPENGL_PLATFORM=platform)
    try:
        done = subprocess.run([sys.executable, "-c", _PROBE, platform], env=env, capture_output=True, timeout=120)
    except (OSError, subprocess.TimeoutExpired):
        return False
    return done.returncode == 0


def headless_gl_platform() -> str:
    """The GL platform MuJoCo renders with in this process: ``MUJOCO_GL`` if set, else the platform PyOpenGL is
    already bound to, else the first of EGL (GPU, or Mesa on a CPU) and OSMesa that works here.

    MuJoCo picks ``mujoco.Renderer``'s platform once, when ``import mujoco`` runs, which in this package happens
    long before rendering; so the context is made here from the platform's own module instead.
    """
    requested = os.environ.get("MUJOCO_GL", "").lower().strip()
    if requested:
        if requested not in ("egl", "osmesa", "glfw"):
            raise RenderBackendUnavailable(f"MUJOCO_GL={requested!r}: the mujoco backend needs egl, osmesa or glfw")
        return requested
    if "OpenGL" in sys.modules and os.environ.get("PYOPENGL_PLATFORM"):
        bound = os.environ["PYOPENGL_PLATFORM"].lower()
        if bound not in ("egl", "osmesa"):
            raise RenderBackendUnavailable(f"PyOpenGL is already bound to {bound!r}, not a headless platform")
        return bound
    for platform in ("egl", "osmesa"):
        if _gl_platform_works(platform):
            # Later mujoco imports in child processes (and mujoco.Renderer users) should agree with us.
            os.environ["MUJOCO_GL"] = platform
            return platform
    raise RenderBackendUnavailable(
        "no headless OpenGL for MuJoCo: EGL and OSMesa both failed (install libegl1 or libosmesa6, or set MUJOCO_GL)"
    )


def _is_software_gl() -> bool:
    """Whether the current GL context rasterises on the CPU (Mesa's llvmpipe / softpipe / swrast, OSMesa)."""
    from OpenGL import GL

    renderer = (GL.glGetString(GL.GL_RENDERER) or b"").decode(errors="replace").lower()
    return any(name in renderer for name in ("llvmpipe", "softpipe", "swrast", "software"))


DISC_HALF_THICKNESS = 0.003  # m, a disc marker as MuJoCo's cylinder


def _is_drawn(marker: Marker) -> bool:
    """Whether a marker has anything to draw (an arrow of zero length has not)."""
    return marker.kind != "arrow" or not np.allclose(marker.position, marker.tip)


def _add_marker_geoms(mujoco, scene, markers: Sequence[Marker]) -> None:
    """Append ``markers`` to a scene that ``mjv_updateScene`` has just filled: geoms drawn this frame, no part of
    the model."""
    identity = np.eye(3).ravel()
    for marker in filter(_is_drawn, markers):
        if scene.ngeom >= scene.maxgeom:
            raise RuntimeError(f"the MuJoCo scene is full ({scene.maxgeom} geoms): {len(markers)} markers do not fit")
        geom = scene.geoms[scene.ngeom]
        rgba = np.array(marker.rgba, dtype=np.float32)
        pos = np.array(marker.position, dtype=np.float64)
        r = marker.radius
        if marker.kind == "arrow":
            mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_ARROW, np.zeros(3), np.zeros(3), identity, rgba)
            mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_ARROW, r, pos, np.array(marker.tip, dtype=np.float64))
        elif marker.kind == "sphere":  # sizes as the MJCF gives them: [radius], [radius, half-height]
            mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_SPHERE, np.array([r, 0.0, 0.0]), pos, identity, rgba)
        else:
            mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_CYLINDER, np.array([r, DISC_HALF_THICKNESS, 0.0]), pos,
                                identity, rgba)
        scene.ngeom += 1


class _MujocoPainter:
    name = "mujoco"

    def __init__(self, mjcf_path: str | Path, width: int, height: int, ghost: bool, ground=None):
        import importlib

        import mujoco

        self.scene = MujocoScene(mjcf_path, ghost=ghost, width=width, height=height, ground=ground)
        platform = headless_gl_platform()
        try:
            gl = importlib.import_module(f"mujoco.{platform}")
            self._gl = gl.GLContext(width, height)
        except Exception as exc:  # ImportError, RuntimeError, PyOpenGL's errors
            raise RenderBackendUnavailable(f"MuJoCo could not start OpenGL on {platform}: {exc}") from exc
        try:
            self._gl.make_current()
            self.software_gl = _is_software_gl()
            quality = self.scene.model.vis.quality
            if self.software_gl:
                # On a CPU rasteriser 4x multisampling and a 2048 shadow map cost ~6x (measured: 360 -> 60 ms
                # a 640x480 frame on llvmpipe); without them edges alias a little, which H.264 blurs anyway.
                quality.offsamples, quality.shadowsize = 0, 1024
            self._context = mujoco.MjrContext(self.scene.model, mujoco.mjtFontScale.mjFONTSCALE_100)
        except Exception as exc:  # PyOpenGL's errors, mujoco.FatalError
            self._gl.free()
            raise RenderBackendUnavailable(f"MuJoCo could not start OpenGL on {platform}: {exc}") from exc
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._context)
        self._mujoco = mujoco
        self._vscene = mujoco.MjvScene(self.scene.model, maxgeom=1000)
        self._option = mujoco.MjvOption()
        self._perturb = mujoco.MjvPerturb()
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self._viewport = mujoco.MjrRect(0, 0, width, height)
        self._rgb = np.empty((height, width, 3), dtype=np.uint8)
        self.platform = platform

    def draw(self, joint_q: np.ndarray, ghost_joint_q: np.ndarray | None, camera: TrackingCamera, t: int,
             markers: Sequence[Marker] = ()):
        m = self._mujoco
        self.scene.set_pose(joint_q, ghost_joint_q)
        cam = self._camera
        cam.lookat[:] = camera.lookat[t]
        cam.distance, cam.azimuth, cam.elevation = camera.distance, camera.azimuth, camera.elevation
        m.mjv_updateScene(self.scene.model, self.scene.data, self._option, self._perturb, cam,
                          m.mjtCatBit.mjCAT_ALL, self._vscene)
        _add_marker_geoms(m, self._vscene, markers)
        m.mjr_render(self._viewport, self._vscene, self._context)
        m.mjr_readPixels(self._rgb, None, self._viewport, self._context)
        return np.flipud(self._rgb)  # OpenGL rows run bottom-up

    def close(self) -> None:
        # Freed explicitly: left to the garbage collector at interpreter exit, EGL teardown raises noisy errors.
        self._context.free()
        self._gl.free()


# ---------------------------------------------------------------------------------------------------------
# matplotlib backend

_SKY = (0.86, 0.9, 0.95)
_GROUND = (0.62, 0.64, 0.66)
_GRID = (0.5, 0.52, 0.55)
_SHADOW = (0.3, 0.31, 0.33, 0.45)
_GRID_HALF_SPAN = 30  # m of grid drawn around the look-at point (the view spans ~10 m at most)
# Layers: ground 0, grid 1, shadows 2, ghost 3, character 4 (see _MatplotlibPainter).
_ON_GROUND_Z = 1.5  # discs and arrows: over the grid, under the shadows and figures
_BEHIND_Z, _IN_FRONT_Z = 2.5, 5.0  # spheres farther from / nearer to the camera than the character's root
_CIRCLE_POINTS = 48


class _MatplotlibPainter:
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
        for marker in filter(_is_drawn, markers):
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


# ---------------------------------------------------------------------------------------------------------
# Video


def _as_frames(joint_q, skeleton: Skeleton, what: str) -> torch.Tensor:
    q = torch.as_tensor(joint_q).detach().to("cpu", torch.float32)
    if q.ndim != 2 or q.shape[1] != skeleton.num_coords or q.shape[0] == 0:
        raise ValueError(f"{what}: expected [T >= 1, {skeleton.num_coords}] joint coordinates, got {tuple(q.shape)}")
    bad_frames = (~torch.isfinite(q)).any(1).nonzero()
    if len(bad_frames):
        raise ValueError(f"{what}: non-finite joint coordinates in frame {int(bad_frames[0])}")
    return q


def _open_painter(backend: str, mjcf_path, skeleton, width, height, camera, ghost: bool, ground=None):
    if backend not in ("auto", *BACKENDS):
        raise ValueError(f"unknown render backend {backend!r}; choose auto, {', '.join(BACKENDS)}")
    if backend in ("auto", "mujoco"):
        try:
            return _MujocoPainter(mjcf_path, width, height, ghost, ground)
        except RenderBackendUnavailable as exc:
            if backend == "mujoco":
                raise
            print(f"render: mujoco backend unavailable ({exc}); falling back to matplotlib", file=sys.stderr)
    if ground is not None:
        print("render: the matplotlib backend does not draw the terrain", file=sys.stderr)
    return _MatplotlibPainter(skeleton, width, height, camera, ghost)


class _Replay:
    """An opened backend plus everything it draws from: validated frames, the ghost already offset, the camera."""

    def __init__(self, mjcf_path, frames_joint_q, ghost_joint_q, backend, width, height, ghost_offset, ground=None,
                 markers=None):
        skeleton = Skeleton.from_mjcf(mjcf_path)
        q = _as_frames(frames_joint_q, skeleton, "frames_joint_q")
        if markers is not None and len(markers) != q.shape[0]:
            raise ValueError(f"{len(markers)} marker lists for {q.shape[0]} frames")
        self._markers = markers
        ghost = None
        if ghost_joint_q is not None:
            ghost = _as_frames(ghost_joint_q, skeleton, "ghost_joint_q").clone()
            if ghost.shape != q.shape:
                raise ValueError(f"ghost_joint_q has shape {tuple(ghost.shape)}; frames_joint_q has {tuple(q.shape)}")
            ghost[:, 0:3] += torch.tensor(ghost_offset, dtype=ghost.dtype)
        self.camera = tracking_camera(skeleton, q[:, 0:3].numpy(), None if ghost is None else ghost[:, 0:3].numpy(),
                                      markers, width / height)
        self.painter = _open_painter(backend, mjcf_path, skeleton, width, height, self.camera, ghost is not None,
                                     ground)
        if isinstance(self.painter, _MatplotlibPainter):
            self.painter.prepare(q, ghost)
        self._q = q.numpy().astype(np.float64)  # MuJoCo's qpos is float64
        self._ghost = None if ghost is None else ghost.numpy().astype(np.float64)

    @property
    def backend(self) -> str:
        return self.painter.name

    def __len__(self) -> int:
        return self._q.shape[0]

    def frame(self, t: int) -> np.ndarray:
        return self.painter.draw(self._q[t], None if self._ghost is None else self._ghost[t], self.camera, t,
                                 () if self._markers is None else self._markers[t])

    def close(self) -> None:
        self.painter.close()


def render_frames(
    mjcf_path: str | Path,
    frames_joint_q: torch.Tensor,
    ghost_joint_q: torch.Tensor | None = None,
    backend: str = "auto",
    width: int = 640,
    height: int = 480,
    ghost_offset: tuple[float, float, float] = GHOST_OFFSET,
    ground=None,
    markers: Sequence[Sequence[Marker]] | None = None,
) -> tuple[str, list[np.ndarray]]:
    """(backend name, the [height, width, 3] uint8 frames ``render_video`` would encode), all in memory:
    meant for tests and notebooks; ``render_video`` streams instead."""
    replay = _Replay(mjcf_path, frames_joint_q, ghost_joint_q, backend, width, height, ghost_offset, ground, markers)
    try:
        return replay.backend, [replay.frame(t).copy() for t in range(len(replay))]
    finally:
        replay.close()


def _mp4_to_gif(mp4_path: Path) -> Path:
    """Convert the finished MP4 to a looping GIF next to it with ffmpeg's two-pass palette (one palette fitted
    to the whole clip): streamed in C, where quantising frames in Python costs ~100 ms each."""
    import imageio_ffmpeg

    gif_path = mp4_path.with_suffix(".gif")
    palette = "[0:v]split[a][b];[a]palettegen=stats_mode=diff[p];[b][p]paletteuse=dither=bayer:bayer_scale=3"
    cmd = [imageio_ffmpeg.get_ffmpeg_exe(), "-y", "-loglevel", "error", "-i", str(mp4_path),
           "-filter_complex", palette, "-loop", "0", str(gif_path)]
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"ffmpeg could not write {gif_path}: {done.stderr.strip()}")
    return gif_path


def render_video(
    mjcf_path: str | Path,
    frames_joint_q: torch.Tensor,
    out_path: str | Path,
    fps: float = 30,
    ghost_joint_q: torch.Tensor | None = None,
    backend: str = "auto",
    width: int = 640,
    height: int = 480,
    gif: bool = False,
    ghost_offset: tuple[float, float, float] = GHOST_OFFSET,
    captions: Sequence[str] | None = None,
    ground=None,
    markers: Sequence[Sequence[Marker]] | None = None,
) -> RenderResult:
    """Render joint coordinates [T, num_coords] (one row per video frame) to an H.264 MP4 at ``out_path``, and,
    with ``gif``, the same frames to ``out_path`` with suffix ``.gif``. Prints ``render backend: <name>``.

    ``backend``: ``"mujoco"``, ``"matplotlib"`` or ``"auto"`` (mujoco if it can start OpenGL, else matplotlib).
    ``ghost_joint_q`` (same shape) is drawn translucent, shifted by ``ghost_offset`` metres. ``captions`` (one
    per frame) are written in the top-left corner. ``ground``: a terrain heightfield under the character (see
    ``MujocoScene``; the matplotlib backend does not draw it). ``markers``: per frame, the goal markers to draw
    (``mimic.markers.Marker``, in the frame of ``frames_joint_q``).
    """
    import imageio_ffmpeg

    if width % 2 or height % 2:
        raise ValueError(f"width and height must be even for H.264 (yuv420p), got {width}x{height}")
    if fps <= 0:
        raise ValueError(f"fps must be positive, got {fps}")
    out_path = Path(out_path)
    if out_path.suffix.lower() != ".mp4":
        raise ValueError(f"out_path must end in .mp4 (ffmpeg picks the container from it), got {out_path}")
    out_path.parent.mkdir(parents=True, exist_ok=True)
    replay = _Replay(mjcf_path, frames_joint_q, ghost_joint_q, backend, width, height, ghost_offset, ground, markers)
    if captions is not None and len(captions) != len(replay):
        replay.close()
        raise ValueError(f"{len(captions)} captions for {len(replay)} frames")
    print(f"render backend: {replay.backend}")
    # macro_block_size=1: keep the exact size (imageio-ffmpeg would otherwise rescale to multiples of 16).
    writer = imageio_ffmpeg.write_frames(
        str(out_path), (width, height), fps=fps, codec="libx264", pix_fmt_out="yuv420p", quality=7,
        macro_block_size=1, ffmpeg_log_level="error", output_params=["-preset", "veryfast"],
    )
    try:
        writer.send(None)
        for t in range(len(replay)):
            frame = replay.frame(t)
            writer.send(np.ascontiguousarray(frame if captions is None else caption_frame(frame, captions[t])))
    finally:
        writer.close()
        replay.close()
    gif_path = _mp4_to_gif(out_path) if gif else None
    return RenderResult(path=out_path, backend=replay.backend, frames=len(replay), gif_path=gif_path)
