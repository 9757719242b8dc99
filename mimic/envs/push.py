"""A push: an instantaneous change of every body's velocity, applied through the simulator's state interface.

Adding ``delta_velocity`` to the root's linear velocity in generalised coordinates (the free joint's
``joint_qd[:, 0:3]``) moves every body with it (each body's velocity is its parent's plus its joint's), so the
whole character is shoved at once, as an impulse J = M delta_v at its centre of mass would: the feet, held by
friction, trip it. It needs no external force (``push_force.py`` pushes with one, through
``Simulator.set_body_forces``).
"""

from __future__ import annotations

import math

import torch

__all__ = ["push_root", "horizontal_pushes"]


def push_root(sim, env_ids: torch.Tensor, delta_velocity: torch.Tensor) -> None:
    """Add ``delta_velocity`` ([k, 3] or [3], m/s, world) to the root velocity of envs ``env_ids`` of ``sim`` (a
    ``mimic.envs.sim.Simulator``); their poses and joint velocities are kept, every other env is untouched."""
    state = sim.get_state()
    joint_q = state.joint_q[env_ids].clone()
    joint_qd = state.joint_qd[env_ids].clone()
    joint_qd[:, 0:3] += torch.as_tensor(delta_velocity, dtype=joint_qd.dtype, device=joint_qd.device)
    sim.reset_envs(env_ids, joint_q, joint_qd)


def horizontal_pushes(k: int, speed: float, generator: torch.Generator, device="cpu") -> torch.Tensor:
    """[k, 3] velocity changes of ``speed`` m/s in directions drawn uniformly on the ground plane."""
    angle = torch.rand(k, generator=generator, device=device) * (2.0 * math.pi)
    return torch.stack([speed * torch.cos(angle), speed * torch.sin(angle), torch.zeros_like(angle)], dim=-1)
