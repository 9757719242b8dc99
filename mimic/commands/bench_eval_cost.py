"""What evaluation costs a training run: the wall-clock of N iterations with evaluation every ``eval_every`` (the
default) against the same N iterations without it, for in-process and background evaluation (the bar: evaluation
at most 10% of the wall-clock).

    python scripts/bench_eval_cost.py --device cuda --num-envs 4096 --iterations 60
    python scripts/bench_eval_cost.py --iterations 20                    # CPU defaults

Each mode runs the Trainer's own loop (``Trainer.run``, so the evaluation hand-over, polling and the wait for the
last evaluation all count), after untimed warm-up iterations that compile and fill caches.
"""

from __future__ import annotations

import argparse
import functools
import tempfile
import time
from pathlib import Path

from mimic.algos.logger import read_metrics
from mimic.algos.trainer import Trainer
from mimic.cli import run_program
from mimic.config import compose_config


def timed_run(args, mode: str) -> tuple[float, int]:
    """Seconds of ``Trainer.run`` for ``args.iterations`` iterations after the warm-up, and evaluations logged."""
    from mimic.envs.factory import make_env

    overrides = [f"env.device={args.device}", "train.checkpoint_every=0", "train.checkpoint_every_s=0",
                 "train.log_every=0", f"train.max_iterations={args.warmup}", "train.eval_every=0"]
    if args.num_envs is not None:
        overrides.append(f"env.num_envs={args.num_envs}")
    cfg = compose_config(*overrides, *args.overrides)
    eval_every = args.eval_every
    if eval_every is None:
        eval_every = int(compose_config(*args.overrides).train.eval_every)
    run_dir = tempfile.mkdtemp(prefix=f"eval_cost_{mode}_")
    trainer = Trainer(cfg, functools.partial(make_env, cfg), run_dir=run_dir, progress=False)
    trainer.run()  # warm-up: compilation, caches, the normaliser's first batch
    trainer.cfg.train.max_iterations = args.warmup + args.iterations
    trainer.cfg.train.eval_every = 0 if mode == "none" else eval_every
    trainer.cfg.train.eval_in_background = mode == "background"
    t0 = time.perf_counter()
    trainer.run()
    seconds = time.perf_counter() - t0
    trainer.close()
    rows = read_metrics(Path(run_dir) / "metrics.csv")
    evaluations = sum(1 for r in rows if r.get("eval_nr", float("nan")) == r.get("eval_nr", float("nan")))
    return seconds, evaluations


def _run(argv: list[str]) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--num-envs", type=int, default=None)
    parser.add_argument("--iterations", type=int, default=40, help="timed iterations per mode")
    parser.add_argument("--warmup", type=int, default=3)
    parser.add_argument("--eval-every", type=int, default=None, help="default: the config's train.eval_every")
    parser.add_argument("--modes", nargs="+", default=["none", "in_process", "background"],
                        choices=["none", "in_process", "background"])
    parser.add_argument("overrides", nargs="*", help="Hydra overrides, e.g. skill=backflip")
    args = parser.parse_args(argv)
    results = {}
    for mode in args.modes:
        seconds, evaluations = timed_run(args, mode)
        results[mode] = seconds
        print(f"{mode:<11} {args.iterations} iterations in {seconds:7.2f} s, {evaluations} evaluations", flush=True)
    if "none" in results:
        for mode in ("in_process", "background"):
            if mode in results:
                share = 1.0 - results["none"] / results[mode]
                print(f"evaluation's share of the wall-clock, {mode}: {share:.1%}")


def main(argv: list[str] | None = None) -> int:
    return run_program(_run, argv)
