"""The interface a simulator backend offers :class:`mimic.envs.sim.Simulator`: one class per physics path.

A backend is built for N copies of one character (its constructor) and then holds their physics. Positions
cross this interface env-local (each env's origin subtracted); quaternions are xyzw; free-joint and body
velocities are ``[v_com_world, w_world]`` (see the package docstring).
"""

from __future__ import annotations

from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np
import torch


class BackendState(NamedTuple):
    """The physics state of N characters, env-local. May be views of backend memory (valid until the next
    ``step`` or ``write_state``)."""

    joint_q: torch.Tensor  # [N, coords]
    joint_qd: torch.Tensor  # [N, dofs]
    body_pos: torch.Tensor  # [N, B, 3]
    body_rot: torch.Tensor  # [N, B, 4]
    body_qd: torch.Tensor  # [N, B, 6]


class GroundField(NamedTuple):
    """A heightfield for the ground: ``heights[i, j]`` at world (x, y) = ``origin + (j, i) * cell``."""

    heights: np.ndarray  # [rows, cols] float32, m
    cell: float  # m
    origin: tuple[float, float]  # world xy of vertex (0, 0)
    floor: float  # m: the ground plane sits here, under the field and beyond its edges


@runtime_checkable
class SimBackend(Protocol):
    def set_targets(self, joint_target_q: torch.Tensor) -> None:
        """PD position targets [N, coords - 7] (joint_q layout without the root), held over the next step."""

    def step(self) -> None:
        """One policy step: the configured number of substeps."""

    def read_state(self) -> BackendState:
        """The state after the last step or write."""

    def write_state(self, env_ids: torch.Tensor, joint_q: torch.Tensor, joint_qd: torch.Tensor) -> None:
        """Set envs ``env_ids`` [k] to ``joint_q`` [k, coords] (env-local root) and ``joint_qd`` [k, dofs], clear
        their solver warm-start and contacts, leave every other env untouched bit for bit."""

    def ground_contacts(self) -> torch.Tensor:
        """[N, B] bool: the body touched the ground in the last substep."""

    def set_body_forces(self, wrench: torch.Tensor) -> None:
        """External wrenches [N, B, 6] (force N, torque N m; world frame, about each body's COM), held over every
        substep of the following steps until set again; ``write_state`` clears those of the envs it writes."""

    def gravity(self) -> np.ndarray:
        """[3] m/s^2."""

    # Only for a backend built with a ball (ball.py: the last body of every env's copy).
    def read_ball(self) -> tuple[torch.Tensor, torch.Tensor]:
        """([N, 3] env-local centre, [N, 3] linear velocity) of every env's ball."""

    def write_ball(self, mask: torch.Tensor, pos: torch.Tensor, vel: torch.Tensor) -> None:
        """Set the balls where ``mask`` [N] is true to ``pos`` [N, 3] (env-local), ``vel`` [N, 3], not spinning;
        leave everything else untouched."""

    def ball_ground_contacts(self) -> torch.Tensor:
        """[N] bool: the ball touched the ground in the last substep."""
