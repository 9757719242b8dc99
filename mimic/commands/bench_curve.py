"""Same seed, same curve: train a few iterations at a fixed seed and write every per-iteration number that does
not depend on the clock; compare two such curves to tell whether a change kept training bit for bit.

    python scripts/bench_curve.py --out /tmp/curve_before.csv                      # humanoid walk, CPU defaults
    python scripts/bench_curve.py --out /tmp/curve_after.csv --compare /tmp/curve_before.csv
    python scripts/bench_curve.py --iterations 20 --out a.csv -- skill=backflip env.num_envs=64

Run both on the same machine (different CPUs round differently): a refactor that claims to change no behaviour
must print IDENTICAL; otherwise it prints the first iteration and metric that differ and by how much.
"""

from __future__ import annotations

import argparse
import csv
import functools
import math
import tempfile
from pathlib import Path

from mimic.algos.logger import METRICS_FILE, read_metrics
from mimic.algos.trainer import TIME_METRICS, Trainer
from mimic.cli import run_program
from mimic.config import compose_config


def train_curve(iterations: int, seed: int, overrides: list[str]) -> list[dict[str, float]]:
    """The metrics rows of ``iterations`` training iterations (evaluation every 5) at ``seed``, without the
    clock's columns."""
    run_dir = Path(tempfile.mkdtemp(prefix="bench_curve_"))
    cfg = compose_config(f"seed={seed}", f"train.max_iterations={iterations}", "train.eval_every=5",
                         "train.log_every=0", "train.checkpoint_every=0", "train.checkpoint_every_s=0",
                         f"run_dir={run_dir}", *overrides)
    from mimic.envs.factory import make_env

    trainer = Trainer(cfg, functools.partial(make_env, cfg), progress=False)
    try:
        trainer.run()
    finally:
        trainer.close()
    return [{k: v for k, v in row.items() if k not in TIME_METRICS} for row in read_metrics(run_dir / METRICS_FILE)]


def first_difference(a: list[dict], b: list[dict]) -> str | None:
    """Where two curves first differ (row count, a column, a value), or None when they are identical."""
    if len(a) != len(b):
        return f"{len(a)} rows against {len(b)}"
    for i, (ra, rb) in enumerate(zip(a, b)):
        if set(ra) != set(rb):
            return f"row {i + 1}: columns {sorted(set(ra) ^ set(rb))} are in one curve only"
        for key in ra:
            x, y = ra[key], rb[key]
            if not (x == y or (math.isnan(x) and math.isnan(y))):
                return f"iteration {int(ra.get('iteration', i + 1))}: {key} {x!r} against {y!r} (diff {x - y:.3g})"
    return None


def write_curve(path: Path, rows: list[dict]) -> None:
    fields = sorted({k for row in rows for k in row})
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=fields)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: repr(v) for k, v in row.items()})


def read_curve(path: Path) -> list[dict]:
    return read_metrics(path)


def _run(argv: list[str]) -> int:
    argv = list(argv)
    overrides = argv[argv.index("--") + 1:] if "--" in argv else []
    argv = argv[: argv.index("--")] if "--" in argv else argv
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--iterations", type=int, default=15)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, required=True, help="CSV of the curve")
    parser.add_argument("--compare", type=Path, default=None, help="an earlier curve's CSV to compare with")
    args = parser.parse_args(argv)
    rows = train_curve(args.iterations, args.seed, overrides)
    write_curve(args.out, rows)
    print(f"wrote {len(rows)} iterations to {args.out}")
    if args.compare is None:
        return 0
    diff = first_difference(read_curve(args.compare), read_curve(args.out))
    print("IDENTICAL" if diff is None else f"DIFFERENT: {diff}")
    return 0 if diff is None else 1


def main(argv: list[str] | None = None) -> int:
    return run_program(_run, argv)
