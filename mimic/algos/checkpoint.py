"""Atomic checkpoints of a training run, newest-valid loading and the RNG snapshot they carry.

Layout: ``<run_dir>/checkpoints/ckpt_<iteration:08d>.pt``. A checkpoint is written to a temporary file in the same
directory, fsynced and renamed over its final name (``os.replace`` is atomic on POSIX), so a crash mid-write never
leaves a truncated ``ckpt_*.pt``. Contents are tensors and plain Python values only, so they load with
``torch.load(weights_only=True)``.
"""

from __future__ import annotations

import os
import random
import re
import tempfile
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import torch

CHECKPOINT_DIR = "checkpoints"
FORMAT_VERSION = 1
_NAME = re.compile(r"^ckpt_(\d+)\.pt$")
REQUIRED_KEYS = ("format_version", "iteration", "samples", "actor", "critic", "optimizer", "rng", "config")


class CheckpointError(RuntimeError):
    """No usable checkpoint where one was asked for."""


def checkpoint_dir(run_dir: str | os.PathLike) -> Path:
    return Path(run_dir) / CHECKPOINT_DIR


def checkpoint_path(run_dir: str | os.PathLike, iteration: int) -> Path:
    return checkpoint_dir(run_dir) / f"ckpt_{iteration:08d}.pt"


def list_checkpoints(run_dir: str | os.PathLike) -> list[Path]:
    """Checkpoints of a run, oldest first (by iteration number in the name)."""
    folder = checkpoint_dir(run_dir)
    if not folder.is_dir():
        return []
    found = [(int(m.group(1)), p) for p in folder.iterdir() if (m := _NAME.match(p.name))]
    return [p for _, p in sorted(found)]


def _fsync_dir(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:  # directories cannot be opened on some platforms
        return
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def atomic_torch_save(obj: Any, path: str | os.PathLike) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            torch.save(obj, f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    _fsync_dir(path.parent)
    return path


def save_checkpoint(run_dir: str | os.PathLike, state: dict, keep: int | None = None) -> Path:
    """Write ``state`` (must hold ``iteration``) as the run's checkpoint of that iteration; keep the newest ``keep``."""
    state = {"format_version": FORMAT_VERSION, **state}
    path = atomic_torch_save(state, checkpoint_path(run_dir, int(state["iteration"])))
    if keep is not None and keep > 0:
        for old in list_checkpoints(run_dir)[:-keep]:
            old.unlink(missing_ok=True)
    return path


def load_checkpoint(path: str | os.PathLike, map_location=None) -> dict:
    """Load one checkpoint file; raise ``CheckpointError`` naming it if it is unreadable or incomplete."""
    path = Path(path)
    try:
        state = torch.load(path, map_location=map_location, weights_only=True)
    except Exception as exc:  # truncated zip, bad pickle, wrong file: all mean "not a usable checkpoint"
        raise CheckpointError(f"checkpoint {path} is unreadable ({type(exc).__name__}: {exc})") from exc
    missing = [k for k in REQUIRED_KEYS if not isinstance(state, dict) or k not in state]
    if missing:
        raise CheckpointError(f"checkpoint {path} is incomplete: missing {missing}")
    return state


def load_latest(run_dir: str | os.PathLike, map_location=None) -> tuple[Path, dict]:
    """Newest valid checkpoint of a run. Unreadable ones are skipped with a warning naming them."""
    candidates = list_checkpoints(run_dir)
    if not candidates:
        raise CheckpointError(f"no checkpoint found in {checkpoint_dir(run_dir)}")
    for path in reversed(candidates):
        try:
            return path, load_checkpoint(path, map_location)
        except CheckpointError as exc:
            warnings.warn(f"{exc}; falling back to the previous checkpoint", RuntimeWarning, stacklevel=2)
    raise CheckpointError(
        f"none of the {len(candidates)} checkpoints in {checkpoint_dir(run_dir)} is valid: "
        + ", ".join(p.name for p in candidates)
    )


def resolve_resume(target: str | os.PathLike, map_location=None) -> tuple[Path, Path, dict]:
    """``resume=`` target (a run directory, its ``checkpoints/`` folder, or one checkpoint file) ->
    (checkpoint path, run directory, state)."""
    target = Path(target)
    if target.is_file():
        return target, target.parent.parent, load_checkpoint(target, map_location)
    if target.is_dir():
        run_dir = target.parent if target.name == CHECKPOINT_DIR else target
        path, state = load_latest(run_dir, map_location)
        return path, run_dir, state
    raise CheckpointError(f"resume target {target} is neither a checkpoint file nor a run directory")


def capture_rng() -> dict:
    """Global RNG states (torch CPU and CUDA, numpy, python) as tensors / plain values."""
    np_state = np.random.get_state()
    state = {
        "torch": torch.get_rng_state(),
        "numpy": {
            "key": torch.from_numpy(np_state[1].astype(np.int64)),
            "pos": int(np_state[2]),
            "has_gauss": int(np_state[3]),
            "cached_gaussian": float(np_state[4]),
        },
        "python": random.getstate(),
    }
    if torch.cuda.is_available() and torch.cuda.is_initialized():
        state["cuda"] = torch.cuda.get_rng_state_all()
    return state


def restore_rng(state: dict) -> None:
    torch.set_rng_state(state["torch"].cpu())
    np_state = state["numpy"]
    np.random.set_state(
        ("MT19937", np_state["key"].numpy().astype(np.uint32), np_state["pos"], np_state["has_gauss"],
         np_state["cached_gaussian"])
    )
    version, internal, gauss = state["python"]
    random.setstate((version, tuple(internal), gauss))
    if "cuda" in state and torch.cuda.is_available():
        torch.cuda.set_rng_state_all([s.cpu() for s in state["cuda"]])
