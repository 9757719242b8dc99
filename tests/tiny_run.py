"""A run directory as scripts/train.py writes it (Trainer on make_env of the composed config), for tests."""

import functools
from pathlib import Path

from mimic.algos.trainer import Trainer
from mimic.config import compose_config
from mimic.envs.factory import make_env


def write_run(run_dir: Path, *overrides: str, train: bool = False) -> Path:
    """Train ``run_dir`` for the budget the overrides give (``train``), or save its untrained networks as its one
    checkpoint."""
    cfg = compose_config(*overrides, f"run_dir={run_dir}")
    trainer = Trainer(cfg, functools.partial(make_env, cfg), run_dir=run_dir, progress=False)
    try:
        if train:
            trainer.run()
        else:
            trainer.save()
    finally:
        trainer.close()
    return run_dir
