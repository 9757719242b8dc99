"""A push as DeepMimic's robustness test gives it (sec. 10): a force on the root body (the pelvis) for a time
window, through the simulator's external wrenches (``Simulator.set_body_forces``), so it acts over every substep
the window spans, as a force does, and the feet's friction, the PD drives and the ground push back meanwhile
(``push.py`` instead jumps the root's velocity at once).

The force's direction is named in the character's heading frame (+x forward, +y left, z up: the frame of the
observations) and fixed in the world at the push's start, so a character that turns under the push does not
turn the push with it. The window is whole policy steps: the wrench is set before a step and held over all its
substeps.
"""

from __future__ import annotations

import torch

from mimic.errors import ConfigError
from mimic.motion.rotations import heading_quat, quat_rotate

__all__ = ["HEADING_DIRECTIONS", "direction_vectors", "heading_to_world", "root_wrench", "window_steps",
           "PushSchedule"]

# Unit vectors in the heading frame (+x forward, +y left).
HEADING_DIRECTIONS = {"forward": (1.0, 0.0), "backward": (-1.0, 0.0), "left": (0.0, 1.0), "right": (0.0, -1.0)}


def direction_vectors(names, device="cpu") -> torch.Tensor:
    """[k, 3] heading-frame unit vectors of direction ``names`` (keys of :data:`HEADING_DIRECTIONS`)."""
    unknown = [name for name in names if name not in HEADING_DIRECTIONS]
    if unknown:
        raise ConfigError(f"push direction {unknown[0]!r}: must be one of {list(HEADING_DIRECTIONS)}")
    xy = torch.tensor([HEADING_DIRECTIONS[name] for name in names], dtype=torch.float32, device=device)
    return torch.cat([xy, torch.zeros(len(names), 1, device=device)], dim=-1)


def heading_to_world(vectors: torch.Tensor, root_rot: torch.Tensor) -> torch.Tensor:
    """Heading-frame vectors [N, 3] -> world [N, 3] for characters whose root rotations are ``root_rot`` [N, 4]."""
    return quat_rotate(heading_quat(root_rot).to(vectors.dtype), vectors)


def root_wrench(force: torch.Tensor, num_bodies: int) -> torch.Tensor:
    """[N, num_bodies, 6] external wrenches: ``force`` [N, 3] (world, N) on the root body's COM, nothing else."""
    wrench = torch.zeros(force.shape[0], num_bodies, 6, dtype=force.dtype, device=force.device)
    wrench[:, 0, :3] = force
    return wrench


def window_steps(duration_s: float, policy_hz: float) -> int:
    """Policy steps a push of ``duration_s`` spans; a ConfigError unless that is a whole number of steps."""
    steps = duration_s * policy_hz
    if abs(steps - round(steps)) > 1e-6 or round(steps) < 1:
        raise ConfigError(f"push.duration_s={duration_s:g} is not a whole number of policy steps "
                          f"(1/{policy_hz:g} s): a push is held over whole steps")
    return int(round(steps))


class PushSchedule:
    """One push per env: ``magnitude`` [N] N along ``direction`` [N, 3] (heading frame) from policy step
    ``start_step`` [N] for ``steps`` steps. :meth:`wrench` gives the wrenches to set before each step;
    :meth:`before_step` sets them on a simulator (the perturbation protocol of ``mimic.algos.robustness``)."""

    def __init__(self, magnitude: torch.Tensor, direction: torch.Tensor, start_step: torch.Tensor, steps: int):
        self.magnitude, self.direction, self.start_step, self.steps = magnitude, direction, start_step, steps
        self.world_force = torch.zeros_like(direction)

    def active(self, step: int) -> torch.Tensor:
        """[N] bool: policy step ``step`` (0 = the first after the reset) lies in the env's push window."""
        return (self.start_step <= step) & (step < self.start_step + self.steps)

    def before_step(self, step: int, sim, live: torch.Tensor) -> None:
        """Set ``sim``'s wrenches for policy step ``step`` (envs not ``live`` [N]: none)."""
        wrench = self.wrench(step, sim.get_state().root_rot, sim.num_bodies)
        sim.set_body_forces(wrench * live[:, None, None])

    def after_step(self, step: int, sim) -> None:
        """Nothing to read back: a push only acts."""

    def wrench(self, step: int, root_rot: torch.Tensor, num_bodies: int) -> torch.Tensor:
        """[N, num_bodies, 6] wrenches for policy step ``step`` of characters at ``root_rot`` [N, 4] before it: the
        push's world direction is fixed from the heading at its first step."""
        starting = self.start_step == step
        onset = heading_to_world(self.direction, root_rot) * self.magnitude[:, None]
        self.world_force = torch.where(starting[:, None], onset, self.world_force)
        return root_wrench(self.world_force * self.active(step)[:, None], num_bodies)
