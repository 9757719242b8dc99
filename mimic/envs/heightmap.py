"""The heightmap observation: terrain heights relative to the root on a grid in the character's heading frame.

The grid has ``size = [F, L]`` samples ``spacing`` apart: F along the character's heading (+x of its heading
frame), L across it (+y, to its left), centred ``forward`` metres ahead of the root so that more of it lies where
the character is going. Sample (i, j) sits at heading-frame (x, y) = (forward + (i - (F - 1) / 2) spacing,
(j - (L - 1) / 2) spacing) and is flattened to index i * L + j, so the observation's block reshapes to an
[F, L] image (row i: one distance ahead). Each value is the ground height there minus the root's height (the
paper's heights relative to the root): a step up ahead is a row of larger values, a gap a row of much smaller ones.
"""

from __future__ import annotations

import torch

from mimic.motion.rotations import heading_angle

__all__ = ["HeightmapGrid"]


class HeightmapGrid:
    """Sample points of the heightmap (see the module docstring)."""

    def __init__(self, size, spacing: float, forward: float, device: str | torch.device = "cpu"):
        forward_n, lateral_n = (int(v) for v in size)
        if forward_n < 2 or lateral_n < 2:
            raise ValueError(f"env.heightmap_size needs at least 2 x 2 samples, got {list(size)}")
        i = torch.arange(forward_n, dtype=torch.float32, device=device) - 0.5 * (forward_n - 1)
        j = torch.arange(lateral_n, dtype=torch.float32, device=device) - 0.5 * (lateral_n - 1)
        x, y = torch.meshgrid(forward + spacing * i, spacing * j, indexing="ij")
        self.shape = (forward_n, lateral_n)
        self.points = torch.stack([x.reshape(-1), y.reshape(-1)], dim=-1)  # [F * L, 2], heading frame

    @property
    def dim(self) -> int:
        return self.shape[0] * self.shape[1]

    def world_points(self, root_pos: torch.Tensor, root_rot: torch.Tensor) -> torch.Tensor:
        """[N, F * L, 2] ground-plane positions (the root's frame: env-local) of every sample of N characters."""
        yaw = heading_angle(root_rot).to(self.points.dtype)
        cos, sin = torch.cos(yaw)[:, None], torch.sin(yaw)[:, None]
        x, y = self.points[:, 0], self.points[:, 1]
        offset = torch.stack([cos * x - sin * y, sin * x + cos * y], dim=-1)
        return root_pos[:, None, :2].to(offset.dtype) + offset

    def observe(self, terrain, root_pos: torch.Tensor, root_rot: torch.Tensor,
                env_ids: torch.Tensor | None = None) -> torch.Tensor:
        """[N, F * L] ground heights minus root heights, for the characters of every env of ``terrain`` (a
        ``mimic.envs.terrain.Terrain``) or of ``env_ids``."""
        heights = terrain.height(self.world_points(root_pos, root_rot), env_ids)
        return heights - root_pos[:, 2:3].to(heights.dtype)
