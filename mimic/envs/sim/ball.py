"""A ball per env: one free sphere added to each env's copy of the character, colliding with the ground only.

The ball is the last body (and joint) of its env's copy, so each copy's coordinates are the character's followed
by the ball's ``[position, quaternion xyzw]`` (7) and its velocities by ``[linear, angular]`` (6), and the
backends slice the character's part off their per-copy views (:class:`CopyLayout`).

It never collides with a character, its own or another env's (the CPU shards put many envs in one MuJoCo world,
and a thrown ball flies past the neighbours): it takes the collision group of the character's shapes. Newton's
MJCF import puts a character whose geoms do not collide with each other (``contype="2" conaffinity="1"``) into
one negative group, and shapes of one negative group never collide with each other, so the ball meets nothing
but the ground (tests/test_ball.py checks MuJoCo's compiled masks).

A ball built with ``hits_character`` (a projectile, scripts/bench_robustness.py) keeps Newton's default positive
group instead, the ground's: a positive group meets its own and every negative one, so that ball hits the
character. Only separate worlds (the ``worlds`` layout) keep it off the other envs' characters, and it waits
:data:`PARKED` m from its character (not at its feet) until it is thrown.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import torch
import warp as wp

import newton

BALL_COORDS, BALL_DOFS = 7, 6  # a free joint
PARKED = 20.0  # m along +x from its env's origin: where a ball that hits its character rests until it is thrown


class Ball(NamedTuple):
    """The ball every env gets."""

    radius: float  # m
    mass: float  # kg
    hits_character: bool = False  # collides with its env's character too (the worlds layout only)


class CopyLayout(NamedTuple):
    """Sizes of one env's copy in the Newton model: the character's, then the ball's if it has one."""

    coords: int  # the character's joint coordinates
    dofs: int  # ... its DoFs
    bodies: int  # ... its bodies
    ball: bool = False

    @property
    def copy_coords(self) -> int:
        return self.coords + BALL_COORDS * self.ball

    @property
    def copy_dofs(self) -> int:
        return self.dofs + BALL_DOFS * self.ball

    @property
    def copy_bodies(self) -> int:
        return self.bodies + int(self.ball)


def add_ball(builder: newton.ModelBuilder, ball: Ball, friction: float) -> int:
    """Append the ball (a free body with a sphere of uniform density) to a character's builder; returns its body.
    Raises ValueError if the character's shapes are not in one negative collision group (then no group keeps the
    ball off every character)."""
    groups = set(builder.shape_collision_group)
    if len(groups) != 1 or next(iter(groups)) >= 0:
        raise ValueError(f"a ball needs the character's shapes in one negative collision group (shapes that do not "
                         f"collide with each other, MJCF contype/conaffinity), got groups {sorted(groups)}")
    density = ball.mass / (4.0 / 3.0 * math.pi * ball.radius**3)
    # Resting on the ground at the env's origin (or parked) until a task places it. With the identity orientation
    # and no joint offsets, its body and free-joint coordinates coincide (body_q == joint_q), which write_ball
    # relies on.
    rest = (PARKED if ball.hits_character else 0.0, 0.0, ball.radius)
    body = builder.add_body(xform=wp.transform(rest, wp.quat_identity()), label="ball")
    group = {} if ball.hits_character else {"collision_group": next(iter(groups))}
    cfg = newton.ModelBuilder.ShapeConfig(density=density, mu=friction, **group)
    builder.add_shape_sphere(body, radius=ball.radius, cfg=cfg)
    return body


class CopyViews(NamedTuple):
    """Zero-copy torch views of a Newton state's arrays, each env's copy split into the character's part and the
    ball's (None without a ball)."""

    joint_q: torch.Tensor  # [N, coords]
    joint_qd: torch.Tensor  # [N, dofs]
    body_q: torch.Tensor  # [N, bodies, 7]
    body_qd: torch.Tensor  # [N, bodies, 6]
    ball_joint_q: torch.Tensor | None = None  # [N, 7]
    ball_joint_qd: torch.Tensor | None = None  # [N, 6]
    ball_body_q: torch.Tensor | None = None  # [N, 7]
    ball_body_qd: torch.Tensor | None = None  # [N, 6]

    def ball_rows(self, q: torch.Tensor, qd: torch.Tensor) -> tuple[tuple[torch.Tensor, torch.Tensor], ...]:
        """(view, value) pairs that put the balls at free-joint coordinates ``q`` [., 7] and velocities ``qd``
        [., 6]: a free body whose frame is its joint's has body coordinates equal to its joint's (add_ball)."""
        return ((self.ball_joint_q, q), (self.ball_body_q, q), (self.ball_joint_qd, qd), (self.ball_body_qd, qd))


def copy_views(state, count: int, layout: CopyLayout) -> CopyViews:
    """The views of ``state`` (a Newton State of ``count`` copies laid out as ``layout``)."""
    joint_q = wp.to_torch(state.joint_q).view(count, layout.copy_coords)
    joint_qd = wp.to_torch(state.joint_qd).view(count, layout.copy_dofs)
    body_q = wp.to_torch(state.body_q).view(count, layout.copy_bodies, 7)
    body_qd = wp.to_torch(state.body_qd).view(count, layout.copy_bodies, 6)
    c, d, b = layout.coords, layout.dofs, layout.bodies
    character = (joint_q[:, :c], joint_qd[:, :d], body_q[:, :b], body_qd[:, :b])
    if not layout.ball:
        return CopyViews(*character)
    return CopyViews(*character, joint_q[:, c:], joint_qd[:, d:], body_q[:, b], body_qd[:, b])


def ball_coordinates(pos: torch.Tensor, vel: torch.Tensor, dtype=torch.float32) -> tuple[torch.Tensor, torch.Tensor]:
    """Free-joint coordinates [k, 7] (position, identity xyzw) and velocities [k, 6] (linear, no spin) of balls at
    ``pos`` [k, 3] moving at ``vel`` [k, 3]."""
    q = torch.zeros(pos.shape[0], BALL_COORDS, dtype=dtype, device=pos.device)
    q[:, :3] = pos.to(dtype)
    q[:, 6] = 1.0
    qd = torch.zeros(pos.shape[0], BALL_DOFS, dtype=dtype, device=pos.device)
    qd[:, :3] = vel.to(dtype)
    return q, qd
