"""When a training run writes a checkpoint: every ``train.checkpoint_every`` iterations and every
``train.checkpoint_every_s`` seconds, whichever comes first (0 or null switches either off).

The clock bounds what a crash loses when iterations are long or their count per checkpoint is large."""

from __future__ import annotations

import time
from collections.abc import Callable


class CheckpointCadence:
    """``due(iteration)`` after each iteration; ``saved()`` once the checkpoint is written restarts the clock."""

    def __init__(self, every: int | None, every_s: float | None, clock: Callable[[], float] = time.monotonic):
        self.every = every
        self.every_s = every_s
        self._clock = clock
        self._last = clock()

    def due(self, iteration: int) -> bool:
        if self.every and iteration % self.every == 0:
            return True
        return bool(self.every_s) and self._clock() - self._last >= self.every_s

    def saved(self) -> None:
        self._last = self._clock()
