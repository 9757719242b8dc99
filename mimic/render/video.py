"""Frames from joint coordinates: validating them, offsetting the ghost, choosing and opening a backend
(``auto``: MuJoCo where it can start OpenGL, else matplotlib), then either keeping the frames in memory
(``render_frames``) or streaming them to an H.264 MP4 and, from it, a GIF (``render_video``).
"""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from mimic.captions import caption_frame
from mimic.markers import Marker
from mimic.motion.skeleton import Skeleton
from mimic.render.camera import tracking_camera
from mimic.render.gl import RenderBackendUnavailable
from mimic.render.matplotlib_painter import MatplotlibPainter
from mimic.render.mujoco_painter import MujocoPainter

BACKENDS = ("mujoco", "matplotlib")
GHOST_OFFSET = (0.0, 1.0, 0.0)  # m, world frame


@dataclass(frozen=True)
class RenderResult:
    path: Path  # the MP4
    backend: str  # which backend drew it
    frames: int
    gif_path: Path | None = None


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
            return MujocoPainter(mjcf_path, width, height, ghost, ground)
        except RenderBackendUnavailable as exc:
            if backend == "mujoco":
                raise
            print(f"render: mujoco backend unavailable ({exc}); falling back to matplotlib", file=sys.stderr)
    if ground is not None:
        print("render: the matplotlib backend does not draw the terrain", file=sys.stderr)
    return MatplotlibPainter(skeleton, width, height, camera, ghost)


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
        if isinstance(self.painter, MatplotlibPainter):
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
