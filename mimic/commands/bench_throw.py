"""The throw comparison (DeepMimic sec. 9 and study 004): the same throw task trained three ways, three seeds
each, then the table of throw distance and target error (mean +- std over the seeds).

    # train all 9 runs (each scripts/train.py in its own process, via scripts/bench_skills.py; a run whose directory
    # holds checkpoints is resumed):
    python scripts/bench_throw.py train --root /tmp/throw --device cuda --num-envs 4096 --seconds 1200
    # evaluate each run's newest checkpoint and write the table (and, with --videos, one MP4 per variant):
    python scripts/bench_throw.py report --root /tmp/throw --out benchmarks/THROW.md --card "NVIDIA H100" \\
        --videos benchmarks/videos

The variants (``VARIANTS``; overrides after ``--`` apply to all):
- ``imitation_task``: r = 0.7 r_I + 0.3 r_G on the keyframed throw clip (skill=throw task=throw);
- ``task_only``: from scratch, r = r_G alone: no imitation reward, no reference in the action (no residual) or
  the observation, every episode from the clip's first frame (no RSI) to the clip's end (no early termination);
- ``task_only_forward``: as task_only with study 004's reward, the ball's distance thrown forward.
Every run evaluates on targets drawn as in training (conf/task/throw.yaml).
"""

from __future__ import annotations

import argparse
import math
import statistics
from pathlib import Path

from mimic.cli import run_program

# r_G alone pays nothing before the release, so an episode that a fall ends early teaches nothing: from scratch,
# episodes run to the clip's end (no early termination) and the ball is thrown from wherever the hand is.
FROM_SCRATCH = ["task.imitation_weight=0", "env.residual_action=false", "env.reference_action_obs=false",
                "env.rsi=false", "env.et=false"]
VARIANTS = {
    "imitation_task": [],
    "task_only": FROM_SCRATCH,
    "task_only_forward": [*FROM_SCRATCH, "task.reward_form=forward"],
}
METRICS = ("throw_distance", "landing_error", "target_hit", "nr")


def run_name(variant: str, seed: int) -> str:
    return f"{variant}_s{seed}"


def run_specs(seconds: float, seeds: list[int], variants: list[str]) -> list[str]:
    """bench_skills --run specs: ``NAME SECONDS skill=throw task=throw seed=S [variant overrides]``."""
    return [" ".join([run_name(v, s), f"{seconds:g}", "skill=throw", "task=throw", f"seed={s}", *VARIANTS[v]])
            for v in variants for s in seeds]


def cmd_train(args, common: list[str]) -> int:
    from mimic.bench.launch import Launch, RunSpec, train_runs

    launch = Launch(device=args.device, num_envs=args.num_envs, seed=0, parallel=args.parallel,
                    checkpoint_every=args.checkpoint_every, print_every=args.print_every)
    specs = [RunSpec.parse(spec) for spec in run_specs(args.seconds, args.seeds, args.variants)]
    return train_runs(specs, Path(args.root), launch, common)


def mean_std(values: list[float]) -> str:
    values = [v for v in values if not math.isnan(v)]
    if not values:
        return "-"
    std = statistics.stdev(values) if len(values) > 1 else 0.0
    return f"{statistics.fmean(values):.2f} +- {std:.2f}"


def cmd_report(args) -> int:
    from mimic.bench.runs import evaluate_run, run_metrics, run_video, write_table

    root = Path(args.root)
    lines = ["| variant | seeds | throw distance [m] | target error [m] | hit rate (< 0.5 m) | eval NR "
             "| samples per run | training wall-clock per run | video |", "|---|---|---|---|---|---|---|---|---|"]
    for variant in args.variants:
        results, walls = [], []
        for seed in args.seeds:
            run_dir = root / run_name(variant, seed)
            if not (run_dir / "checkpoints").is_dir():
                print(f"{run_dir.name}: no checkpoints, left out", flush=True)
                continue
            result = evaluate_run(run_dir, args.device, args.episodes)
            rows = run_metrics(run_dir)
            walls.append(rows[-1]["wall_s"] if rows else math.nan)
            results.append(result)
            print(f"{run_dir.name}: " + ", ".join(f"{k} {result[k]:.3f}" for k in METRICS), flush=True)
        if not results:
            continue
        video = ""
        if args.videos:
            first = root / run_name(variant, args.seeds[0])
            video = run_video(first, Path(args.videos) / f"throw_{variant}.mp4", args.device)
        cells = [mean_std([r[k] for r in results]) for k in METRICS]
        samples = statistics.fmean(r["samples"] for r in results)
        lines.append(f"| {variant} | {len(results)} | {' | '.join(cells)} | {samples / 1e6:.1f}M "
                     f"| {statistics.fmean(walls) / 60:.1f} min | {video} |")
        print(lines[-1], flush=True)
    header = [f"Measured by `scripts/bench_throw.py` on {args.card}: the newest checkpoint of each run, "
              f"deterministic, {args.episodes} evaluation episodes from the clip start, each with its own target "
              "(conf/task/throw.yaml); mean +- std over the seeds. Throw distance: the ball's landing point from "
              "its release point; target error: the landing point from the target. Study 004: 10.81 +- 3.04 m "
              "from scratch with its shaped reward, 0.31 +- 1.40 m with a staged curriculum.", ""]
    write_table(args.out, header + lines)
    return 0


def _run(argv: list[str]) -> int:
    from mimic.bench.launch import split_overrides

    argv, common = split_overrides(argv)
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    for name, what in (("train", "train the runs"), ("report", "evaluate the runs and write the table")):
        p = sub.add_parser(name, help=what)
        p.add_argument("--root", required=True)
        p.add_argument("--device", default="cpu")
        p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
        p.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=list(VARIANTS))
    t = sub.choices["train"]
    t.add_argument("--seconds", type=float, required=True, help="training budget per run (train.max_wall_seconds)")
    t.add_argument("--num-envs", type=int, default=None)
    t.add_argument("--parallel", type=int, default=0, help="runs at once (0: all)")
    t.add_argument("--checkpoint-every", type=int, default=25)
    t.add_argument("--print-every", type=float, default=60.0, help="seconds between progress lines")
    r = sub.choices["report"]
    r.add_argument("--out", default=None, help="markdown file to write (default: print only)")
    r.add_argument("--episodes", type=int, default=64, help="evaluation episodes (targets) per run")
    r.add_argument("--card", default="this machine's CPU")
    r.add_argument("--videos", default=None, help="folder for one MP4 per variant (its first seed; replay.py)")
    args = parser.parse_args(argv)
    if args.command == "train":
        return cmd_train(args, common)
    if common:
        raise SystemExit(f"overrides after -- are for 'train' only, got {common}")
    return cmd_report(args)


def main(argv: list[str] | None = None) -> int:
    return run_program(_run, argv)
