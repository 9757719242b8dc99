"""A trained run's policy and the evaluation env it acts in: what the scripts that play or export a run load
(``scripts/replay.py``, ``scripts/export.py``, ``scripts/view.py``)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from omegaconf import DictConfig

from mimic.algos.policy_io import LoadedPolicy, load_policy, run_source, saved_config
from mimic.envs.factory import make_env
from mimic.envs.mimic_env import MimicEnv

__all__ = ["load_trained_run", "run_source"]


def load_trained_run(run_or_checkpoint: str | Path, device: str = "cpu",
                     configure: Callable[[DictConfig], None] | None = None) -> tuple[MimicEnv, LoadedPolicy]:
    """(the run's evaluation env of one character on ``device``, the run's actor loaded for it) of a run directory
    (its newest valid checkpoint) or a checkpoint file. The env is built from the run's own config after
    ``configure(cfg)`` has adjusted it (e.g. the episode length); the caller closes it."""
    cfg = saved_config(run_or_checkpoint)
    cfg.env.device = device
    if configure is not None:
        configure(cfg)
    env = make_env(cfg, num_envs=1, eval_mode=True, seed=int(cfg.seed))
    try:
        return env, load_policy(run_or_checkpoint, env, device=device)
    except BaseException:
        env.close()
        raise
