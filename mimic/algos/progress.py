"""What a training run tells its user: messages, the progress bar, a line every ``train.log_every`` iterations and
the summary it ends with. The texts are pure functions of the run's numbers."""

from __future__ import annotations

import logging
import math
import os
from pathlib import Path

from tqdm.auto import tqdm

from mimic.config import budget_text

log = logging.getLogger("mimic.train")


def say(message: str, level: int = logging.INFO) -> None:
    """To the ``mimic.train`` logger, or printed when logging is not set up (through tqdm, so a bar stays whole)."""
    if log.hasHandlers():
        log.log(level, message)
    else:
        tqdm.write(message)


def problem_name(cfg) -> str:
    """``humanoid (walk)``: the character and the skill of a config."""
    character = (cfg.get("character") or {}).get("name", "?")
    skill = (cfg.get("skill") or {}).get("name", "?")
    return f"{character} ({skill})"


def budget_line(train_cfg, resumed: bool, iteration: int, samples: int, wall_time: float) -> str:
    # A resumed run's budgets count what its earlier starts did, which a user may not expect: say so.
    lead = "budgets (totals over the whole run, not extra): " if resumed else "budget: "
    return lead + budget_text(train_cfg, iteration, samples, wall_time)


def last_checkpoint_text(checkpoint: Path | None, iteration: int) -> str:
    if checkpoint is None:
        return "no checkpoint was written"
    return f"the last checkpoint is {checkpoint} (iteration {iteration})"


def iteration_line(m: dict) -> str:
    parts = [f"it {m['iteration']}", f"samples {m['samples']}", f"{m['samples_per_s']:.0f}/s",
             f"reward {m['reward_mean']:.4f}", f"ep_len {m['episode_length_mean']:.1f}",
             f"ET {m['terminated_fraction']:.2f}", f"kl {m['kl']:.4f}",
             f"clip {m['clip_fraction']:.3f}", f"EV {m['explained_variance']:.3f}"]
    if "eval_nr" in m:
        parts.append(f"NR {m['eval_nr']:.3f}")
    return " | ".join(parts)


def final_summary(run_dir: str | os.PathLike, result: dict, iteration: int, samples: int, wall_time: float,
                  checkpoint: Path | None) -> str:
    """Where the run is, why it stopped, its last numbers and checkpoint."""
    parts = [f"run directory {run_dir}",
             f"stopped ({result.get('stop_reason')}) at iteration {iteration}, {samples} samples, "
             f"{wall_time:.1f} s of training"]
    if "reward_mean" in result:
        parts.append(f"reward {result['reward_mean']:.4f}, episode length {result['episode_length_mean']:.1f}")
    if result.get("eval_nr") is not None and not math.isnan(result["eval_nr"]):
        parts.append(f"last evaluation NR {result['eval_nr']:.3f}")
    parts.append(f"checkpoint {checkpoint}" if checkpoint else "no checkpoint")
    return " | ".join(parts)


def samples_total(train_cfg, per_iteration: int, fills_normalizer: bool) -> int | None:
    """The samples a run will have when its budget stops it (the bar's end), or None when only time or Ctrl-C
    stops it. Filling an empty normaliser costs one batch (``Trainer.warm_up_normalizer``)."""
    if train_cfg.max_samples:
        return train_cfg.max_samples
    if train_cfg.max_iterations:
        return train_cfg.max_iterations * per_iteration + (per_iteration if fills_normalizer else 0)
    return None


class ProgressBar:
    """A tqdm bar over the run's samples, with the iteration, samples/s, mean reward and newest NR beside it."""

    def __init__(self, total: int | None, initial: int, enabled: bool):
        self._bar = tqdm(total=total, initial=initial, unit="samples", unit_scale=True, disable=not enabled,
                         dynamic_ncols=True)

    def show(self, metrics: dict, nr: float) -> None:
        self._bar.update(metrics["samples"] - self._bar.n)
        self._bar.set_postfix(it=metrics["iteration"], sps=f"{metrics['samples_per_s']:.0f}",
                              reward=f"{metrics['reward_mean']:.3f}", NR=f"{nr:.3f}")

    def close(self) -> None:
        self._bar.close()
