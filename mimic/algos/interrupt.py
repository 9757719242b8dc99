"""Ctrl-C as a request to stop: the first press lets the training loop finish its iteration and save a checkpoint,
the second aborts at once."""

from __future__ import annotations

import signal
import threading
from collections.abc import Callable

from mimic.errors import Aborted


class StopOnCtrlC:
    """A ``with`` block during which the first SIGINT sets ``requested`` (and calls ``on_request``) and the second
    raises :class:`Aborted` with ``abort_message()``. The previous handler comes back when the block ends.

    Python takes signals in the main thread only, so elsewhere (a run in a worker thread) nothing is installed and
    Ctrl-C keeps its usual effect."""

    def __init__(self, on_request: Callable[[], None], abort_message: Callable[[], str]):
        self.requested = False
        self._on_request = on_request
        self._abort_message = abort_message
        self._previous = None

    def __enter__(self) -> StopOnCtrlC:
        if threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGINT, self._handle)
        return self

    def __exit__(self, *exc) -> None:
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)
            self._previous = None

    def _handle(self, signum, frame) -> None:
        if self.requested:
            raise Aborted(self._abort_message())
        self.requested = True
        self._on_request()
