"""Running mean / standard deviation of observations (DeepMimic's cumulative normaliser).

The statistics are kept as exact sufficient statistics (count, sum, sum of squares) in float64, so that merging
the statistics of several workers is exact: ``a.merge(*b.sufficient_stats())`` gives what one normaliser that saw
both streams would hold. The float32 ``mean``/``std`` used in ``forward`` are refreshed from them after every
update. ``forward`` has no Python branching on tensor values, so it is safe under ``torch.vmap`` (TorchRL's GAE
vmaps the critic).
"""

from __future__ import annotations

import torch
from torch import nn


class RunningNormalizer(nn.Module):
    """``forward(x) = clamp((x - mean) / std, -clip, clip)`` with cumulative statistics over all updates.

    Args:
        size: feature dimension D (the last dimension of the inputs).
        clip: clamp of the normalised value, in standard deviations.
        min_std: floor of the standard deviation, so near-constant features are not blown up.
        freeze_after: stop updating once this many samples have been counted (``None``: never freeze).
        passthrough_from: features from this index on leave ``forward`` unchanged (statistics are still kept;
            ``None``: every feature is normalised).
    """

    def __init__(self, size: int, clip: float = 5.0, min_std: float = 1e-2, freeze_after: int | None = None,
                 passthrough_from: int | None = None):
        super().__init__()
        self.size = int(size)
        self.clip = float(clip)
        self.min_std = float(min_std)
        self.freeze_after = None if freeze_after is None else int(freeze_after)
        self.passthrough_from = None if passthrough_from is None else int(passthrough_from)
        self.register_buffer("count", torch.zeros((), dtype=torch.float64))
        self.register_buffer("sum", torch.zeros(size, dtype=torch.float64))
        self.register_buffer("sumsq", torch.zeros(size, dtype=torch.float64))
        # Before any sample: identity transform (mean 0, std 1).
        self.register_buffer("mean", torch.zeros(size))
        self.register_buffer("std", torch.ones(size))

    @property
    def frozen(self) -> bool:
        return self.freeze_after is not None and float(self.count) >= self.freeze_after

    def sufficient_stats(self) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """(count, sum, sumsq): what another normaliser needs to ``merge`` these statistics exactly."""
        return self.count.clone(), self.sum.clone(), self.sumsq.clone()

    @torch.no_grad()
    def merge(self, count: torch.Tensor, total: torch.Tensor, total_sq: torch.Tensor) -> None:
        """Add sufficient statistics gathered elsewhere. In place, so modules that share the buffers
        (the functional copies inside ``ClipPPOLoss``) see the new values."""
        if self.frozen:
            return
        self.count.add_(torch.as_tensor(count, dtype=torch.float64, device=self.count.device))
        self.sum.add_(total.to(self.sum))
        self.sumsq.add_(total_sq.to(self.sumsq))
        self._refresh()

    @torch.no_grad()
    def update(self, x: torch.Tensor) -> None:
        """Accumulate a batch ``[..., D]``."""
        flat = x.reshape(-1, self.size).to(torch.float64)
        self.merge(torch.tensor(float(flat.shape[0])), flat.sum(0), flat.square().sum(0))

    def _refresh(self) -> None:
        n = self.count.clamp_min(1.0)
        mean = self.sum / n
        # Population variance; clamp guards against tiny negative values from rounding.
        var = (self.sumsq / n - mean.square()).clamp_min(0.0)
        has_data = self.count > 0
        self.mean.copy_(torch.where(has_data, mean, torch.zeros_like(mean)))
        std = torch.where(has_data, var.sqrt(), torch.ones_like(var)).clamp_min(self.min_std)
        self.std.copy_(std)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        normed = ((x - self.mean) / self.std).clamp(-self.clip, self.clip)
        if self.passthrough_from is None:
            return normed
        return torch.cat([normed[..., : self.passthrough_from], x[..., self.passthrough_from:]], dim=-1)

    def extra_repr(self) -> str:
        passthrough = "" if self.passthrough_from is None else f", passthrough_from={self.passthrough_from}"
        return (f"size={self.size}, clip={self.clip}, min_std={self.min_std}, freeze_after={self.freeze_after}"
                + passthrough)
