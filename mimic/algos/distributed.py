"""Data-parallel plumbing of the PPO learner (``torchrun --nproc_per_node=K``), on plain ``torch.distributed``.

Every rank simulates its own envs and keeps a full copy of the networks and the optimizer. What makes the copies
stay identical, bit for bit, without ever sending weights after the start:

- the parameters and buffers are broadcast from rank 0 once, after they are built (or loaded);
- the gradients are averaged after every backward (one flat all-reduce), before clipping, so every rank clips and
  steps with the same gradient;
- the observation normaliser merges the float64 sufficient statistics (count, sum, sum of squares) of all ranks'
  batches, so its statistics are those of one normaliser that saw every rank's samples;
- the advantages of a minibatch are standardised with the mean / std of the union of the ranks' minibatches;
- the KL that steers the adaptive actor lr is averaged before it is used, so every rank takes the same lr decision.

``SingleProcess`` is what a run without torchrun gets: every collective is the identity, so the single-process
code path computes exactly what a run without this module would.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence
from datetime import timedelta

import torch
import torch.distributed as dist

from mimic.algos.normalizer import RunningNormalizer

# torchrl's _standardize floors the std at float32 resolution; the distributed version keeps that floor.
_ADVANTAGE_STD_FLOOR = torch.finfo(torch.float32).resolution


class SingleProcess:
    """One process, world size 1: all collectives return their input."""

    rank = 0
    local_rank = 0
    world_size = 1

    def __init__(self, device: str | torch.device = "cpu"):
        self.device = str(device)

    @property
    def enabled(self) -> bool:
        """True when there are other ranks to talk to."""
        return self.world_size > 1

    @property
    def is_main(self) -> bool:
        """Rank 0: the one that logs, evaluates and writes checkpoints."""
        return self.rank == 0

    def all_reduce(self, tensor: torch.Tensor, op: str = "sum") -> torch.Tensor:
        """``op`` in {"sum", "mean", "max"} over ranks; returns a new tensor on ``tensor``'s device."""
        return tensor.clone()

    def broadcast_(self, tensors: Iterable[torch.Tensor]) -> None:
        """Overwrite ``tensors`` in place with rank 0's values."""

    def broadcast_object(self, obj):
        """Rank 0's ``obj`` (picklable) on every rank."""
        return obj

    def average_gradients_(self, params: Iterable[torch.nn.Parameter]) -> None:
        """Replace every ``p.grad`` by its mean over ranks."""

    def barrier(self) -> None:
        pass

    def close(self) -> None:
        pass

    def __repr__(self) -> str:
        return f"{type(self).__name__}(rank={self.rank}, world_size={self.world_size}, device={self.device})"


_OPS = {"sum": dist.ReduceOp.SUM, "mean": dist.ReduceOp.SUM, "max": dist.ReduceOp.MAX}


class TorchDistributed(SingleProcess):
    """An initialised default process group. Collectives run on ``comm_device`` (the rank's GPU for NCCL, the
    CPU for gloo); inputs are moved there and results moved back."""

    def __init__(self, device: str | torch.device, rank: int, local_rank: int, world_size: int):
        super().__init__(device)
        self.rank, self.local_rank, self.world_size = int(rank), int(local_rank), int(world_size)
        self.comm_device = torch.device(self.device) if dist.get_backend() == "nccl" else torch.device("cpu")

    def all_reduce(self, tensor: torch.Tensor, op: str = "sum") -> torch.Tensor:
        buf = tensor.detach().to(self.comm_device, copy=True)
        dist.all_reduce(buf, op=_OPS[op])
        if op == "mean":
            buf /= self.world_size
        return buf.to(tensor.device)

    @torch.no_grad()
    def broadcast_(self, tensors: Iterable[torch.Tensor]) -> None:
        # One broadcast per dtype: the normaliser holds float64 buffers next to float32 weights.
        by_dtype: dict[torch.dtype, list[torch.Tensor]] = {}
        for t in tensors:
            by_dtype.setdefault(t.dtype, []).append(t)
        for group in by_dtype.values():
            flat = torch.cat([t.detach().reshape(-1).to(self.comm_device) for t in group])
            dist.broadcast(flat, src=0)
            for t, chunk in zip(group, flat.split([t.numel() for t in group])):
                t.copy_(chunk.view_as(t))

    def broadcast_object(self, obj):
        box = [obj if self.is_main else None]
        dist.broadcast_object_list(box, src=0, device=self.comm_device)
        return box[0]

    @torch.no_grad()
    def average_gradients_(self, params: Iterable[torch.nn.Parameter]) -> None:
        grads = [p.grad for p in params if p.grad is not None]
        if not grads:
            return
        flat = torch.cat([g.reshape(-1) for g in grads]).to(self.comm_device)
        dist.all_reduce(flat, op=dist.ReduceOp.SUM)
        flat /= self.world_size
        for g, chunk in zip(grads, flat.split([g.numel() for g in grads])):
            g.copy_(chunk.view_as(g))

    def barrier(self) -> None:
        if self.comm_device.type == "cuda":
            dist.barrier(device_ids=[self.comm_device.index])
        else:
            dist.barrier()

    def close(self) -> None:
        if dist.is_initialized():
            dist.destroy_process_group()


def launched_world_size() -> int:
    """WORLD_SIZE set by torchrun (1 when not launched by it)."""
    return int(os.environ.get("WORLD_SIZE", "1"))


def init_distributed(device: str | torch.device = "cpu", timeout_s: float = 1800.0) -> SingleProcess:
    """The context of this process, from torchrun's env vars (RANK, LOCAL_RANK, WORLD_SIZE, MASTER_ADDR/PORT).

    World size 1 (or no torchrun): ``SingleProcess(device)``, no process group. Otherwise a process group with the
    ``nccl`` backend when ``device`` is a CUDA device (then the rank's device is ``cuda:LOCAL_RANK``, whatever index
    ``device`` named) and ``gloo`` on CPU. NVLink multicast (NCCL_NVLS_ENABLE) stays off unless the caller set it.
    """
    world_size = launched_world_size()
    if world_size <= 1:
        return SingleProcess(device)
    rank, local_rank = int(os.environ["RANK"]), int(os.environ.get("LOCAL_RANK", "0"))
    if torch.device(device).type == "cuda":
        os.environ.setdefault("NCCL_NVLS_ENABLE", "0")
        device = f"cuda:{local_rank}"
        torch.cuda.set_device(local_rank)
        backend = "nccl"
    else:
        backend = "gloo"
    if not dist.is_initialized():
        dist.init_process_group(backend=backend, init_method="env://", rank=rank, world_size=world_size,
                                timeout=timedelta(seconds=timeout_s))
    return TorchDistributed(device, rank, local_rank, world_size)


# ------------------------------------------------------------------------------------------- synced maths
def update_normalizer(normalizer: RunningNormalizer, x: torch.Tensor, ctx: SingleProcess) -> None:
    """``normalizer.update(x)`` with the batches of all ranks: the float64 (count, sum, sumsq) of this rank's batch
    are summed over ranks, then merged, so every rank's statistics equal those of all samples together."""
    if not ctx.enabled:
        normalizer.update(x)
        return
    local = RunningNormalizer(normalizer.size).to(normalizer.count.device)
    local.update(x)
    count, total, total_sq = local.sufficient_stats()
    packed = ctx.all_reduce(torch.cat([count.reshape(1), total, total_sq]))
    d = normalizer.size
    normalizer.merge(packed[0], packed[1 : 1 + d], packed[1 + d :])


def standardize(x: torch.Tensor, ctx: SingleProcess) -> torch.Tensor:
    """``(x - mean) / std`` with the mean and the Bessel-corrected std of the elements of ``x`` on all ranks
    (torchrl's per-minibatch advantage normalisation, over the union of the ranks' minibatches)."""
    flat = x.detach().reshape(-1).to(torch.float64)
    stats = ctx.all_reduce(torch.stack([torch.tensor(float(flat.numel()), dtype=torch.float64,
                                                     device=flat.device), flat.sum(), flat.square().sum()]))
    n, total, total_sq = stats
    mean = total / n
    var = ((total_sq - n * mean.square()) / (n - 1.0).clamp_min(1.0)).clamp_min(0.0)
    std = var.sqrt().clamp_min(_ADVANTAGE_STD_FLOOR)
    return (x - mean.to(x.dtype)) / std.to(x.dtype)


def mean_over_ranks(values: dict[str, float], ctx: SingleProcess) -> dict[str, float]:
    """Average a dict of floats (same keys on every rank) over ranks, in one all-reduce."""
    if not ctx.enabled or not values:
        return values
    keys = list(values)  # insertion order: the same code path built the dict on every rank
    reduced = ctx.all_reduce(torch.tensor([float(values[k]) for k in keys], dtype=torch.float64), op="mean")
    return dict(zip(keys, reduced.tolist()))


def agreed_choice(index: int, ctx: SingleProcess) -> int:
    """The largest of the ranks' ``index`` values (e.g. a stop reason), so that all ranks act alike."""
    if not ctx.enabled:
        return index
    return int(ctx.all_reduce(torch.tensor([index], dtype=torch.long), op="max")[0])


def unique_params(*groups: Sequence[torch.nn.Parameter]) -> list[torch.nn.Parameter]:
    """Parameters of several groups, each once, in a fixed order (identical on every rank)."""
    seen, out = set(), []
    for group in groups:
        for p in group:
            if id(p) not in seen:
                seen.add(id(p))
                out.append(p)
    return out
