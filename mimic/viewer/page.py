"""The viewer's web page, served by viser: the character and its reference ghost in a 3-D scene, and the controls
(play / pause, restart, clip, speed, follow) with the episode's live NR in a side panel.

Each body is one viser frame holding its mesh (``mimic.viewer.geometry``); a step moves the frames. With
"follow" on, the whole scene is shifted so that the midpoint of character and ghost stays at the origin, the
camera's orbit centre, while the 1 m ground grid scrolls by underneath, showing the travel.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from mimic.errors import UserError
from mimic.render import CHARACTER_RGBA, GHOST_OFFSET, GHOST_RGBA, tracking_camera
from mimic.viewer.geometry import COPIES, CharacterPoser
from mimic.viewer.playback import Playback
from mimic.viewer.stepping import SteppingLoop

SPEEDS = (0.1, 0.25, 0.5, 1.0, 2.0)  # times real time, offered in the speed menu
COLORS = {"character": CHARACTER_RGBA, "ghost": GHOST_RGBA}
GRID_SPAN = 40.0  # m of ground grid around the scene's origin
PAUSE, PLAY = "Pause", "Play"


def speed_label(speed: float) -> str:
    return f"{speed:g}x"


def status_markdown(playback: Playback, speed: float, paused: bool) -> str:
    """The side panel's text: the episode's live NR, where it is, and the last finished episode."""
    lines = [f"**NR {playback.nr:.3f}** (so far, of a full episode)",
             f"step {playback.steps} / {playback.horizon} ({playback.seconds:.2f} s), "
             f"clip {playback.clip_names[playback.clip]}, {speed_label(speed)}{', paused' if paused else ''}"]
    last = playback.last_episode
    if last is not None:
        lines.append(f"last episode: NR {last.nr:.3f}, {last.steps} steps{', fell' if last.fell else ''}")
    return "  \n".join(lines)


def follow_shift(poses) -> np.ndarray:
    """[3] the shift that puts the midpoint of the character's and the ghost's roots (in the ground plane) at 0."""
    middle = 0.5 * (poses["character"].position[0] + poses["ghost"].position[0])
    return np.array([-middle[0], -middle[1], 0.0])


def import_viser():
    try:
        import viser
    except ModuleNotFoundError:
        raise UserError("the viewer needs viser: pip install -e \".[viewer]\"") from None
    return viser


class ViewerPage:
    """Serves ``playback`` at http://``host``:``port`` and steps it (``SteppingLoop``) until :meth:`close`."""

    def __init__(self, playback: Playback, mjcf_path: str | Path, *, host: str = "127.0.0.1", port: int = 8080,
                 speed: float = 1.0, paused: bool = False,
                 ghost_offset: tuple[float, float, float] = GHOST_OFFSET):
        viser = import_viser()
        self.playback = playback
        self.poser = CharacterPoser(mjcf_path, ghost_offset)
        try:
            self.server = viser.ViserServer(host=host, port=port, verbose=False)
        except OSError as exc:
            raise UserError(f"cannot serve the viewer on {host}:{port}: {exc.strerror or exc}") from None
        self.host, self.port = host, int(self.server.get_port())
        self._build_scene()
        self.loop = SteppingLoop(playback, self.show, speed=speed, paused=paused)
        self._build_controls()
        self.loop.redraw()
        self.loop.start()

    @property
    def url(self) -> str:
        host = "localhost" if self.host in ("0.0.0.0", "::", "") else self.host
        return f"http://{host}:{self.port}"

    # ------------------------------------------------------------------ scene
    def _build_scene(self) -> None:
        scene = self.server.scene
        scene.set_up_direction("+z")
        self.grid = scene.add_grid("/ground", width=GRID_SPAN, height=GRID_SPAN, plane="xy", cell_size=0.5,
                                   section_size=1.0, fade_distance=0.5 * GRID_SPAN)
        self.world = scene.add_frame("/world", show_axes=False)
        self.bodies = {}  # copy -> one frame per skeleton body (None where a body has no geoms)
        for copy, meshes in self.poser.meshes().items():
            rgba = COLORS[copy]
            by_name = {mesh.body: mesh for mesh in meshes}
            frames = []
            for body in self.poser.body_names:
                if body not in by_name:
                    frames.append(None)
                    continue
                frame = scene.add_frame(f"/world/{copy}/{body}", show_axes=False)
                scene.add_mesh_simple(f"/world/{copy}/{body}/shape", by_name[body].vertices, by_name[body].faces,
                                      color=rgba[:3], opacity=None if rgba[3] >= 1.0 else rgba[3],
                                      cast_shadow=copy == "character")
                frames.append(frame)
            self.bodies[copy] = frames
        # The videos' shot (mimic.render): from the character's front right, a little above, framing it and
        # the ghost; in follow mode their midpoint is the origin, which the camera then orbits.
        skeleton = self.poser.scene.skeleton
        camera = tracking_camera(skeleton, np.zeros((1, 3)))
        forward, _, _ = camera.basis()
        look_at = camera.lookat[0]
        initial = self.server.initial_camera
        initial.look_at = tuple(look_at)
        initial.position = tuple(look_at - forward * camera.distance)
        initial.fov = math.radians(camera.fovy)

    # ------------------------------------------------------------------ controls
    def _build_controls(self) -> None:
        gui, loop, playback = self.server.gui, self.loop, self.playback
        self.status = gui.add_markdown(status_markdown(playback, loop.speed, loop.paused))
        self.play_button = gui.add_button(PLAY if loop.paused else PAUSE)
        self.restart_button = gui.add_button("Restart")
        self.clip_menu = gui.add_dropdown("Clip", playback.clip_names,
                                          initial_value=playback.clip_names[playback.clip])
        speeds = sorted(set(SPEEDS) | {loop.speed})
        self._speeds = {speed_label(s): s for s in speeds}
        self.speed_menu = gui.add_dropdown("Speed", tuple(self._speeds), initial_value=speed_label(loop.speed))
        self.follow = gui.add_checkbox("Follow", initial_value=True)

        @self.play_button.on_click
        def _(_event) -> None:
            self.set_paused(not loop.paused)

        @self.restart_button.on_click
        def _(_event) -> None:
            loop.restart()

        @self.clip_menu.on_update
        def _(_event) -> None:
            loop.restart(playback.clip_names.index(self.clip_menu.value))

        @self.speed_menu.on_update
        def _(_event) -> None:
            self.set_speed(self._speeds[self.speed_menu.value])

        @self.follow.on_update
        def _(_event) -> None:
            loop.redraw()

    def set_paused(self, paused: bool) -> None:
        self.play_button.label = PLAY if paused else PAUSE
        self.loop.paused = paused

    def set_speed(self, speed: float) -> None:
        self.loop.speed = speed

    # ------------------------------------------------------------------ drawing
    def show(self, playback: Playback) -> None:
        """Pose the figures as ``playback`` is now and write its status (the stepping loop calls it, between
        steps, so the env is never read while it steps)."""
        poses = self.poser.pose(*playback.joint_q())
        shift = follow_shift(poses) if self.follow.value else np.zeros(3)
        with self.server.atomic():
            self.world.position = shift
            # Grid lines sit on whole metres of the world: the grid moves by the shift's fraction of a metre.
            self.grid.position = shift - np.floor(shift)
            for copy in COPIES:
                body_poses = poses[copy]
                for b, frame in enumerate(self.bodies[copy]):
                    if frame is not None:
                        frame.position = body_poses.position[b]
                        frame.wxyz = body_poses.wxyz[b]
            self.status.content = status_markdown(playback, self.loop.speed, self.loop.paused)

    # ------------------------------------------------------------------ serving
    def wait(self, poll_s: float = 0.5) -> None:
        """Serve until Ctrl-C; a step that raised ends the wait with its error."""
        while self.loop.running:
            time.sleep(poll_s)
        if self.loop.error is not None:
            raise self.loop.error

    def close(self) -> None:
        self.loop.stop()
        self.server.stop()
