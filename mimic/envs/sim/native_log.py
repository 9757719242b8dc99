"""What Warp and MuJoCo print, routed to the ``mimic.native`` logger; Warp's start-up.

What Warp and MuJoCo say (Warp's banner, its "Module ... load on device" lines and warnings, the CUDA-driver
notice its C code prints, MuJoCo's warnings) goes to :data:`NATIVE_LOG` instead of the terminal and MuJoCo's
MUJOCO_LOG.TXT in the working directory. scripts/train.py sends it to the run's train.log only; without logging
set up, Python prints its warnings (not its info) to stderr. Importing this module installs both hooks.
"""

from __future__ import annotations

import contextlib
import ctypes
import logging
import os
import sys
import tempfile

import mujoco
import warp as wp

from mimic.envs.sim.newton_adapter import warp_initialized

NATIVE_LOG = logging.getLogger("mimic.native")


class _WarpToLogging:
    """Warp's logger protocol (``warp.set_logger``) onto :data:`NATIVE_LOG`."""

    def debug(self, message: str) -> None:
        NATIVE_LOG.debug("Warp: %s", message)

    def info(self, message: str) -> None:
        NATIVE_LOG.info("Warp: %s", message)

    def warning(self, message: str, category=None, stacklevel: int = 1) -> None:
        NATIVE_LOG.warning("Warp: %s", str(message).strip())

    def error(self, message: str) -> None:
        NATIVE_LOG.error("Warp: %s", message)


def _mujoco_warning(message: str) -> None:
    NATIVE_LOG.warning("MuJoCo: %s", message)


wp.set_logger(_WarpToLogging())
mujoco.set_mju_user_warning(_mujoco_warning)  # instead of MUJOCO_LOG.TXT in the working directory and stdout


@contextlib.contextmanager
def c_output_to_log():
    """What C code writes to file descriptors 1 and 2 meanwhile goes to :data:`NATIVE_LOG`, line by line."""
    sys.stdout.flush()
    sys.stderr.flush()
    with tempfile.TemporaryFile() as sink:
        saved = []
        try:
            for fd in (1, 2):
                saved.append((fd, os.dup(fd)))
                os.dup2(sink.fileno(), fd)
        except OSError:  # no such descriptor (a daemon, an embedded interpreter): leave the output alone
            pass
        try:
            yield
        finally:
            with contextlib.suppress(Exception):
                ctypes.CDLL(None).fflush(None)
            sys.stdout.flush()
            sys.stderr.flush()
            for fd, copy_fd in saved:
                os.dup2(copy_fd, fd)
                os.close(copy_fd)
        sink.seek(0)
        for line in sink.read().decode(errors="replace").splitlines():
            if line.strip():
                NATIVE_LOG.info("%s", line.rstrip())


def init_warp() -> None:
    """Initialise Warp now (it would on first use), with what its C code prints routed to :data:`NATIVE_LOG`."""
    if not warp_initialized():
        with c_output_to_log():
            wp.init()
