"""Learning speed: train for a wall-clock budget and print NR vs time and samples/s.

    python scripts/bench_learning.py --seconds 300                      # humanoid walk on CPU
    python scripts/bench_learning.py --seconds 300 --device cuda:0 --num-envs 4096 --steps-per-env 32
    python scripts/bench_learning.py --seconds 30 --toy                  # the learner alone (mimic/envs/toy_env.py)
    python scripts/bench_learning.py --seconds 60 -- algo.actor_lr=3e-4  # extra Hydra overrides after --
    torchrun --nproc_per_node=2 scripts/bench_learning.py --seconds 30 --toy   # data-parallel, 2 processes

Uses the same Trainer as scripts/train.py, so the numbers are those of a real run. Under torchrun every rank runs
``--num-envs`` envs, samples and samples/s count all ranks, and rank 0 alone prints.
"""

from __future__ import annotations

import argparse
import functools
import math
import tempfile
from pathlib import Path

import torch

from mimic.algos.checkpoint import capture_rng, restore_rng
from mimic.algos.distributed import init_distributed
from mimic.algos.evaluate import training_episode_length
from mimic.algos.logger import METRICS_FILE, read_metrics
from mimic.algos.trainer import Trainer
from mimic.cli import run_program
from mimic.config import compose_config


def _run(argv: list[str]) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seconds", type=float, required=True, help="training wall-clock budget")
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--num-envs", type=int, default=None)
    parser.add_argument("--steps-per-env", type=int, default=None)
    parser.add_argument("--eval-every", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--toy", action="store_true", help="use the toy env of mimic/envs/toy_env.py")
    parser.add_argument("--run-dir", type=Path, default=None, help="default: a fresh temporary directory")
    parser.add_argument("--length-envs", type=int, default=256,
                        help="envs of the before/after stochastic episode-length measurement (0: skip it)")
    parser.add_argument("--length-horizon", type=int, default=300,
                        help="steps at most per episode of that measurement (longer ones count as this many and "
                             "are reported as at the limit); a character that stands still would otherwise play "
                             "every env to the time limit")
    parser.add_argument("overrides", nargs="*", help="Hydra overrides, e.g. skill=walk algo.actor_lr=1e-4")
    args = parser.parse_args(argv)

    overrides = [f"env.device={args.device}", f"seed={args.seed}", f"train.max_wall_seconds={args.seconds}",
                 f"train.eval_every={args.eval_every}", f"train.log_every={args.eval_every}",
                 "train.checkpoint_every=0"]
    if args.num_envs is not None:
        overrides.append(f"env.num_envs={args.num_envs}")
    if args.steps_per_env is not None:
        overrides.append(f"train.steps_per_env={args.steps_per_env}")
    cfg = compose_config(*overrides, *args.overrides)
    ctx = init_distributed(cfg.env.device)
    cfg.env.device = ctx.device

    if args.toy:
        from mimic.envs.toy_env import make_toy_env

        env_fn = functools.partial(make_toy_env, device=ctx.device)
    else:
        from mimic.envs.factory import make_env

        env_fn = functools.partial(make_env, cfg)
    run_dir = ctx.broadcast_object(args.run_dir or (Path(tempfile.mkdtemp(prefix="bench_learning_"))
                                                     if ctx.is_main else None))
    trainer = Trainer(cfg, env_fn, run_dir=run_dir, progress=False, ctx=ctx)
    measure_lengths = args.length_envs > 0 and not args.toy and ctx.is_main
    if measure_lengths:
        length_env = env_fn(num_envs=args.length_envs, seed=args.seed + 7)
        before = _training_episode_length(trainer, length_env, args.seed + 7, args.length_horizon)
        # Printed now as well, so that a run cut short (and resumed later) still has its starting point.
        print(f"before training: stochastic episode length {before['episode_length']:.1f}, reward/step "
              f"{before['reward_per_step']:.4f}", flush=True)
    try:
        result = trainer.run()
        final = trainer.evaluate() if ctx.is_main else None
        if measure_lengths:
            after = _training_episode_length(trainer, length_env, args.seed + 7, args.length_horizon)
    finally:
        trainer.close()
        ctx.close()
        if measure_lengths:
            length_env.close()
    if not ctx.is_main:
        return

    rows = read_metrics(run_dir / METRICS_FILE)
    print(f"\n{'wall_s':>8} {'samples':>10} {'samples/s':>10} {'reward':>8} {'ep_len':>7} {'NR':>6}")
    for r in rows:
        if not math.isnan(r.get("eval_nr", math.nan)):
            print(f"{r['wall_s']:8.1f} {int(r['samples']):10d} {r['samples_per_s']:10.0f} {r['reward_mean']:8.4f} "
                  f"{r['episode_length_mean']:7.1f} {r['eval_nr']:6.3f}")
    # The learner's bar: mean training episode length of the first iteration against the last ten
    # (iterations in which no episode ended have no length and are skipped).
    lengths = [r["episode_length_mean"] for r in rows if not math.isnan(r["episode_length_mean"])]
    tail = lengths[-10:]
    first_rew = sum(r["reward_mean"] for r in rows[:5]) / len(rows[:5])
    last_rew = sum(r["reward_mean"] for r in rows[-10:]) / len(rows[-10:])
    if lengths:
        print(f"training episode length {lengths[0]:.1f} (first iteration) -> {sum(tail) / len(tail):.1f} "
              f"(last {len(tail)}): x{sum(tail) / len(tail) / lengths[0]:.2f} | reward/step {first_rew:.4f} "
              f"(first 5) -> {last_rew:.4f} (last 10)")
    if measure_lengths:
        print(f"stochastic training episodes played to their end ({args.length_envs} envs, RSI as configured, "
              f"at most {args.length_horizon} steps): "
              f"length {before['episode_length']:.1f} -> {after['episode_length']:.1f} "
              f"(x{after['episode_length'] / max(before['episode_length'], 1e-9):.2f}), reward/step "
              f"{before['reward_per_step']:.4f} -> {after['reward_per_step']:.4f}, reaching the cap "
              f"{before['unfinished_fraction']:.2f} -> {after['unfinished_fraction']:.2f}"
              + (" (resumed: 'before' is the resumed policy)" if cfg.resume else ""))
    total_sps = result["samples"] / max(rows[-1]["wall_s"], 1e-9)
    print(f"device {trainer.device} x {ctx.world_size} process(es) | {result['iteration']} iterations, "
          f"{result['samples']} samples in {rows[-1]['wall_s']:.1f} s = {total_sps:.0f} samples/s | "
          f"final NR {final['eval_nr']:.3f} "
          f"(episode length {final['eval_episode_length']:.1f}) | run dir {run_dir}")


def _training_episode_length(trainer: Trainer, env, seed: int, horizon: int) -> dict:
    """The trainer's current policy on a training-like env, same env seed each time; global RNG left as found."""
    rng = capture_rng()
    env.set_seed(seed)
    torch.manual_seed(seed)
    result = training_episode_length(trainer.actor, env, horizon=min(horizon, env.max_steps))
    restore_rng(rng)
    return result


def main(argv: list[str] | None = None) -> int:
    return run_program(_run, argv)
