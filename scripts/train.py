"""Train a DeepMimic policy with PPO.

    python scripts/train.py                                   # humanoid walk, CPU defaults
    python scripts/train.py env.num_envs=4096 env.device=cuda:0
    python scripts/train.py -m env.rsi=true,false env.et=true,false   # RSI / ET ablation, 4 seeded jobs
    python scripts/train.py resume=outputs/2026-01-01/12-00-00      # continue a run (dir or checkpoint file)

Logs, checkpoints and the resolved config go to the run directory (``run_dir``, default Hydra's output dir;
a resumed run continues in its own directory). Ctrl-C saves a checkpoint and exits.
"""

from __future__ import annotations

import functools
import sys
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import mimic.config  # noqa: E402,F401  (registers the schema as base_config)
from mimic.algos.trainer import Trainer  # noqa: E402


@hydra.main(version_base="1.3", config_path="../conf", config_name="config")
def main(cfg: DictConfig) -> float | None:
    from mimic.envs.factory import make_env

    run_dir = cfg.run_dir or (None if cfg.resume else HydraConfig.get().runtime.output_dir)
    trainer = Trainer(cfg, functools.partial(make_env, cfg), run_dir=run_dir)
    try:
        result = trainer.run()
    finally:
        trainer.close()
    # The return value is what Hydra sweepers optimise: the last evaluation's NR when there was one.
    return result.get("eval_nr")


if __name__ == "__main__":
    main()
