"""Finding a headless OpenGL platform (EGL, else OSMesa) on which MuJoCo can draw in this process, and telling a
CPU rasteriser from a GPU, without letting a failed attempt spoil the process for the next platform.
"""

from __future__ import annotations

import functools
import os
import subprocess
import sys


class RenderBackendUnavailable(RuntimeError):
    """The requested backend cannot draw on this machine (e.g. no headless OpenGL for MuJoCo)."""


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


def is_software_gl() -> bool:
    """Whether the current GL context rasterises on the CPU (Mesa's llvmpipe / softpipe / swrast, OSMesa)."""
    from OpenGL import GL

    renderer = (GL.glGetString(GL.GL_RENDERER) or b"").decode(errors="replace").lower()
    return any(name in renderer for name in ("llvmpipe", "softpipe", "swrast", "software"))
