"""Run logging: ``metrics.csv`` (one row per iteration) and TensorBoard scalars.

The CSV header grows when a new metric appears (e.g. the first evaluation); the file is then rewritten with the
wider header, earlier rows leaving the new columns empty. On resume, rows after the checkpoint's iteration (the
part of an interrupted run that the checkpoint does not contain) are dropped, and TensorBoard events after the
checkpoint's sample count are purged, so the logs read as one uninterrupted run.
"""

from __future__ import annotations

import csv
import math
import os
import warnings
from pathlib import Path

METRICS_FILE = "metrics.csv"
TB_DIR = "tb"


def read_metrics(path: str | os.PathLike) -> list[dict[str, float]]:
    """Rows of a metrics.csv as floats (empty cells -> NaN)."""
    with open(path, newline="") as f:
        return [{k: (float(v) if v not in ("", None) else math.nan) for k, v in row.items()}
                for row in csv.DictReader(f)]


class RunLogger:
    def __init__(self, run_dir: str | os.PathLike, resume_iteration: int | None = None,
                 resume_samples: int | None = None, tensorboard: bool = True):
        self.run_dir = Path(run_dir)
        self.run_dir.mkdir(parents=True, exist_ok=True)
        self.csv_path = self.run_dir / METRICS_FILE
        self.fields: list[str] = []
        if self.csv_path.exists() and resume_iteration is not None:
            with open(self.csv_path, newline="") as f:
                reader = csv.DictReader(f)
                self.fields = list(reader.fieldnames or [])
                rows = [r for r in reader if r.get("iteration") and int(float(r["iteration"])) <= resume_iteration]
            self._rewrite(rows)
        elif self.csv_path.exists():
            self.csv_path.unlink()
        self.writer = None
        if tensorboard:
            try:
                from torch.utils.tensorboard import SummaryWriter
            except ImportError as exc:  # the CSV is the record; TensorBoard is a convenience
                warnings.warn(f"TensorBoard logging disabled ({exc})", RuntimeWarning, stacklevel=2)
            else:
                purge = None if resume_samples is None else int(resume_samples) + 1
                self.writer = SummaryWriter(str(self.run_dir / TB_DIR), purge_step=purge)

    def _rewrite(self, rows: list[dict]) -> None:
        tmp = self.csv_path.with_suffix(".csv.tmp")
        with open(tmp, "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=self.fields, restval="")
            writer.writeheader()
            writer.writerows(rows)
        os.replace(tmp, self.csv_path)

    def _read_rows(self) -> list[dict]:
        if not self.csv_path.exists():
            return []
        with open(self.csv_path, newline="") as f:
            return list(csv.DictReader(f))

    def log(self, metrics: dict[str, float], step: int) -> None:
        """Append one row (``metrics`` should hold ``iteration``); ``step`` is TensorBoard's x (samples)."""
        row = {k: v for k, v in metrics.items() if v is not None}
        new = [k for k in row if k not in self.fields]
        if new:  # rare (first evaluation, say): rewrite the file with the wider header
            rows = self._read_rows() + [row]
            self.fields.extend(new)
            self._rewrite(rows)
        else:
            with open(self.csv_path, "a", newline="") as f:
                csv.DictWriter(f, fieldnames=self.fields, restval="").writerow(row)
        self._write_scalars(row, step)

    def amend(self, iteration: int, metrics: dict[str, float], step: int) -> None:
        """Add ``metrics`` to the row of ``iteration`` (a result that arrived after that row was written)."""
        rows = self._read_rows()
        target = [r for r in rows if r.get("iteration") and int(float(r["iteration"])) == int(iteration)]
        if not target:
            raise ValueError(f"amend: no row of iteration {iteration} in {self.csv_path}")
        row = {k: v for k, v in metrics.items() if v is not None}
        target[-1].update(row)
        self.fields.extend(k for k in row if k not in self.fields)
        self._rewrite(rows)
        self._write_scalars(row, step)

    def _write_scalars(self, row: dict, step: int) -> None:
        if self.writer is not None:
            for key, value in row.items():
                if key != "iteration":
                    self.writer.add_scalar(_tb_tag(key), float(value), global_step=step)

    def close(self) -> None:
        if self.writer is not None:
            self.writer.flush()
            self.writer.close()
            self.writer = None


def _tb_tag(key: str) -> str:
    if key.startswith("eval_"):
        return f"eval/{key[5:]}"
    if key == "kl" or key.startswith(("loss_", "kl_", "clip_", "explained_", "grad_", "entropy", "action_std",
                                      "actor_lr")):
        return f"ppo/{key}"
    return f"train/{key}"
