"""Learning speed: train for a wall-clock budget and print NR vs time and samples/s.

    python scripts/bench_learning.py --seconds 300                      # humanoid walk on CPU
    python scripts/bench_learning.py --seconds 300 --device cuda:0 --num-envs 4096 --steps-per-env 32
    python scripts/bench_learning.py --seconds 30 --toy                  # the learner alone (tests/toy_env.py)
    python scripts/bench_learning.py --seconds 60 -- algo.actor_lr=3e-4  # extra Hydra overrides after --
    torchrun --nproc_per_node=2 scripts/bench_learning.py --seconds 30 --toy   # data-parallel, 2 processes

Uses the same Trainer as scripts/train.py, so the numbers are those of a real run. Under torchrun every rank runs
``--num-envs`` envs, samples and samples/s count all ranks, and rank 0 alone prints.
"""

from __future__ import annotations

import argparse
import functools
import math
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from hydra import compose, initialize_config_dir  # noqa: E402

import mimic.config  # noqa: E402,F401  (registers the schema)
from mimic import CONF_DIR, PROJECT_ROOT  # noqa: E402
from mimic.algos.distributed import init_distributed  # noqa: E402
from mimic.algos.logger import METRICS_FILE, read_metrics  # noqa: E402
from mimic.algos.trainer import Trainer  # noqa: E402


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seconds", type=float, required=True, help="training wall-clock budget")
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--num-envs", type=int, default=None)
    parser.add_argument("--steps-per-env", type=int, default=None)
    parser.add_argument("--eval-every", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--toy", action="store_true", help="use the toy env of tests/toy_env.py")
    parser.add_argument("--run-dir", type=Path, default=None, help="default: a fresh temporary directory")
    parser.add_argument("overrides", nargs="*", help="Hydra overrides, e.g. skill=walk algo.actor_lr=1e-4")
    args = parser.parse_args(argv)

    overrides = [f"env.device={args.device}", f"seed={args.seed}", f"train.max_wall_seconds={args.seconds}",
                 f"train.eval_every={args.eval_every}", f"train.log_every={args.eval_every}",
                 "train.checkpoint_every=0"]
    if args.num_envs is not None:
        overrides.append(f"env.num_envs={args.num_envs}")
    if args.steps_per_env is not None:
        overrides.append(f"train.steps_per_env={args.steps_per_env}")
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        cfg = compose("config", overrides=overrides + list(args.overrides))
    ctx = init_distributed(cfg.env.device)
    cfg.env.device = ctx.device

    if args.toy:
        sys.path.insert(0, str(PROJECT_ROOT))
        from tests.toy_env import make_toy_env

        env_fn = functools.partial(make_toy_env, device=ctx.device)
    else:
        from mimic.envs.factory import make_env

        env_fn = functools.partial(make_env, cfg)
    run_dir = ctx.broadcast_object(args.run_dir or (Path(tempfile.mkdtemp(prefix="bench_learning_"))
                                                     if ctx.is_main else None))
    trainer = Trainer(cfg, env_fn, run_dir=run_dir, progress=False, ctx=ctx)
    try:
        result = trainer.run()
        final = trainer.evaluate() if ctx.is_main else None
    finally:
        trainer.close()
        ctx.close()
    if not ctx.is_main:
        return

    rows = read_metrics(run_dir / METRICS_FILE)
    print(f"\n{'wall_s':>8} {'samples':>10} {'samples/s':>10} {'reward':>8} {'ep_len':>7} {'NR':>6}")
    for r in rows:
        if not math.isnan(r.get("eval_nr", math.nan)):
            print(f"{r['wall_s']:8.1f} {int(r['samples']):10d} {r['samples_per_s']:10.0f} {r['reward_mean']:8.4f} "
                  f"{r['episode_length_mean']:7.1f} {r['eval_nr']:6.3f}")
    total_sps = result["samples"] / max(rows[-1]["wall_s"], 1e-9)
    print(f"device {trainer.device} x {ctx.world_size} process(es) | {result['iteration']} iterations, "
          f"{result['samples']} samples in {rows[-1]['wall_s']:.1f} s = {total_sps:.0f} samples/s | final NR {final['eval_nr']:.3f} "
          f"(episode length {final['eval_episode_length']:.1f}) | run dir {run_dir}")


if __name__ == "__main__":
    main()
