"""A run's budgets (``train.max_iterations``, ``train.max_samples``, ``train.max_wall_seconds``): whether one is
reached, and how they read on the terminal.

A budget is a total over the whole run, counted across resumes, so a resumed run that has used its budget has
nothing to train: :func:`budget_reached_message` says so and how to give it more.
"""

from __future__ import annotations

_BUDGETS = ("max_iterations", "max_samples", "max_wall_seconds")


def budget_reached(train_cfg, iteration: int, samples: int, wall_time: float) -> str | None:
    """The first budget (``max_iterations`` / ``max_samples`` / ``max_wall_seconds``, totals over the whole run)
    that the run's counters have reached, or None."""
    done = {"max_iterations": iteration, "max_samples": samples, "max_wall_seconds": wall_time}
    for name in _BUDGETS:
        limit = train_cfg.get(name)
        if limit is not None and done[name] >= limit:
            return name
    return None


def budget_text(train_cfg, iteration: int, samples: int, wall_time: float) -> str:
    """The run's budgets and what is left of them, e.g. ``train.max_iterations=100 (20 more after iteration 80)``."""
    parts = []
    if train_cfg.get("max_iterations") is not None:
        left = max(0, train_cfg.max_iterations - iteration)
        parts.append(f"train.max_iterations={train_cfg.max_iterations} ({left} more after iteration {iteration})")
    if train_cfg.get("max_samples") is not None:
        left = max(0, train_cfg.max_samples - samples)
        parts.append(f"train.max_samples={train_cfg.max_samples} ({left} more after {samples})")
    if train_cfg.get("max_wall_seconds") is not None:
        left = max(0.0, train_cfg.max_wall_seconds - wall_time)
        parts.append(f"train.max_wall_seconds={train_cfg.max_wall_seconds:g} ({left:.0f} s more after "
                     f"{wall_time:.0f} s)")
    return "; ".join(parts) if parts else "none (until Ctrl-C, which saves a checkpoint)"


def budget_reached_message(name: str, train_cfg, iteration: int, samples: int, wall_time: float) -> str:
    done = {"max_iterations": (iteration, f"iteration {iteration}"), "max_samples": (samples, f"{samples} samples"),
            "max_wall_seconds": (wall_time, f"{wall_time:.0f} s of training")}
    where = done[name][1]
    more = {"max_iterations": f"train.max_iterations={iteration + 100} for 100 more iterations",
            "max_samples": f"train.max_samples={samples + 1_000_000} for 1M more samples",
            "max_wall_seconds": f"train.max_wall_seconds={wall_time + 600:.0f} for 10 more minutes"}[name]
    return (f"nothing to train: train.{name}={train_cfg.get(name):g} is reached (the run is at {where}). Budgets "
            f"are totals over the whole run, counted across resumes, not extra: pass e.g. {more}")
