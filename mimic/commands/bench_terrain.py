"""Terrain traversal measured: how far the heightmap policies get on terrain against the flat-ground policy, and
how fast the heightmap network trains against the flat one.

    # 1. learn: a flat-ground baseline and one run per terrain, all at once on one device (scripts/bench_skills.py):
    python scripts/bench_skills.py train --root /tmp/terrain --device cuda --num-envs 4096 \\
        --run "run_flat 900 skill=run task=traverse" \\
        --run "run_gaps 900 skill=run task=traverse terrain=gaps" \\
        --run "run_stairs 900 skill=run task=traverse terrain=stairs" -- train.eval_every=25
    # 2. report: every run's newest checkpoint, deterministic, E episodes from the run-up of strips training never
    #    saw: NR, distance along d* (progress_m) and its ratio to the --flat run's (bar: >= 0.8), one MP4 each:
    python scripts/bench_terrain.py report --root /tmp/terrain --flat run_flat --device cuda \\
        --card "NVIDIA H100" --out benchmarks/TERRAIN.md --videos benchmarks/videos
    # 3. speed, alone on the device: training samples/s of the flat network on flat ground and of the heightmap
    #    network on each terrain (bar: >= 0.5 of flat), with collection and update times per iteration:
    python scripts/bench_terrain.py speed --device cuda --num-envs 4096 --iterations 30 \\
        --card "NVIDIA H100" --out benchmarks/TERRAIN_SPEED.md

``speed`` runs ``scripts/train.py`` once per terrain (``--terrains``, ``flat`` first) for ``--iterations``
iterations without evaluation and reports the medians after the first ``--warmup`` (graph capture and kernel
compilation land there); overrides after the options go to every run (``terrain.cell=0.1``: a coarser field,
fewer heightfield prisms under each geom for MuJoCo's collision).
"""

from __future__ import annotations

import argparse
import math
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from mimic import PROJECT_ROOT
from mimic.cli import run_program


def _write(lines: list[str], out: str | None) -> None:
    """Print the markdown ``lines``, then write them to ``out``."""
    from mimic.bench.runs import write_table

    print("\n".join(lines))
    write_table(out, lines)


def _cell(value: float, fmt: str = ".2f") -> str:
    return "-" if value is None or math.isnan(value) else format(value, fmt)


def cmd_report(args) -> int:
    from mimic.algos.checkpoint import CheckpointError
    from mimic.algos.logger import METRICS_FILE
    from mimic.algos.policy_io import saved_config
    from mimic.bench.runs import evaluate_run, find_runs, run_metrics, run_video

    root = Path(args.root)
    runs = find_runs(root)
    if not runs:
        raise SystemExit(f"no runs (*/{METRICS_FILE}) under {root}")
    results = {}
    for run_dir in runs:
        try:
            results[run_dir.name] = evaluate_run(run_dir, args.device, args.eval_episodes)
        except CheckpointError as exc:
            print(f"{run_dir.name}: {exc}", flush=True)
    if args.flat not in results:
        raise SystemExit(f"--flat {args.flat}: no evaluated run of that name under {root} (runs: {sorted(results)})")
    flat_progress = results[args.flat].get("progress_m", math.nan)
    lines = ["| run | terrain | skill | samples | wall-clock | samples/s | NR | episode steps / horizon | distance "
             "along d* (m) | / flat run's | video |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for run_dir in runs:
        if run_dir.name not in results:
            continue
        result, rows = results[run_dir.name], run_metrics(run_dir)
        cfg = saved_config(run_dir)
        terrain = str(cfg.terrain.name)
        progress = result.get("progress_m", math.nan)
        video = ""
        if args.videos:
            video = run_video(run_dir, Path(args.videos) / f"terrain_{run_dir.name}.mp4", args.device)
        rate = statistics.median([r["samples_per_s"] for r in rows[-20:]]) if rows else math.nan
        lines.append(f"| {run_dir.name} | {terrain} | {result['skill']} | {result['samples'] / 1e6:.1f}M "
                     f"| {rows[-1]['wall_s'] / 60 if rows else math.nan:.1f} min | {rate:.0f} | {result['nr']:.3f} "
                     f"| {result['episode_length']:.0f} / {result['horizon']} | {_cell(progress)} "
                     f"| {_cell(progress / flat_progress)} | {video} |")
        print(lines[-1], flush=True)
    header = [f"Measured by `scripts/bench_terrain.py report` on {args.card}; the newest checkpoint of each run, "
              f"deterministic, {args.eval_episodes} episodes from the run-up of strips drawn from seed + 1 (not "
              f"trained on); distance: the centre of mass's travel along d* until the episode ends.", ""]
    _write(header + lines, args.out)
    return 0


def _speed_run(terrain: str, args, work: Path) -> dict:
    from mimic.algos.logger import METRICS_FILE, read_metrics
    from mimic.bench.launch import TRAIN_SCRIPT

    run_dir = work / terrain
    cmd = [sys.executable, str(TRAIN_SCRIPT), f"skill={args.skill}", "task=traverse",
           f"terrain={terrain}", f"env.device={args.device}", f"env.num_envs={args.num_envs}",
           f"train.max_iterations={args.iterations}", "train.eval_every=0", "train.log_every=0",
           "train.checkpoint_every=0", "train.checkpoint_every_s=0", f"run_dir={run_dir}",
           f"hydra.run.dir={run_dir}/hydra", *args.overrides]
    print(f"speed: {terrain} ...", flush=True)
    done = subprocess.run(cmd, cwd=PROJECT_ROOT, capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"speed run on {terrain} failed:\n{done.stdout[-2000:]}\n{done.stderr[-2000:]}")
    rows = read_metrics(run_dir / METRICS_FILE)[args.warmup:]
    if not rows:
        raise SystemExit(f"speed run on {terrain}: no iterations after the {args.warmup} warm-up ones")
    return {key: statistics.median(r[key] for r in rows)
            for key in ("samples_per_s", "time_collect_s", "time_update_s")}


def cmd_speed(args) -> int:
    terrains = ["flat"] + [t for t in args.terrains if t != "flat"]
    with tempfile.TemporaryDirectory(prefix="bench_terrain_") as work:
        speeds = {t: _speed_run(t, args, Path(work)) for t in terrains}
    flat = speeds["flat"]
    lines = ["| terrain | network | samples/s | / flat | collection s/iteration | update s/iteration | update / "
             "flat's |", "|---|---|---|---|---|---|---|"]
    for terrain, s in speeds.items():
        network = "MLP" if terrain == "flat" else "heightmap conv + MLP"
        lines.append(f"| {terrain} | {network} | {s['samples_per_s']:.0f} "
                     f"| {s['samples_per_s'] / flat['samples_per_s']:.2f} | {s['time_collect_s']:.3f} "
                     f"| {s['time_update_s']:.3f} "
                     f"| {s['time_update_s'] / flat['time_update_s']:.2f} |")
    header = [f"Measured by `scripts/bench_terrain.py speed` on {args.card}: skill={args.skill} task=traverse, "
              f"{args.num_envs} envs, medians of iterations {args.warmup + 1}-{args.iterations}, one run at a time.",
              ""]
    _write(header + lines, args.out)
    return 0


def _run(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    r = sub.add_parser("report", help="evaluate the runs against the flat-ground run")
    r.add_argument("--root", required=True)
    r.add_argument("--flat", required=True, help="name of the flat-ground run under --root")
    r.add_argument("--out", default=None, help="markdown file to write (default: print only)")
    r.add_argument("--device", default="cpu")
    r.add_argument("--eval-episodes", type=int, default=16)
    r.add_argument("--card", default="this machine's CPU")
    r.add_argument("--videos", default=None, help="folder for one MP4 per run (replay.py, terrain drawn)")
    s = sub.add_parser("speed", help="training samples/s, flat network vs heightmap network")
    s.add_argument("--device", default="cpu")
    s.add_argument("--num-envs", type=int, default=4096)
    s.add_argument("--iterations", type=int, default=30)
    s.add_argument("--warmup", type=int, default=5)
    s.add_argument("--skill", default="run")
    s.add_argument("--terrains", nargs="+", default=["gaps", "stairs"])
    s.add_argument("--card", default="this machine's CPU")
    s.add_argument("--out", default=None)
    s.add_argument("overrides", nargs="*", help="overrides for every run, e.g. terrain.cell=0.1")
    args = parser.parse_args(argv)
    return cmd_report(args) if args.command == "report" else cmd_speed(args)


def main(argv: list[str] | None = None) -> int:
    return run_program(_run, argv)
