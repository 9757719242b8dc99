"""Learning curves of one run or of a sweep (e.g. the RSI / ET ablation) as a PNG.

    python scripts/plot.py outputs/2026-01-01/12-00-00                 # one run
    python scripts/plot.py multirun/2026-01-01/12-00-00 --x wall       # a sweep: one line per job
    python scripts/plot.py RUN_OR_SWEEP --out curves.png

Panels: evaluation NR, mean episode length (of the episodes that ended in each iteration), mean reward per step.
Job labels come from Hydra's ``.hydra/overrides.yaml`` of each job (else the directory name).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from mimic.algos.logger import METRICS_FILE, read_metrics  # noqa: E402

PANELS = (("eval_nr", "eval NR"), ("episode_length_mean", "episode length [steps]"),
          ("reward_mean", "reward / step"))
X_AXES = {"samples": ("samples", "samples"), "wall": ("wall_s", "training time [s]")}


def find_runs(path: Path) -> list[Path]:
    """The run itself, or every job directory below a sweep directory, sorted."""
    if (path / METRICS_FILE).exists():
        return [path]
    runs = sorted(p.parent for p in path.rglob(METRICS_FILE))
    if not runs:
        raise SystemExit(f"no {METRICS_FILE} in {path} or below")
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


def plot(path: Path, x: str = "samples", out: Path | None = None) -> Path:
    runs = find_runs(path)
    x_key, x_label = X_AXES[x]
    fig, axes = plt.subplots(1, len(PANELS), figsize=(5 * len(PANELS), 4), squeeze=False)
    labels = [run_label(run, path) for run in runs]
    # Overrides shared by every job (budgets, sizes) say nothing about the comparison: keep what differs.
    common = set.intersection(*(set(lab.split()) for lab in labels)) if len(labels) > 1 else set()
    labels = [" ".join(w for w in lab.split() if w not in common) or lab for lab in labels]
    for i, (run, label) in enumerate(zip(runs, labels)):
        rows = read_metrics(run / METRICS_FILE)
        for ax, (y_key, _) in zip(axes[0], PANELS):
            xs, ys = _series(rows, x_key, y_key)
            # One colour per job in every panel, also when a job has no points in some panel.
            ax.plot(xs, ys, label=label, color=f"C{i % 10}", marker="." if y_key == "eval_nr" else None)
    for ax, (_, title) in zip(axes[0], PANELS):
        ax.set_xlabel(x_label)
        ax.set_title(title)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylim(0.0, 1.05)
    axes[0][0].legend(fontsize=8)
    fig.suptitle(str(path))
    fig.tight_layout()
    out = out or path / f"curves_{x}.png"
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("path", type=Path, help="a run directory or a sweep directory")
    parser.add_argument("--x", choices=sorted(X_AXES), default="samples")
    parser.add_argument("--out", type=Path, default=None, help="PNG path (default: <path>/curves_<x>.png)")
    args = parser.parse_args(argv)
    print(plot(args.path, args.x, args.out))


if __name__ == "__main__":
    main()
