"""Balls thrown at the character, as in DeepMimic's robustness test (sec. 10): each env's ball (a
``mimic.envs.sim.ball.Ball`` built with ``hits_character``) is launched once, from ``distance`` m away
horizontally at the height of the aimed body (the torso), from a direction given in the character's heading
frame (0 = from the front, 90 deg = from its left), on the parabola that meets the aimed body where that body will
be when the ball arrives (its position moved on at its current velocity). ``speed`` is the ball's horizontal speed,
so every ball takes ``distance / speed`` s to arrive; a trial's watch begins once it has.

A *hit* is told without contact data: in free flight a policy step changes the ball's velocity by exactly
gravity x the step (MuJoCo integrates a free body's velocity exactly), so a ball whose velocity departs from that
while it is still well above the ground has struck its character (the only other thing it can meet). Once it
touches the ground, or departs from free flight, it is no longer flying.
"""

from __future__ import annotations

import torch

from mimic.envs.sim.ball import PARKED
from mimic.motion.rotations import heading_angle

__all__ = ["aim_velocity", "launch_points", "flight_steps", "BallLauncher", "HIT_SPEED_CHANGE", "GROUND_CLEARANCE"]

HIT_SPEED_CHANGE = 0.5  # m/s: a velocity change this far from free flight in one policy step is a hit
GROUND_CLEARANCE = 0.1  # m above its radius: lower than this the ball counts as on the ground, not striking


def aim_velocity(start: torch.Tensor, target: torch.Tensor, target_vel: torch.Tensor, speed: torch.Tensor,
                 gravity: torch.Tensor) -> torch.Tensor:
    """[N, 3] launch velocities from ``start`` [N, 3] that meet a target at ``target`` [N, 3] moving at
    ``target_vel`` [N, 3] (extrapolated), flying ``|start - target|_xy / speed`` s (``speed`` [N] horizontal,
    m/s) under ``gravity`` [3]: the ballistic arc p(t) = start + v t + g t^2 / 2 through the target at t = T."""
    flight = (target - start)[:, :2].norm(dim=-1) / speed
    meet = target + target_vel * flight[:, None]
    return (meet - start) / flight[:, None] - 0.5 * gravity * flight[:, None]


def launch_points(target: torch.Tensor, root_rot: torch.Tensor, azimuth: torch.Tensor, distance: float
                  ) -> torch.Tensor:
    """[N, 3] points ``distance`` m from ``target`` [N, 3] horizontally, at its height, in direction ``azimuth``
    [N] (rad) of the heading frame of ``root_rot`` [N, 4] (0: in front of the character, pi / 2: on its left)."""
    angle = heading_angle(root_rot).to(target.dtype) + azimuth.to(target.dtype)
    offset = torch.stack([torch.cos(angle), torch.sin(angle), torch.zeros_like(angle)], dim=-1) * distance
    return target + offset


def flight_steps(distance: float, speed: torch.Tensor, policy_dt: float) -> torch.Tensor:
    """[N] policy steps a ball at horizontal ``speed`` [N] m/s (0: none thrown, 0 steps) takes over ``distance``."""
    steps = torch.ceil(distance / speed.clamp_min(1e-9) / policy_dt - 1e-9).long()
    return torch.where(speed > 0, steps, torch.zeros_like(steps))


class BallLauncher:
    """One throw per env: at policy step ``start_step`` [N] the ball leaves from ``azimuth`` [N] (rad, heading
    frame) at horizontal ``speed`` [N] m/s (0: never thrown) towards body ``aim_body``. Before that it is parked.
    :meth:`before_step` and :meth:`after_step` go around every env step; :attr:`hit` [N] says which balls struck;
    :attr:`steps` [N] is the flight (in policy steps of ``policy_dt``), after which a trial's watch begins."""

    def __init__(self, speed: torch.Tensor, azimuth: torch.Tensor, start_step: torch.Tensor, distance: float,
                 aim_body: int, radius: float, policy_dt: float):
        self.speed, self.azimuth, self.start_step = speed, azimuth, start_step
        self.distance, self.aim_body, self.radius = distance, aim_body, radius
        self.steps = flight_steps(distance, speed, policy_dt)
        n = speed.shape[0]
        self.flying = torch.zeros(n, dtype=torch.bool, device=speed.device)
        self.hit = torch.zeros_like(self.flying)
        self.last_vel = torch.zeros(n, 3, device=speed.device)

    def before_step(self, step: int, sim, live: torch.Tensor) -> None:
        n = self.speed.shape[0]
        if step == 0:  # a new trial: every ball back to its parking place
            parked = torch.tensor([PARKED, 0.0, self.radius], device=self.speed.device).expand(n, 3)
            sim.write_ball(torch.ones(n, dtype=torch.bool, device=self.speed.device), parked,
                           torch.zeros(n, 3, device=self.speed.device))
        throwing = live & (self.start_step == step) & (self.speed > 0)
        if not bool(throwing.any()):
            return
        state = sim.get_state()
        target = state.body_pos[:, self.aim_body]
        start = launch_points(target, state.root_rot, self.azimuth, self.distance)
        speed = torch.where(throwing, self.speed, torch.ones_like(self.speed))  # no 0 / 0 where none is thrown
        vel = aim_velocity(start, target, state.body_lin_vel[:, self.aim_body], speed, sim.gravity)
        sim.write_ball(throwing, start, vel)
        self.last_vel = torch.where(throwing[:, None], vel, self.last_vel)
        self.flying |= throwing

    def after_step(self, step: int, sim) -> None:
        pos, vel = sim.ball_state()
        free_flight = self.last_vel + sim.gravity * (sim.sim_dt * sim.substeps)
        departed = (vel - free_flight).norm(dim=-1) > HIT_SPEED_CHANGE
        grounded = sim.ball_ground_contacts() | (pos[:, 2] < self.radius + GROUND_CLEARANCE)
        self.hit |= self.flying & departed & ~grounded
        self.flying &= ~(departed | grounded)
        self.last_vel = vel.clone()

