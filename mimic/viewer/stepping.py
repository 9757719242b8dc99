"""The viewer's clock: a background thread that steps a playback at the policy rate times the chosen speed.

The controls (pause, speed, restart, clip) may come from any thread (the page's callbacks); they take the same lock
as a step, so they act between two steps, and each hands the new state to ``show`` as a step does. When a step
takes longer than its share of wall-clock time the loop runs as fast as it can instead of bursting to catch up.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable

from mimic.viewer.playback import Playback


def step_interval(policy_hz: float, speed: float) -> float:
    """Wall-clock seconds between two policy steps played at ``speed`` times real time."""
    return 1.0 / (policy_hz * speed)


def checked_speed(speed: float) -> float:
    speed = float(speed)
    if not (math.isfinite(speed) and speed > 0):
        raise ValueError(f"speed must be a positive number (1 = real time), got {speed}")
    return speed


class SteppingLoop:
    """Steps ``playback`` in a daemon thread once started; ``show(playback)`` after every step and control."""

    def __init__(self, playback: Playback, show: Callable[[Playback], None], speed: float = 1.0,
                 paused: bool = False):
        self.playback, self.show = playback, show
        self._speed = checked_speed(speed)
        self._paused = bool(paused)
        self._stopped = False
        self._wake = threading.Condition()  # the lock every step and control holds; notified on each control
        self._thread: threading.Thread | None = None
        self.error: BaseException | None = None  # what ended the thread, if a step raised

    # ------------------------------------------------------------------ controls (any thread)
    @property
    def speed(self) -> float:
        return self._speed

    @speed.setter
    def speed(self, speed: float) -> None:
        speed = checked_speed(speed)
        with self._wake:
            self._speed = speed
            self.show(self.playback)
            self._wake.notify_all()

    @property
    def paused(self) -> bool:
        return self._paused

    @paused.setter
    def paused(self, paused: bool) -> None:
        with self._wake:
            self._paused = bool(paused)
            self.show(self.playback)
            self._wake.notify_all()

    def redraw(self) -> None:
        """``show`` the playback as it is (e.g. after a change of how it is drawn), between two steps."""
        with self._wake:
            self.show(self.playback)

    def restart(self, clip: int | None = None) -> None:
        """A new episode from the start of ``clip`` (None: the current one), shown at once, paused or not."""
        with self._wake:
            self.playback.restart(clip)
            self.show(self.playback)
            self._wake.notify_all()

    def step_once(self) -> None:
        """One step now, shown (the thread's step; also for callers that drive the playback themselves)."""
        with self._wake:
            self.playback.step()
            self.show(self.playback)

    # ------------------------------------------------------------------ the thread
    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def start(self) -> None:
        if self._thread is not None:
            raise RuntimeError("the stepping loop has already been started")
        self._thread = threading.Thread(target=self._run, name="viewer-stepping", daemon=True)
        self._thread.start()

    def stop(self, timeout: float = 5.0) -> None:
        with self._wake:
            self._stopped = True
            self._wake.notify_all()
        if self._thread is not None:
            self._thread.join(timeout)

    def _run(self) -> None:
        try:
            due = time.monotonic()
            with self._wake:
                while not self._stopped:
                    if self._paused:
                        self._wake.wait()
                        due = time.monotonic()  # a resumed playback starts on the beat, not behind it
                        continue
                    wait = due - time.monotonic()
                    if wait > 0:
                        self._wake.wait(wait)  # woken early by a control: look again
                        continue
                    self.step_once()
                    due = max(due + step_interval(self.playback.policy_hz, self._speed), time.monotonic())
        except BaseException as exc:  # noqa: BLE001  (handed to the thread that serves the page, which raises it)
            self.error = exc
