"""Learning curves of runs as a PNG: one run, a sweep (e.g. the RSI / ET ablation) or any set of runs, one line each.

    python scripts/plot.py outputs/2026-01-01/12-00-00                 # one run
    python scripts/plot.py multirun/2026-01-01/12-00-00 --x wall       # a sweep: one line per job
    python scripts/plot.py runs/h100 --out ablation.png                # runs as bench_skills.py unpacks them
    python scripts/plot.py runs/h100/walk runs/h100/walk_release runs/cpu/walk --out walk.png   # chosen runs

Each path is a run (a folder with metrics.csv) or a folder with runs below it. Panels: evaluation NR and
evaluation episode length (deterministic, from the clip start), mean episode length of the training episodes that
ended in each iteration, mean reward per step. Labels come from Hydra's ``.hydra/overrides.yaml`` of each run
(else its folder, relative to the folder the paths share).
"""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path

from matplotlib.figure import Figure

from mimic.algos.logger import METRICS_FILE, read_metrics
from mimic.cli import run_program

PANELS = (("eval_nr", "eval NR"), ("eval_episode_length", "eval episode length [steps]"),
          ("episode_length_mean", "training episode length [steps]"), ("reward_mean", "reward / step"))
X_AXES = {"samples": ("samples", "samples"), "wall": ("wall_s", "training time [s]")}
LINE_STYLES = ("-", "--", ":", "-.")  # beyond the palette's 10 colours, runs differ by line style too


def find_runs(path: Path) -> list[Path]:
    """The run itself, or every job directory below a sweep directory, sorted."""
    if (path / METRICS_FILE).exists():
        return [path]
    runs = sorted(p.parent for p in path.rglob(METRICS_FILE))
    if not runs:
        raise SystemExit(f"no {METRICS_FILE} in {path} or below")
    return runs


def find_all_runs(paths: list[Path]) -> list[Path]:
    """The runs of every path, each once, in the paths' order."""
    runs: list[Path] = []
    for path in paths:
        runs.extend(run for run in find_runs(path) if run.resolve() not in {r.resolve() for r in runs})
    return runs


def run_label(run: Path, root: Path) -> str:
    overrides = run / ".hydra" / "overrides.yaml"
    if overrides.exists():
        from omegaconf import OmegaConf

        items = [str(o) for o in OmegaConf.load(overrides) if not str(o).startswith(("hydra.", "run_dir="))]
        if items:
            return " ".join(items)
    return str(run.relative_to(root)) if run != root else run.name


def _series(rows, x_key, y_key):
    pts = [(r[x_key], r[y_key]) for r in rows if y_key in r and not math.isnan(r.get(y_key, math.nan))]
    return [p[0] for p in pts], [p[1] for p in pts]


def _labels(runs: list[Path], root: Path) -> list[str]:
    labels = [run_label(run, root) for run in runs]
    # Overrides shared by every job (budgets, sizes) say nothing about the comparison: keep what differs.
    common = set.intersection(*(set(lab.split()) for lab in labels)) if len(labels) > 1 else set()
    return [" ".join(w for w in lab.split() if w not in common) or lab for lab in labels]


def plot(paths: Path | list[Path], x: str = "samples", out: Path | None = None) -> Path:
    """Draw the runs of ``paths`` (a run or a folder of runs, or several) into ``out`` (default: the first path's
    ``curves_<x>.png``)."""
    paths = [Path(paths)] if isinstance(paths, (str, os.PathLike)) else [Path(p) for p in paths]
    runs = [run.resolve() for run in find_all_runs(paths)]
    x_key, x_label = X_AXES[x]
    # A Figure of its own, not pyplot's: no GUI backend is chosen and no global figure is left open.
    fig = Figure(figsize=(5 * len(PANELS), 4))
    axes = fig.subplots(1, len(PANELS), squeeze=False)
    for i, (run, label) in enumerate(zip(runs, _labels(runs, Path(os.path.commonpath(runs))))):
        rows = read_metrics(run / METRICS_FILE)
        style = {"color": f"C{i % 10}", "linestyle": LINE_STYLES[(i // 10) % len(LINE_STYLES)]}
        for ax, (y_key, _) in zip(axes[0], PANELS):
            xs, ys = _series(rows, x_key, y_key)
            # One colour per run in every panel, also when a run has no points in some panel.
            ax.plot(xs, ys, label=label, marker="." if y_key.startswith("eval_") else None, **style)
    for ax, (_, title) in zip(axes[0], PANELS):
        ax.set_xlabel(x_label)
        ax.set_title(title)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylim(0.0, 1.05)
    axes[0][0].legend(fontsize=8)
    fig.suptitle(" ".join(str(p) for p in paths))
    fig.tight_layout()
    out = Path(out or paths[0] / f"curves_{x}.png")
    try:
        fig.savefig(out, dpi=120)
    except OSError as exc:
        raise SystemExit(f"cannot write {out} ({exc.strerror or exc}); pass --out") from None
    return out


def _run(argv: list[str]) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("paths", type=Path, nargs="+", help="runs, or folders with runs below them")
    parser.add_argument("--x", choices=sorted(X_AXES), default="samples")
    parser.add_argument("--out", type=Path, default=None, help="PNG path (default: <first path>/curves_<x>.png)")
    args = parser.parse_args(argv)
    print(plot(args.paths, args.x, args.out))


def main(argv: list[str] | None = None) -> int:
    return run_program(_run, argv)
