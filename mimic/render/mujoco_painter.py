"""The ``mujoco`` backend: the character's geoms, lit and shadowed, through MuJoCo's offscreen OpenGL pipeline,
with each frame's goal markers added to the drawn scene as decor geoms, no part of the model.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from mimic.markers import Marker
from mimic.render.camera import TrackingCamera
from mimic.render.gl import RenderBackendUnavailable, headless_gl_platform, is_software_gl
from mimic.render.scene import MujocoScene
from mimic.render.style import is_drawn

DISC_HALF_THICKNESS = 0.003  # m, a disc marker as MuJoCo's cylinder


def _add_marker_geoms(mujoco, scene, markers: Sequence[Marker]) -> None:
    """Append ``markers`` to a scene that ``mjv_updateScene`` has just filled: geoms drawn this frame, no part of
    the model."""
    identity = np.eye(3).ravel()
    for marker in filter(is_drawn, markers):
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


class MujocoPainter:
    """One frame of a ``MujocoScene`` per ``draw``, from a GL context held until ``close``."""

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
            self.software_gl = is_software_gl()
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
