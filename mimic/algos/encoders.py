"""The heightmap encoder of the terrain policies (DeepMimic fig. 4) and the network body that uses it.

An observation that ends with a heightmap (``MimicEnv.heightmap_layout``: where it starts and its [F, L] shape)
goes through :class:`HeightmapNet`: the heightmap block, as a one-channel [F, L] image, through convolutions
(paper: 16 8x8, 32 4x4, 32 4x4 filters, ReLU) and one fully connected layer (paper: 64 units, ReLU); those
features are concatenated with the rest of the observation (state, reference action, goal) and go through the
usual MLP (1024-512). The actor and the critic each get their own encoder.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from typing import NamedTuple

import torch
from torch import nn

from mimic.errors import ConfigError

__all__ = ["HeightmapInput", "heightmap_input", "HeightmapEncoder", "HeightmapNet"]


class HeightmapInput(NamedTuple):
    """Where a heightmap sits in the observation: entries ``start`` to the end, an image of ``shape`` [F, L]."""

    start: int
    shape: tuple[int, int]


def heightmap_input(env) -> HeightmapInput | None:
    """The heightmap of ``env``'s observation (its ``heightmap_layout``), or None if it has none."""
    layout = getattr(env, "heightmap_layout", None)
    if layout is None:
        return None
    return HeightmapInput(int(layout["start"]), tuple(int(v) for v in layout["shape"]))


def conv_output_size(size: int, kernel: int, stride: int) -> int:
    return (size - kernel) // stride + 1


class HeightmapEncoder(nn.Sequential):
    """[..., F * L] heightmaps -> [..., features]: convolutions (no padding) with ReLU, flatten, a linear layer
    with ReLU."""

    def __init__(self, shape: Sequence[int], channels: Sequence[int], kernels: Sequence[int],
                 strides: Sequence[int], features: int):
        if not len(channels) == len(kernels) == len(strides):
            raise ConfigError(f"algo.heightmap_channels, heightmap_kernels and heightmap_strides need one entry per "
                              f"convolution, got {len(channels)}, {len(kernels)} and {len(strides)}")
        layers: list[nn.Module] = []
        height, width = (int(v) for v in shape)
        previous = 1
        for layer, (out, kernel, stride) in enumerate(zip(channels, kernels, strides)):
            height, width = conv_output_size(height, kernel, stride), conv_output_size(width, kernel, stride)
            if height < 1 or width < 1:
                raise ConfigError(f"algo.heightmap_kernels / heightmap_strides: convolution {layer + 1} (kernel "
                                  f"{kernel}, stride {stride}) leaves nothing of the {list(shape)} heightmap "
                                  f"(env.heightmap_size); use smaller kernels or strides, or a larger heightmap")
            layers += [nn.Conv2d(previous, int(out), int(kernel), int(stride)), nn.ReLU()]
            previous = int(out)
        layers += [nn.Flatten(), nn.Linear(previous * height * width, int(features)), nn.ReLU()]
        super().__init__(*layers)
        self.shape, self.features = (int(shape[0]), int(shape[1])), int(features)

    def forward(self, heights: torch.Tensor) -> torch.Tensor:
        batch = heights.shape[:-1]
        images = heights.reshape(-1, 1, *self.shape)
        return super().forward(images).reshape(*batch, self.features)


class HeightmapNet(nn.Module):
    """``mlp(cat(x[..., :start], encoder(x[..., start:])))`` for observations ``x`` that end with a heightmap."""

    def __init__(self, heightmap: HeightmapInput, encoder: HeightmapEncoder, mlp: nn.Module):
        super().__init__()
        self.start = int(heightmap.start)
        self.encoder, self.mlp = encoder, mlp

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        features = self.encoder(x[..., self.start:])
        return self.mlp(torch.cat([x[..., : self.start], features.to(x.dtype)], dim=-1))

    def with_mlp(self, mlp: nn.Module) -> HeightmapNet:
        """The same net (encoder shared) with another MLP, e.g. the plain float32 form of a mixed-precision one."""
        other = copy.copy(self)
        other._modules = dict(self._modules, mlp=mlp)
        return other
