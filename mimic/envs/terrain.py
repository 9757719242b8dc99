"""The terrain under the characters: one heightfield shared by all envs, and each env's place on it.

A non-flat terrain (``conf/terrain/<kind>.yaml``) is ``strips`` strips of its kind (``mimic.envs.terrain_kinds``)
side by side along y in *one* heightfield; env i lives on strip ``i mod strips``, its origin ``spawn_x`` into that
strip's run-up, on the strip's centre line. Both simulator layouts use this one field: MuJoCo C shards hold it in
their one world, MuJoCo-Warp worlds share it as a global shape (Newton could give every world its own field, but
one field is one asset to compile however many worlds there are, and env-local coordinates stay the same on
both layouts). Several envs on one strip start at different clip times and never touch each other.

Heights are queried here exactly as MuJoCo's collision sees the field: vertices on a square grid, each cell split
into two triangles along its diagonal from (x0, y0) to (x1, y1), linear on each triangle (mujoco_warp's
``_hfield_prisms``; ``tests/test_terrain.py`` checks the query against ``mj_ray`` on the compiled model). Outside
the field the ground is the plane at the pit floor.

Everything an env asks is in its own frame (env-local: its origin subtracted); ``Terrain`` adds the origins.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import torch

from mimic.config import TerrainCfg
from mimic.envs.sim.backend import GroundField
from mimic.envs.terrain_kinds import check_terrain_cfg, strip
from mimic.motion.state import CharacterState

__all__ = ["HeightField", "Terrain", "build_terrain", "raised"]


@dataclass(frozen=True)
class HeightField:
    """Vertex heights on a square grid: ``heights[i, j]`` at (x, y) = ``origin + (j, i) * cell``; ``floor``
    beyond its edges."""

    heights: torch.Tensor  # [rows, cols] m
    cell: float  # m
    origin: tuple[float, float]  # world xy of vertex (0, 0)
    floor: float  # m, the ground outside the field

    def height_at(self, xy: torch.Tensor) -> torch.Tensor:
        """[...] heights of the surface at world points ``xy`` [..., 2]."""
        rows, cols = self.heights.shape
        u = (xy[..., 0] - self.origin[0]) / self.cell
        v = (xy[..., 1] - self.origin[1]) / self.cell
        inside = (u >= 0) & (u <= cols - 1) & (v >= 0) & (v <= rows - 1)
        c = u.floor().clamp(0, cols - 2).long()
        r = v.floor().clamp(0, rows - 2).long()
        fu, fv = (u - c).clamp(0, 1), (v - r).clamp(0, 1)
        flat = self.heights.reshape(-1)
        at = r * cols + c
        h00, h10, h01, h11 = flat[at], flat[at + 1], flat[at + cols], flat[at + cols + 1]
        # Below the diagonal (fu >= fv): the triangle (00, 10, 11); above it: (00, 01, 11).
        lower = h00 + fu * (h10 - h00) + fv * (h11 - h10)
        upper = h00 + fv * (h01 - h00) + fu * (h11 - h01)
        surface = torch.where(fu >= fv, lower, upper)
        return torch.where(inside, surface, torch.full_like(surface, self.floor))

    def ground_field(self, shift: tuple[float, float] = (0.0, 0.0)) -> GroundField:
        """The field as the simulator builds it (numpy, float32), moved by ``shift`` (m, xy)."""
        origin = (self.origin[0] + shift[0], self.origin[1] + shift[1])
        return GroundField(self.heights.detach().cpu().numpy().astype(np.float32), self.cell, origin, self.floor)

    def crop(self, low: tuple[float, float], high: tuple[float, float]) -> HeightField:
        """The part of the field over the world rectangle [low, high] (xy), at least one cell."""
        rows, cols = self.heights.shape
        first = [int(np.floor((low[k] - self.origin[k]) / self.cell)) for k in (0, 1)]
        last = [int(np.ceil((high[k] - self.origin[k]) / self.cell)) for k in (0, 1)]
        c0, r0 = min(max(first[0], 0), cols - 2), min(max(first[1], 0), rows - 2)
        c1, r1 = min(max(last[0], c0 + 1), cols - 1), min(max(last[1], r0 + 1), rows - 1)
        return HeightField(self.heights[r0 : r1 + 1, c0 : c1 + 1], self.cell,
                           (self.origin[0] + c0 * self.cell, self.origin[1] + r0 * self.cell), self.floor)


@dataclass(frozen=True)
class Terrain:
    """A heightfield and where each of N envs lives on it (see the module docstring)."""

    name: str
    field: HeightField
    env_origins: torch.Tensor  # [N, 3] world position of each env's origin (z = 0)
    env_strip: torch.Tensor  # [N] the strip each env lives on
    path_yaw: torch.Tensor  # [strips, cols] world yaw of the strip's path at each column of the field

    @property
    def num_envs(self) -> int:
        return self.env_origins.shape[0]

    @property
    def fall_height(self) -> float:
        """A root below this height (halfway down to the floor) has left the ground the strips offer: every kind's
        walking surfaces lie at or above 0."""
        return 0.5 * self.field.floor

    def _world(self, xy: torch.Tensor, env_ids: torch.Tensor | None) -> torch.Tensor:
        origins = self.env_origins[:, :2] if env_ids is None else self.env_origins[env_ids, :2]
        origins = origins.reshape(origins.shape[:1] + (1,) * (xy.dim() - 2) + (2,))
        return xy + origins.to(xy.dtype)

    def height(self, xy: torch.Tensor, env_ids: torch.Tensor | None = None) -> torch.Tensor:
        """[N, ...] ground heights under env-local points ``xy`` [N, ..., 2] of every env (or of ``env_ids``)."""
        return self.field.height_at(self._world(xy, env_ids))

    def local_ground(self, env: int, low: tuple[float, float], high: tuple[float, float]) -> GroundField:
        """The ground of env ``env`` over its env-local rectangle [low, high] (xy), in its env-local frame: what a
        video of that env draws under the character."""
        ox, oy = (float(v) for v in self.env_origins[env, :2])
        part = self.field.crop((low[0] + ox, low[1] + oy), (high[0] + ox, high[1] + oy))
        return part.ground_field(shift=(-ox, -oy))

    def path_yaw_at(self, xy: torch.Tensor, env_ids: torch.Tensor | None = None) -> torch.Tensor:
        """[N] world yaw of the path at env-local points ``xy`` [N, 2] of every env (or of ``env_ids``): the yaw of
        the nearest column of the env's strip (clamped to the field)."""
        cols = self.path_yaw.shape[1]
        u = (self._world(xy, env_ids)[:, 0] - self.field.origin[0]) / self.field.cell
        column = u.round().clamp(0, cols - 1).long()
        strips = self.env_strip if env_ids is None else self.env_strip[env_ids]
        return self.path_yaw[strips, column]


def build_terrain(cfg: TerrainCfg | None, num_envs: int, seed: int, device: str | torch.device) -> Terrain | None:
    """The terrain of ``cfg`` for ``num_envs`` envs (None for ``flat``, or no config at all): ``cfg.strips``
    strips drawn from numpy's generator seeded with ``seed``, in a field centred on the world origin."""
    if cfg is None or cfg.name == "flat":
        return None
    check_terrain_cfg(cfg)
    rng = np.random.default_rng(seed)
    per_strip = max(1, int(round(cfg.strip_width / cfg.cell)))
    cols = int(round(cfg.strip_length / cfg.cell)) + 1
    xs = np.arange(cols) * cfg.cell
    ys = (np.arange(per_strip) - 0.5 * per_strip) * cfg.cell  # a strip's rows, from its centre line
    blocks, yaws = [], []
    for _ in range(cfg.strips):
        heights, yaw = strip(cfg, rng, xs, ys)
        blocks.append(heights)
        yaws.append(yaw)
    heights = np.concatenate(blocks + [blocks[-1][-1:]])  # the last strip's far edge closes the field
    rows = heights.shape[0]
    origin = (-0.5 * (cols - 1) * cfg.cell, -0.5 * (rows - 1) * cfg.cell)
    field = HeightField(torch.tensor(heights, dtype=torch.float32, device=device), float(cfg.cell), origin,
                        -float(cfg.pit_depth))
    env_strip = torch.arange(num_envs, device=device) % cfg.strips
    # Strip k's centre line: its first row plus half its rows (the rows ys put on either side of it).
    centre_y = origin[1] + (env_strip.double() * per_strip + 0.5 * per_strip) * cfg.cell
    env_origins = torch.stack([torch.full_like(centre_y, origin[0] + cfg.spawn_x), centre_y,
                               torch.zeros_like(centre_y)], dim=-1).float()
    return Terrain(cfg.name, field, env_origins, env_strip,
                   torch.tensor(np.stack(yaws), dtype=torch.float32, device=device))


def raised(state: CharacterState, dz: torch.Tensor) -> CharacterState:
    """``state`` moved up by ``dz`` [N] (positions only: root, bodies, COM and the root coordinate)."""
    dz = dz.to(state.root_pos.dtype)
    up = torch.zeros_like(state.root_pos)
    up[:, 2] = dz
    joint_q = state.joint_q.clone()
    joint_q[:, 2] = joint_q[:, 2] + dz.to(joint_q.dtype)
    return dataclasses.replace(state, root_pos=state.root_pos + up, body_pos=state.body_pos + up[:, None],
                               com_pos=state.com_pos + up, joint_q=joint_q)
