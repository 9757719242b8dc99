"""What a training run starts from, checked once: the config's values, the checkpoint a resume continues from,
the config it continues with, and a budget that is not spent yet.

The command line (``mimic.commands.train``) runs each check before what it protects: the values before anything
is printed, the resume target before a run directory is made, the budget before envs are built. It hands the
trainer the result with ``checked=True``. A trainer given a bare config (a library caller's) runs them itself:
:func:`check_run` when it is built, :func:`refuse_reached_budget` when ``run`` starts.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from omegaconf import DictConfig

from mimic.config import (
    budget_reached,
    budget_reached_message,
    config_for_resume,
    resume_differences,
    validate_config,
)
from mimic.errors import BudgetReached, ConfigError


@dataclasses.dataclass(frozen=True)
class ResumePoint:
    """The checkpoint a resumed run continues from: its file, the run's directory, the loaded state, and the
    newer checkpoints of the run that failed to load (set aside when the run goes on)."""

    checkpoint: Path
    run_dir: Path
    state: dict = dataclasses.field(repr=False)
    rejected: tuple[Path, ...] = ()

    @property
    def counters(self) -> tuple[int, int, float]:
        """(iteration, samples, training seconds) the run had reached."""
        return int(self.state["iteration"]), int(self.state["samples"]), float(self.state.get("wall_time", 0.0))


def check_resume_target(target) -> None:
    """A ``resume=`` that names nothing is a user's error, told before anything is made in its name."""
    if target and not Path(target).exists():
        raise FileNotFoundError(f"resume={target}: no such run directory or checkpoint file")


def resolve_resume_point(target) -> ResumePoint:
    """``resume=`` (a run directory, its ``checkpoints/`` folder or a checkpoint file) -> its newest usable
    checkpoint, loaded on the CPU."""
    # Imported here: torch loads with it, after the command line has said what it is doing.
    from mimic.algos.checkpoint import resolve_resume

    rejected: list[Path] = []
    checkpoint, run_dir, state = resolve_resume(target, map_location="cpu", skipped=rejected)
    return ResumePoint(Path(checkpoint), Path(run_dir), state, tuple(rejected))


def resumed_config(point: ResumePoint, cfg, overrides: list[str] | None = None) -> DictConfig:
    """The config a resumed run trains with. With the command line's ``overrides``: the run's own config with
    the changes ``mimic.config.RESUME_SAFE_KEYS`` allow (``config_for_resume``, which refuses any other). Without:
    ``cfg`` itself, refused unless it is the run's own but for those keys."""
    if overrides is not None:
        from mimic import CONF_DIR

        return config_for_resume(point.state["config"], cfg, overrides, point.run_dir, CONF_DIR)
    diff = resume_differences(point.state["config"], cfg)
    if diff:
        raise ConfigError(f"resume={cfg.resume}: a resumed run keeps the run's own config (only "
                          "mimic.config.RESUME_SAFE_KEYS may change), but " + "; ".join(diff))
    return cfg


def check_run(cfg, resume: ResumePoint | None = None) -> tuple[DictConfig, ResumePoint | None]:
    """The checks of a run given as a bare config, but the budget's: its values, and for ``cfg.resume`` the
    checkpoint (``resume``, when the caller has resolved it already) and that ``cfg`` is the run's own config.
    Returns the config to train with and the resume point (None for a new run)."""
    validate_config(cfg)
    if not cfg.resume:
        return cfg, None
    resume = resume or resolve_resume_point(cfg.resume)
    return resumed_config(resume, cfg), resume


def refuse_reached_budget(train_cfg, iteration: int, samples: int, wall_time: float) -> None:
    """Raise :class:`BudgetReached` when the run's counters have reached one of its budgets (totals over the
    whole run): such a start would train nothing."""
    reached = budget_reached(train_cfg, iteration, samples, wall_time)
    if reached:
        raise BudgetReached(budget_reached_message(reached, train_cfg, iteration, samples, wall_time))
