"""Atomic, checksummed, finite checkpoints of a training run; newest-valid loading; the RNG snapshot they carry.

Layout: ``<run_dir>/checkpoints/ckpt_<iteration:08d>.pt``. A checkpoint is written to a temporary file in the same
directory, fsynced and renamed over its final name (``os.replace`` is atomic on POSIX), so a crash mid-write never
leaves a truncated ``ckpt_*.pt``. Contents are tensors and plain Python values only, so they load with
``torch.load(weights_only=True)`` (which ignores the trailer below).

Each file is ``torch.save``'s bytes followed by a 48-byte trailer: ``MIMICSHA``, the SHA-256 of those bytes and
their length. Loading verifies it, so a file damaged after it was written (overwritten bytes, a bad copy, a
truncation) is refused with a :class:`CheckpointError` naming it, and :func:`load_latest` falls back to the
previous checkpoint. Non-finite parameters, optimiser state or normaliser statistics are refused on save
(:class:`NonFiniteCheckpoint`, nothing is written) and on load. A save reads its file back and verifies it before
older checkpoints are pruned, and pruning never deletes the checkpoint just written, so the newest verified
checkpoint always survives. Files written before checksums (format 1) still load, with a warning.
"""

from __future__ import annotations

import hashlib
import io
import math
import os
import random
import re
import struct
import tempfile
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import torch

from mimic.errors import NonFiniteError, UserError

CHECKPOINT_DIR = "checkpoints"
FORMAT_VERSION = 2  # 2: checksum trailer; 1: none
_NAME = re.compile(r"^ckpt_(\d+)\.pt$")
REQUIRED_KEYS = ("format_version", "iteration", "samples", "actor", "critic", "optimizer", "rng", "config")
# Sections whose floating-point values must all be finite: the networks (the observation normaliser's statistics
# are buffers of the actor and the critic) and the optimiser state.
FINITE_SECTIONS = ("actor", "critic", "optimizer")
_MAGIC = b"MIMICSHA"
_TRAILER = struct.Struct("<8s32sQ")  # magic, sha256 of the payload, payload length


class CheckpointError(UserError, RuntimeError):
    """No usable checkpoint where one was asked for (missing, damaged, incomplete or non-finite)."""


class NonFiniteCheckpoint(CheckpointError, NonFiniteError):
    """A checkpoint (to save or loaded) holds NaN or infinite parameters, optimiser state or statistics."""


def checkpoint_dir(run_dir: str | os.PathLike) -> Path:
    return Path(run_dir) / CHECKPOINT_DIR


def checkpoint_path(run_dir: str | os.PathLike, iteration: int) -> Path:
    return checkpoint_dir(run_dir) / f"ckpt_{iteration:08d}.pt"


def checkpoint_iteration(path: str | os.PathLike) -> int | None:
    m = _NAME.match(Path(path).name)
    return int(m.group(1)) if m else None


def list_checkpoints(run_dir: str | os.PathLike) -> list[Path]:
    """Checkpoints of a run, oldest first (by iteration number in the name)."""
    folder = checkpoint_dir(run_dir)
    if not folder.is_dir():
        return []
    found = [(int(m.group(1)), p) for p in folder.iterdir() if (m := _NAME.match(p.name))]
    return [p for _, p in sorted(found)]


def nonfinite_entries(state: dict, sections=FINITE_SECTIONS) -> list[str]:
    """Names (``actor.module.0.weight``) of the floating-point tensors and floats in ``state``'s ``sections``
    that hold NaN or infinity."""
    bad: list[str] = []

    def walk(obj, name):
        if isinstance(obj, torch.Tensor):
            if (obj.is_floating_point() or obj.is_complex()) and not bool(torch.isfinite(obj).all()):
                bad.append(name)
        elif isinstance(obj, float):
            if not math.isfinite(obj):
                bad.append(name)
        elif isinstance(obj, dict):
            for key, value in obj.items():
                walk(value, f"{name}.{key}")
        elif isinstance(obj, (list, tuple)):
            for i, value in enumerate(obj):
                walk(value, f"{name}[{i}]")

    for section in sections:
        if isinstance(state, dict) and section in state:
            walk(state[section], section)
    return bad


def _describe(names: list[str], limit: int = 4) -> str:
    return ", ".join(names[:limit]) + (f" and {len(names) - limit} more" if len(names) > limit else "")


def checkpoint_bytes(state: dict) -> bytes:
    """``torch.save(state)`` followed by the checksum trailer (what a checkpoint file holds)."""
    buf = io.BytesIO()
    torch.save(state, buf)
    payload = buf.getvalue()
    return payload + _TRAILER.pack(_MAGIC, hashlib.sha256(payload).digest(), len(payload))


def _split_verified(data: bytes, path: Path) -> bytes | None:
    """The payload of a checkpoint file's bytes, verified against its trailer; None if it has no trailer."""
    if len(data) < _TRAILER.size or data[-_TRAILER.size:][:len(_MAGIC)] != _MAGIC:
        return None
    magic, digest, length = _TRAILER.unpack(data[-_TRAILER.size:])
    payload = data[:-_TRAILER.size]
    if length != len(payload):
        raise CheckpointError(f"checkpoint {path} is damaged: it holds {len(payload)} bytes before its checksum, "
                              f"written with {length} (truncated or spliced)")
    if hashlib.sha256(payload).digest() != digest:
        raise CheckpointError(f"checkpoint {path} is damaged: its contents do not match the checksum written with "
                              "them (changed on disk or in a copy)")
    return payload


def verify_file(path: str | os.PathLike) -> None:
    """Check a checkpoint file's checksum without unpickling it; raise :class:`CheckpointError` if it fails."""
    path = Path(path)
    if _split_verified(path.read_bytes(), path) is None:
        raise CheckpointError(f"checkpoint {path} has no checksum trailer (truncated, or not written by mimic)")


def _fsync_dir(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:  # directories cannot be opened on some platforms
        return
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def atomic_write_bytes(data: bytes, path: str | os.PathLike) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    _fsync_dir(path.parent)
    return path


def atomic_torch_save(obj: Any, path: str | os.PathLike) -> Path:
    """``obj`` as a checksummed checkpoint file at ``path``, written atomically."""
    return atomic_write_bytes(checkpoint_bytes(obj), path)


def slim_checkpoint_bytes(state: dict) -> bytes:
    """A checkpoint with what replay, export and the composite policy need (actor, critic, config, counters),
    floating weights as float16, checksummed like any checkpoint; the optimizer state is dropped, so it replays
    but does not resume. What the repository's shipped policies and the GPU's trip back hold."""

    def half(weights: dict) -> dict:
        return {k: (v.half() if v.dtype == torch.float32 and v.dim() >= 2 else v) for k, v in weights.items()}

    slim = {k: state[k] for k in ("format_version", "iteration", "samples", "rng", "config") if k in state}
    slim.update(actor=half(state["actor"]), critic=half(state.get("critic", {})), optimizer={})
    return checkpoint_bytes(slim)


def save_checkpoint(run_dir: str | os.PathLike, state: dict, keep: int | None = None) -> Path:
    """Write ``state`` (must hold ``iteration``) as the run's checkpoint of that iteration; keep the newest ``keep``.

    Refuses (:class:`NonFiniteCheckpoint`, nothing written) a state with non-finite parameters, optimiser state
    or normaliser statistics. The file is read back and verified before older checkpoints are pruned; the one
    just written is never pruned."""
    bad = nonfinite_entries(state)
    if bad:
        raise NonFiniteCheckpoint(f"refusing to save a checkpoint of iteration {state.get('iteration')}: non-finite "
                                  f"values in {_describe(bad)}")
    state = {"format_version": FORMAT_VERSION, **state}
    path = atomic_torch_save(state, checkpoint_path(run_dir, int(state["iteration"])))
    verify_file(path)
    if keep is not None and keep > 0:
        for old in list_checkpoints(run_dir)[:-keep]:
            if old != path:
                old.unlink(missing_ok=True)
    return path


def load_checkpoint(path: str | os.PathLike, map_location=None) -> dict:
    """Load one checkpoint file; raise ``CheckpointError`` naming it if it is unreadable, damaged (checksum),
    incomplete, or holds non-finite parameters, optimiser state or normaliser statistics."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise CheckpointError(f"checkpoint {path} is unreadable ({type(exc).__name__}: {exc})") from exc
    payload = _split_verified(data, path)
    try:
        state = torch.load(io.BytesIO(data if payload is None else payload), map_location=map_location,
                           weights_only=True)
    except Exception as exc:  # truncated zip, bad pickle, wrong file: all mean "not a usable checkpoint"
        raise CheckpointError(f"checkpoint {path} is unreadable ({type(exc).__name__}: {exc})") from exc
    missing = [k for k in REQUIRED_KEYS if not isinstance(state, dict) or k not in state]
    if missing:
        raise CheckpointError(f"checkpoint {path} is incomplete: missing {missing}")
    if payload is None:
        if int(state["format_version"]) >= 2:
            raise CheckpointError(f"checkpoint {path} has lost its checksum trailer (truncated?)")
        warnings.warn(f"checkpoint {path} has no checksum (written before format 2): it cannot be verified",
                      RuntimeWarning, stacklevel=2)
    bad = nonfinite_entries(state)
    if bad:
        raise NonFiniteCheckpoint(f"checkpoint {path} holds non-finite values in {_describe(bad)}")
    return state


def load_latest(run_dir: str | os.PathLike, map_location=None, skipped: list | None = None) -> tuple[Path, dict]:
    """Newest valid checkpoint of a run. Unusable ones are skipped with a warning naming them (and appended to
    ``skipped`` when a list is given)."""
    candidates = list_checkpoints(run_dir)
    if not candidates:
        raise CheckpointError(f"no checkpoint found in {checkpoint_dir(run_dir)}")
    for path in reversed(candidates):
        try:
            return path, load_checkpoint(path, map_location)
        except CheckpointError as exc:
            if skipped is not None:
                skipped.append(path)
            warnings.warn(f"{exc}; falling back to the previous checkpoint", RuntimeWarning, stacklevel=2)
    raise CheckpointError(
        f"none of the {len(candidates)} checkpoints in {checkpoint_dir(run_dir)} is valid: "
        + ", ".join(p.name for p in candidates)
    )


def resolve_resume(target: str | os.PathLike, map_location=None, skipped: list | None = None
                   ) -> tuple[Path, Path, dict]:
    """``resume=`` target (a run directory, its ``checkpoints/`` folder, or one checkpoint file) ->
    (checkpoint path, run directory, state). ``skipped`` collects the newer checkpoints that could not be used."""
    target = Path(target)
    if target.is_file():
        return target, target.parent.parent, load_checkpoint(target, map_location)
    if target.is_dir():
        run_dir = target.parent if target.name == CHECKPOINT_DIR else target
        path, state = load_latest(run_dir, map_location, skipped=skipped)
        return path, run_dir, state
    raise CheckpointError(f"resume target {target} is neither a checkpoint file nor a run directory")


def set_aside_newer(run_dir: str | os.PathLike, iteration: int, rejected: list | tuple = ()) -> list[Path]:
    """Rename the run's checkpoints newer than ``iteration`` (the one a resume starts from) out of the
    ``ckpt_*.pt`` pattern: ``.rejected`` for those that failed to load, ``.superseded`` for the others (a resume
    from an older file). The run's future is then written anew and nothing older than it looks newest."""
    rejected = {Path(p).name for p in rejected}
    moved = []
    for path in list_checkpoints(run_dir):
        if checkpoint_iteration(path) > iteration:
            target = path.with_name(path.name + (".rejected" if path.name in rejected else ".superseded"))
            os.replace(path, target)
            moved.append(target)
    return moved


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
