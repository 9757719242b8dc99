"""The ball of the simulator (mimic.envs.sim.ball) on both backends: it collides with the ground and with no
character, it flies ballistically, writing it touches nothing else, and the characters move as without it."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from mimic.envs.sim.ball import Ball
from tests.test_sim import make, rest_pose, states_equal, swaying_targets

BALL = Ball(radius=0.037, mass=0.145)
G, DT = 9.81, 1.0 / 240.0  # gravity, the physics step (8 substeps of a 30 Hz policy step)
STEP_S = 8 * DT


def _parabola(pos, vel, t):
    return pos + vel * t + 0.5 * torch.tensor([0.0, 0.0, -G]) * t * t


def _integration_slack(t: float) -> float:
    """MuJoCo's semi-implicit Euler falls g dt t / 2 further than the parabola by time t (exact for free flight:
    z_k = z_0 + v_0 k dt - g dt^2 k (k + 1) / 2), plus float32 round-off."""
    return 0.5 * G * DT * t + 2e-4


def test_compiled_masks_let_the_ball_touch_only_the_ground():
    sim = make(3, shard_size=3, ball=BALL)
    shard = sim.backend.shards[0]
    m = shard.mj_model
    ball_geoms = [g for g in range(m.ngeom) if shard.geom_body[g] == sim.num_bodies]
    assert len(ball_geoms) == 3  # one per character of the shard
    world = [g for g in range(m.ngeom) if shard.geom_body[g] < 0]
    others = [g for g in range(m.ngeom) if g not in ball_geoms and g not in world]

    def collide(a, b):
        return bool((m.geom_contype[a] & m.geom_conaffinity[b]) | (m.geom_contype[b] & m.geom_conaffinity[a]))

    assert all(collide(b, w) for b in ball_geoms for w in world)
    assert not any(collide(b, o) for b in ball_geoms for o in others + ball_geoms if b != o)


def test_ball_needs_a_character_whose_shapes_do_not_collide(monkeypatch):
    import newton

    from mimic.envs.sim.ball import add_ball

    builder = newton.ModelBuilder()
    body = builder.add_body()
    builder.add_shape_sphere(body, radius=0.1)  # default group 1: collides with everything
    with pytest.raises(ValueError, match="one negative collision group"):
        add_ball(builder, BALL, friction=0.9)


@pytest.mark.parametrize("layout", ["one_world", "worlds"])
def test_ball_flies_ballistically_and_lands(layout):
    sim = make(2, layout=layout, ball=BALL)
    pos = torch.tensor([[0.5, 0.2, 1.5], [-0.3, 0.0, 1.0]])
    vel = torch.tensor([[2.0, 0.5, 3.0], [0.0, -1.0, 0.0]])
    sim.write_ball(torch.tensor([True, True]), pos, vel)
    got_pos, got_vel = sim.ball_state()
    torch.testing.assert_close(got_pos, pos, atol=1e-6, rtol=0)
    torch.testing.assert_close(got_vel, vel, atol=1e-6, rtol=0)
    rest = rest_pose(sim)[:, 7:]
    for k in range(1, 7):
        sim.set_targets(rest)
        sim.step()
        t = k * STEP_S
        p, v = sim.ball_state()
        assert float((p - _parabola(pos, vel, t)).norm(dim=-1).max()) < _integration_slack(t)
        torch.testing.assert_close(v, vel + torch.tensor([0.0, 0.0, -G]) * t, atol=1e-4, rtol=0)
    for _ in range(40):  # both are down within 1.5 s
        sim.set_targets(rest)
        sim.step()
    p, v = sim.ball_state()
    assert torch.allclose(p[:, 2], torch.full((2,), BALL.radius), atol=3e-3)  # on the ground (rolling on)
    assert float(v[:, 2].abs().max()) < 0.05
    assert bool(sim.ball_ground_contacts().all())
    assert not bool(sim.ground_contacts()[:, :2].any())  # the balls' contacts are not the characters'


def test_the_ball_passes_through_characters_and_changes_nothing_else():
    """A ball thrown through its own character's chest and on toward the next env's: both characters move
    exactly as in a simulator without balls (bit for bit on MuJoCo C at the time of writing; 1e-5 m allowed),
    and the ball keeps its parabola."""
    with_ball, without = make(3, shard_size=3, ball=BALL), make(3, shard_size=3)
    chest = with_ball.get_state().body_pos[:, 1].clone()
    pos = chest - torch.tensor([0.4, 0.0, 0.0])
    vel = torch.tensor([[6.0, 0.0, 1.0]]).expand(3, 3).clone()
    with_ball.write_ball(torch.ones(3, dtype=torch.bool), pos, vel)
    rest = rest_pose(without)
    for k in range(15):
        targets = swaying_targets(rest, k)
        for sim in (with_ball, without):
            sim.set_targets(targets)
            sim.step()
        t = (k + 1) * STEP_S
        p, _ = with_ball.ball_state()
        assert float((p - _parabola(pos, vel, t)).norm(dim=-1).max()) < _integration_slack(t)
    a, b = with_ball.get_state(), without.get_state()
    for name in ("joint_q", "joint_qd", "body_pos", "body_lin_vel"):
        assert float((getattr(a, name) - getattr(b, name)).abs().max()) < 1e-5, name
    assert torch.equal(with_ball.ground_contacts(), without.ground_contacts())


def test_writing_balls_leaves_everything_else_untouched():
    sim = make(4, shard_size=2, ball=BALL)
    rest = rest_pose(sim)
    sim.write_ball(torch.ones(4, dtype=torch.bool), torch.tensor([[0.0, 0.0, 2.0]]).expand(4, 3),
                   torch.zeros(4, 3))
    for k in range(3):
        sim.set_targets(swaying_targets(rest, k))
        sim.step()
    before = sim.get_state().clone()
    ball_before = [x.clone() for x in sim.ball_state()]
    mask = torch.tensor([False, True, False, False])
    sim.write_ball(mask, torch.full((4, 3), 1.0), torch.full((4, 3), -2.0))
    assert states_equal(sim.get_state(), before)
    p, v = sim.ball_state()
    keep = ~mask
    assert torch.equal(p[keep], ball_before[0][keep]) and torch.equal(v[keep], ball_before[1][keep])
    assert torch.equal(p[1], torch.full((3,), 1.0)) and torch.equal(v[1], torch.full((3,), -2.0))
    # Resetting a character leaves every ball where it is.
    sim.reset_envs(torch.tensor([0, 1]), rest[:2], torch.zeros(2, sim.num_dofs))
    assert torch.equal(sim.ball_state()[0], p)


def test_layouts_fly_the_ball_alike():
    one, worlds = make(2, shard_size=1, ball=BALL), make(2, layout="worlds", ball=BALL)
    pos, vel = torch.tensor([[0.1, 0.0, 1.2], [0.0, 0.3, 1.6]]), torch.tensor([[3.0, 0.0, 2.0], [0.0, 2.0, 0.0]])
    for sim in (one, worlds):
        sim.write_ball(torch.ones(2, dtype=torch.bool), pos, vel)
        rest = rest_pose(sim)[:, 7:]
        for _ in range(5):
            sim.set_targets(rest)
            sim.step()
    torch.testing.assert_close(one.ball_state()[0], worlds.ball_state()[0], atol=1e-4, rtol=0)
    torch.testing.assert_close(one.ball_state()[1], worlds.ball_state()[1], atol=1e-4, rtol=0)


@pytest.mark.parametrize("layout", ["one_world", "worlds"])
def test_balls_come_to_rest_on_each_envs_own_terrain(layout):
    """Over a heightfield with env origins on it (a terrain): the ball is read and written env-local, and each env's
    ball lands on the ground under it, env 0's on a 0.25 m plateau, env 1's on the ground at 0."""
    from mimic.envs.sim.backend import GroundField

    heights = np.zeros((61, 61), dtype=np.float32)
    heights[:30] = 0.25  # y < 0: env 0's side
    ground = GroundField(heights, 0.1, (-3.0, -3.0), -1.0)
    origins = np.array([[0.0, -1.5, 0.0], [0.0, 1.5, 0.0]])
    sim = make(2, layout=layout, ball=BALL, ground=ground, env_origins=origins)
    pos = torch.tensor([[0.3, 0.2, 1.0], [0.3, 0.2, 1.0]])
    sim.write_ball(torch.ones(2, dtype=torch.bool), pos, torch.zeros(2, 3))
    torch.testing.assert_close(sim.ball_state()[0], pos, atol=1e-6, rtol=0)
    rest = rest_pose(sim)[:, 7:]
    for _ in range(40):  # down within 0.5 s, settled by 1.3 s
        sim.set_targets(rest)
        sim.step()
    p, v = sim.ball_state()
    torch.testing.assert_close(p[:, 2], torch.tensor([0.25, 0.0]) + BALL.radius, atol=3e-3, rtol=0)
    # dropped straight down (a bounce off a prism edge rolls it a few mm), read env-local
    torch.testing.assert_close(p[:, :2], pos[:, :2], atol=0.01, rtol=0)
    assert float(v.abs().max()) < 0.05 and bool(sim.ball_ground_contacts().all())


def test_a_simulator_without_a_ball_says_so():
    sim = make(1)
    with pytest.raises(ValueError, match="no ball"):
        sim.ball_state()
    assert math.isclose(float(sim.gravity[2]), -G, rel_tol=1e-6)
