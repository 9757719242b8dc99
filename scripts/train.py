"""Train a DeepMimic policy with PPO.

    python scripts/train.py                                   # humanoid walk, CPU defaults
    python scripts/train.py env.num_envs=4096 env.device=cuda:0
    python scripts/train.py -m env.rsi=true,false env.et=true,false   # RSI / ET ablation, 4 seeded jobs
    python scripts/train.py resume=outputs/2026-01-01/12-00-00      # continue a run (dir or checkpoint file)
    torchrun --nproc_per_node=4 scripts/train.py env.device=cuda env.num_envs=4096   # data-parallel, 4 GPUs

Under torchrun each rank runs ``env.num_envs`` envs (on ``cuda:LOCAL_RANK`` when env.device is cuda, NCCL; gloo on
CPU); rank 0 alone logs, evaluates and writes the run directory (Hydra's files included). No ``-m`` sweeps under
torchrun. A run may be resumed with any number of processes.

Logs, checkpoints and the resolved config go to the run directory (``run_dir``, default Hydra's output dir;
a resumed run continues in its own directory). Ctrl-C saves a checkpoint and exits.
"""

from __future__ import annotations

import functools
import os
import sys
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import mimic.config  # noqa: E402,F401  (registers the schema as base_config)
from mimic.algos.distributed import init_distributed, launched_world_size  # noqa: E402
from mimic.algos.trainer import Trainer  # noqa: E402

# Ranks other than 0 must not write Hydra's output directory (.hydra/, the job log): point it at the launch
# directory, which exists, and switch its files off. Hydra lets the last of repeated overrides win.
_SILENT_HYDRA = ("hydra.output_subdir=null", "hydra/job_logging=disabled", "hydra/hydra_logging=disabled")


@hydra.main(version_base="1.3", config_path="../conf", config_name="config")
def main(cfg: DictConfig) -> float | None:
    from mimic.envs.factory import make_env

    ctx = init_distributed(cfg.env.device)
    cfg.env.device = ctx.device  # cuda:LOCAL_RANK under torchrun
    run_dir = cfg.run_dir or (None if cfg.resume else HydraConfig.get().runtime.output_dir)
    run_dir = ctx.broadcast_object(run_dir)  # Hydra's timestamped directory may differ between ranks
    trainer = Trainer(cfg, functools.partial(make_env, cfg), run_dir=run_dir, ctx=ctx)
    try:
        result = trainer.run()
    finally:
        trainer.close()
        ctx.close()
    # The return value is what Hydra sweepers optimise: the last evaluation's NR when there was one.
    return result.get("eval_nr")


if __name__ == "__main__":
    if launched_world_size() > 1 and int(os.environ.get("RANK", "0")) > 0:
        sys.argv += [*_SILENT_HYDRA, f"hydra.run.dir={os.getcwd()}"]
    main()
