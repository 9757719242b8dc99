"""The terrain kinds: one strip of ground along +x each, as vertex heights of a heightfield and the direction of
its path (the way a traversal task asks the character to go).

A strip starts with a flat run-up (``start_length``, height 0: the spawn area), then its obstacles until
``strip_length``:

* ``stairs``: flights of ``steps_per_flight`` steps up (riser ``step_height``, tread ``step_length``), a landing,
  as many steps down, a landing, and again.
* ``gaps`` (dense gaps): gaps of ``gap_length`` down to the pit floor between platforms of ``platform_length``.
* ``mixed`` (mixed obstacles): each obstacle, drawn uniformly, is a gap, a step up, a step down or a block of
  ``block_height`` x ``block_length`` to step over, each followed by a platform. The ground level stays within
  [0, 3 * step_height[1]].
* ``beam`` (winding balance beam): a beam of ``beam_width`` at height 0 over the pit, its centre line swinging
  sideways as ``A sin(2 pi u / lambda)`` (A from ``beam_amplitude``, lambda from ``beam_wavelength``, u the distance
  past the run-up); its path follows the centre line.

Every range ``[lo, hi]`` is drawn uniformly from the numpy generator passed in, one draw per obstacle (per strip
for the beam's shape), so a strip is a function of its seed. Heights are sampled at the vertices the caller
gives; the physics (MuJoCo's heightfield) is the surface through those vertices.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from mimic.config import TerrainCfg
from mimic.errors import ConfigError

# Keys of TerrainCfg every kind needs, then the ones each kind adds.
COMMON_KEYS = ("cell", "strips", "strip_length", "strip_width", "start_length", "spawn_x", "pit_depth")
KIND_KEYS = {
    "stairs": ("step_height", "step_length", "steps_per_flight", "landing_length"),
    "gaps": ("gap_length", "platform_length"),
    "mixed": ("step_height", "gap_length", "platform_length", "block_height", "block_length"),
    "beam": ("beam_width", "beam_amplitude", "beam_wavelength"),
}
RANGE_KEYS = ("step_height", "step_length", "steps_per_flight", "landing_length", "gap_length", "platform_length",
              "block_height", "block_length", "beam_amplitude", "beam_wavelength")


def check_terrain_cfg(cfg: TerrainCfg) -> None:
    """A ConfigError naming the keys a kind needs but lacks, the keys it does not take, and bad ranges."""
    needs = COMMON_KEYS + KIND_KEYS[cfg.name]
    missing = [k for k in needs if getattr(cfg, k) is None]
    extra = [k for k in RANGE_KEYS + ("beam_width",) if k not in needs and getattr(cfg, k) is not None]
    problems = ([f"needs {missing}"] if missing else []) + ([f"takes no {extra}"] if extra else [])
    for key in RANGE_KEYS:
        value = getattr(cfg, key)
        if key in needs and value is not None and (len(value) != 2 or value[0] > value[1]):
            problems.append(f"{key} must be a range [lo, hi] with lo <= hi, got {list(value)}")
    if not problems and cfg.spawn_x > cfg.start_length:
        problems.append(f"spawn_x={cfg.spawn_x} lies past the run-up (start_length={cfg.start_length})")
    if not problems and cfg.start_length > cfg.strip_length:
        problems.append(f"start_length={cfg.start_length} is longer than the strip ({cfg.strip_length})")
    if not problems and cfg.name == "beam" and 2 * cfg.beam_amplitude[1] + cfg.beam_width > cfg.strip_width:
        problems.append(f"the beam swings {2 * cfg.beam_amplitude[1] + cfg.beam_width:g} m wide (2 beam_amplitude "
                        f"+ beam_width), more than strip_width={cfg.strip_width}")
    if problems:
        raise ConfigError(f"terrain '{cfg.name}': " + "; ".join(problems))


def _uniform(rng: np.random.Generator, bounds) -> float:
    return float(rng.uniform(bounds[0], bounds[1]))


def _integer(rng: np.random.Generator, bounds) -> int:
    return int(rng.integers(int(bounds[0]), int(bounds[1]) + 1))


def _stairs(cfg: TerrainCfg, rng: np.random.Generator, x: float) -> list[tuple[float, float]]:
    """(length, height) segments from ``x`` on: up a flight, a landing, down as many, a landing, ..."""
    segments, level = [], 0.0
    while x < cfg.strip_length:
        steps, rise, tread = _integer(rng, cfg.steps_per_flight), _uniform(rng, cfg.step_height), \
            _uniform(rng, cfg.step_length)
        for direction in (1.0, -1.0):
            for _ in range(steps):
                level += direction * rise
                segments.append((tread, level))
                x += tread
            # Steps down end back at 0 up to rounding; the landing sits exactly there.
            level = level if direction > 0 else 0.0
            landing = _uniform(rng, cfg.landing_length)
            segments.append((landing, level))
            x += landing
    return segments


def _gaps(cfg: TerrainCfg, rng: np.random.Generator, x: float) -> list[tuple[float, float]]:
    segments = []
    while x < cfg.strip_length:
        gap, platform = _uniform(rng, cfg.gap_length), _uniform(rng, cfg.platform_length)
        segments += [(gap, -cfg.pit_depth), (platform, 0.0)]
        x += gap + platform
    return segments


def _mixed(cfg: TerrainCfg, rng: np.random.Generator, x: float) -> list[tuple[float, float]]:
    segments, level, top = [], 0.0, 3.0 * cfg.step_height[1]
    while x < cfg.strip_length:
        kind = int(rng.integers(4))  # 0 gap, 1 step up, 2 step down, 3 block
        if kind == 0:
            gap = _uniform(rng, cfg.gap_length)
            segments.append((gap, -cfg.pit_depth))
            x += gap
        elif kind in (1, 2):
            rise = _uniform(rng, cfg.step_height)
            up = (kind == 1 and level + rise <= top) or level - rise < 0.0
            level += rise if up else -rise
        else:
            block = _uniform(rng, cfg.block_length)
            segments.append((block, level + _uniform(rng, cfg.block_height)))
            x += block
        platform = _uniform(rng, cfg.platform_length)
        segments.append((platform, level))
        x += platform
    return segments


PROFILES: dict[str, Callable[[TerrainCfg, np.random.Generator, float], list[tuple[float, float]]]] = {
    "stairs": _stairs, "gaps": _gaps, "mixed": _mixed}


def profile_heights(segments: list[tuple[float, float]], start: float, xs: np.ndarray) -> np.ndarray:
    """Heights at ``xs`` of a run-up at 0 on [0, start) followed by ``segments`` (length, height) end to end."""
    ends = start + np.cumsum([length for length, _ in segments])
    levels = np.array([0.0] + [height for _, height in segments])
    bounds = np.concatenate([[start], ends])
    index = np.searchsorted(bounds, xs, side="right")  # 0: run-up, i: segment i - 1
    return levels[np.minimum(index, len(levels) - 1)]


def beam_centre(cfg: TerrainCfg, rng: np.random.Generator, xs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(lateral offset of the centre line [C], its direction's yaw [C]) at ``xs``: straight over the run-up, then a
    sine of one amplitude and wavelength drawn for this strip, starting on the strip's axis."""
    amplitude = _uniform(rng, cfg.beam_amplitude) * (1.0 if rng.random() < 0.5 else -1.0)
    wavelength = _uniform(rng, cfg.beam_wavelength)
    u = np.maximum(xs - cfg.start_length, 0.0)
    k = 2.0 * np.pi / wavelength
    offset = amplitude * np.sin(k * u)
    slope = np.where(xs > cfg.start_length, amplitude * k * np.cos(k * u), 0.0)
    return offset, np.arctan(slope)


def strip(cfg: TerrainCfg, rng: np.random.Generator, xs: np.ndarray, ys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One strip of kind ``cfg.name``: (heights [len(ys), len(xs)] at vertices (ys[i], xs[j]), path yaw [len(xs)]).
    ``xs`` run from the strip's start, ``ys`` across it from its centre line."""
    if cfg.name == "beam":
        offset, yaw = beam_centre(cfg, rng, xs)
        # The beam's cross-section along y is wider than beam_width where the centre line runs at an angle.
        half = 0.5 * cfg.beam_width / np.cos(yaw)
        on_beam = np.abs(ys[:, None] - offset[None, :]) <= half[None, :]
        heights = np.where(on_beam | (xs[None, :] <= cfg.start_length), 0.0, -cfg.pit_depth)
        return heights, yaw
    heights = profile_heights(PROFILES[cfg.name](cfg, rng, cfg.start_length), cfg.start_length, xs)
    return np.broadcast_to(heights, (len(ys), len(xs))).copy(), np.zeros(len(xs))
