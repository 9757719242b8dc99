"""Goal markers: the shapes a video draws over the character to show its task's goal (a target, a ball, the
desired direction). Tasks describe them (``goal_markers`` in ``mimic.envs.tasks``); ``mimic.render`` draws them.

Positions are in the env-local frame of the env the video shows, the frame of its joint coordinates and ground.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Marker", "KINDS", "GROUND_LIFT", "TARGET_RGBA", "HIT_RGBA", "DIRECTION_RGBA", "BALL_RGBA"]

KINDS = ("sphere", "disc", "arrow")

# Shapes on the ground float this far above it, so that the ground never shows through them.
GROUND_LIFT = 0.01  # m

# Colours apart from the character's orange and the ghost's blue (mimic.render).
TARGET_RGBA = (0.9, 0.12, 0.12, 0.75)  # a target not (yet) hit
HIT_RGBA = (0.15, 0.8, 0.25, 0.75)  # ... and once hit
DIRECTION_RGBA = (0.8, 0.15, 0.85, 1.0)  # a desired direction of travel
BALL_RGBA = (0.97, 0.97, 0.97, 1.0)


@dataclass(frozen=True)
class Marker:
    """One shape: a ``sphere`` (centre ``position``, ``radius``), a ``disc`` lying flat (centre ``position``, normal
    +z, ``radius``) or an ``arrow`` from ``position`` to ``tip`` (shaft ``radius``; no arrow where they coincide)."""

    kind: str
    position: tuple[float, float, float]  # m, env-local
    radius: float  # m
    rgba: tuple[float, float, float, float]
    tip: tuple[float, float, float] | None = None  # m, env-local: an arrow's head

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"marker kind must be one of {KINDS}, got {self.kind!r}")
        if (self.tip is None) == (self.kind == "arrow"):
            raise ValueError(f"a {self.kind} marker {'needs' if self.kind == 'arrow' else 'takes no'} tip")
        if len(self.position) != 3 or len(self.rgba) != 4 or (self.tip is not None and len(self.tip) != 3):
            raise ValueError("a marker's position and tip are (x, y, z), its rgba four values")
        if not self.radius > 0.0:
            raise ValueError(f"a marker's radius must be positive, got {self.radius}")
