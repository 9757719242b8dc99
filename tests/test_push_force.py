"""Perturbations of the robustness test: pushes (mimic.envs.push_force), a force on the root body only, over its
window only, in the heading frame, through the simulator's external wrenches on both backends; and balls thrown at
the character (mimic.envs.projectile), aimed, told hit from missed, and handing over their momentum."""

from __future__ import annotations

import math

import pytest
import torch

from mimic.envs.projectile import BallLauncher, aim_velocity, flight_steps, launch_points
from mimic.envs.push_force import PushSchedule, direction_vectors, heading_to_world, root_wrench, window_steps
from mimic.envs.sim.ball import Ball
from mimic.errors import ConfigError
from mimic.motion.rotations import quat_from_rotvec, quat_mul
from tests.test_sim import CH, make


def yaw(angle: float) -> torch.Tensor:
    return quat_from_rotvec(torch.tensor([0.0, 0.0, angle]))


def test_directions_are_named_in_the_heading_frame():
    names = ["forward", "backward", "left", "right"]
    # Facing +y (yaw 90 deg), and also pitched forward 60 deg on top of it: the heading is the yaw alone, and the
    # push stays horizontal.
    facing_y = yaw(math.pi / 2)
    pitched = quat_mul(facing_y, quat_from_rotvec(torch.tensor([0.0, math.pi / 3, 0.0])))
    for root_rot in (facing_y, pitched):
        world = heading_to_world(direction_vectors(names), root_rot.expand(4, 4))
        torch.testing.assert_close(world, torch.tensor([[0.0, 1.0, 0.0], [0.0, -1.0, 0.0], [-1.0, 0.0, 0.0],
                                                        [1.0, 0.0, 0.0]]), atol=1e-6, rtol=0)
    with pytest.raises(ConfigError, match="sideways"):
        direction_vectors(["forward", "sideways"])


def test_schedule_pushes_the_root_only_during_its_window_in_the_direction_of_its_start():
    num_bodies = 5
    # env 0: 100 N forward from step 2 for 3 steps; env 1: 40 N left from step 0; env 2: never (0 N).
    schedule = PushSchedule(torch.tensor([100.0, 40.0, 0.0]), direction_vectors(["forward", "left", "forward"]),
                            torch.tensor([2, 0, 1]), steps=3)
    facing_y = yaw(math.pi / 2).expand(3, 4)
    turned = yaw(math.pi).expand(3, 4)  # the characters turn round during the push
    for step in range(7):
        rot = facing_y if step <= 2 else turned
        wrench = schedule.wrench(step, rot, num_bodies)
        assert wrench.shape == (3, num_bodies, 6)
        assert not wrench[:, 1:].any() and not wrench[:, 0, 3:].any()  # root force only, no torque
        env0 = torch.tensor([0.0, 100.0, 0.0]) if 2 <= step < 5 else torch.zeros(3)  # fixed at its start (+y)
        env1 = torch.tensor([-40.0, 0.0, 0.0]) if step < 3 else torch.zeros(3)
        torch.testing.assert_close(wrench[0, 0, :3], env0, atol=1e-5, rtol=0)
        torch.testing.assert_close(wrench[1, 0, :3], env1, atol=1e-5, rtol=0)
        assert not wrench[2].any()
    assert window_steps(0.2, 30) == 6
    with pytest.raises(ConfigError, match="whole number of policy steps"):
        window_steps(0.25, 30)


def airborne(sim, yaw_angle: float):
    """Every env 3 m up, still, facing ``yaw_angle``, PD targets its pose: no ground contact for a few steps."""
    n = sim.num_envs
    q = sim.get_state().joint_q.clone()
    q[:, 2] += 3.0
    q[:, 3:7] = yaw(yaw_angle)
    sim.reset_envs(torch.arange(n), q, torch.zeros(n, sim.num_dofs))
    sim.set_targets(q[:, 7:])


@pytest.mark.parametrize("layout", ["one_world", "worlds"])
def test_a_push_changes_momentum_by_force_times_its_window(layout):
    """In the air only the push and gravity act on the character from outside, so a pushed env's momentum leaves
    an unpushed twin's by F t while the push lasts and by F T after it: a force over every substep, not before or
    after its window. Two envs of one shard pushed at once (3: same shard, 4: another) must not feel each other."""
    sim = make(4, layout=layout, shard_size=3)
    airborne(sim, math.pi / 2)
    mass = float(sim.skeleton.total_mass)
    force, start, steps = 300.0, 1, 2
    schedule = PushSchedule(torch.tensor([0.0, force, 0.0, force]), direction_vectors(["left"] * 4),
                            torch.tensor([start] * 4), steps)
    dt = sim.sim_dt * sim.substeps
    for step in range(5):
        sim.set_body_forces(schedule.wrench(step, sim.get_state().root_rot, sim.num_bodies))
        sim.step()
        momentum = sim.get_state().com_vel.double() * mass
        pushed_for = min(max(step + 1 - start, 0), steps) * dt
        expected = torch.tensor([-force * pushed_for, 0.0, 0.0], dtype=torch.float64)  # left of facing +y: -x
        for env in (1, 3):
            torch.testing.assert_close(momentum[env] - momentum[0], expected, atol=2e-3 * force * steps * dt, rtol=0)
        torch.testing.assert_close(momentum[2], momentum[0], atol=1e-6, rtol=0)


def test_the_wrench_lands_on_the_pushed_body():
    """CPU: a root wrench is MuJoCo's xfrc_applied of that character's root (the body hanging from the world);
    a hand's, of its hand. The MuJoCo-Warp backend takes Newton's own body order, so the same push on the hand
    gives both backends the same motion (a wrong body would not)."""
    sim = make(3, layout="one_world", shard_size=3)
    shard = sim.backend.shards[0]
    roots = (shard.mj_model.body_parentid == 0).nonzero()[0]
    roots = roots[roots > 0]  # the world body is its own parent
    wrench = root_wrench(torch.tensor([[0.0, 0.0, 0.0], [10.0, 20.0, 30.0], [0.0, 0.0, 0.0]]), sim.num_bodies)
    sim.set_body_forces(wrench)
    rows = shard.mj_data.xfrc_applied.any(axis=1).nonzero()[0]
    assert rows.tolist() == [roots[1]]
    assert shard.mj_data.xfrc_applied[roots[1]].tolist() == [10.0, 20.0, 30.0, 0.0, 0.0, 0.0]
    sim.reset_envs(torch.tensor([1]), sim.get_state().joint_q[1:2].clone(), sim.get_state().joint_qd[1:2].clone())
    assert not shard.mj_data.xfrc_applied.any()  # a reset clears its env's wrenches

    hand = CH.body_index("left_wrist")
    states = []
    for layout in ("one_world", "worlds"):
        sim = make(1, layout=layout)
        airborne(sim, 0.0)
        start = sim.get_state().body_pos[0, :, 2].clone()
        wrench = torch.zeros(1, sim.num_bodies, 6)
        wrench[0, hand, :3] = torch.tensor([0.0, 0.0, 200.0])
        sim.set_body_forces(wrench)
        for _ in range(3):
            sim.step()
        states.append(sim.get_state())
    rise = states[0].body_pos[0, :, 2] - start  # all fall alike under gravity; the pushed hand rises above them
    assert rise[hand] - rise[0] > 0.005 and int(rise.argmax()) == hand
    torch.testing.assert_close(states[0].body_pos, states[1].body_pos, atol=2e-4, rtol=0)


# ------------------------------------------------------------------ balls thrown at the character (projectile.py)


def test_a_ball_is_aimed_from_the_heading_frame_onto_where_its_target_will_be():
    target = torch.tensor([[1.0, 2.0, 1.2], [0.0, 0.0, 1.0]])
    facing_y = yaw(math.pi / 2).expand(2, 4)
    start = launch_points(target, facing_y, torch.tensor([0.0, math.pi / 2]), 2.5)
    # From the front of a character facing +y: +y of it; from its left: -x of it; at its height.
    torch.testing.assert_close(start, torch.tensor([[1.0, 4.5, 1.2], [-2.5, 0.0, 1.0]]), atol=1e-6, rtol=0)
    gravity = torch.tensor([0.0, 0.0, -9.81])
    target_vel = torch.tensor([[1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    speed = torch.tensor([10.0, 5.0])
    vel = aim_velocity(start, target, target_vel, speed, gravity)
    flight = 2.5 / speed
    arrival = start + vel * flight[:, None] + 0.5 * gravity * flight[:, None] ** 2
    torch.testing.assert_close(arrival, target + target_vel * flight[:, None], atol=1e-5, rtol=0)
    assert float(vel[1, :2].norm()) == pytest.approx(5.0)  # a still target: the horizontal speed asked for
    assert flight_steps(2.5, torch.tensor([10.0, 5.0, 0.0]), 1 / 30).tolist() == [8, 15, 0]


class _FlightLog:
    """A stand-in simulator whose ball follows a scripted path: what BallLauncher.after_step reads."""

    gravity, sim_dt, substeps = torch.tensor([0.0, 0.0, -10.0]), 0.05, 2  # steps of 0.1 s

    def __init__(self, pos, vel, ground):
        self.pos, self.vel, self.ground = pos, vel, ground

    def ball_state(self):
        return self.pos, self.vel

    def ball_ground_contacts(self):
        return self.ground


def test_a_hit_is_a_departure_from_free_flight_above_the_ground():
    # env 0 flies freely; env 1 is stopped by something 1 m up (its character); env 2 is stopped on the ground.
    launcher = BallLauncher(torch.tensor([5.0, 5.0, 5.0]), torch.zeros(3), torch.zeros(3, dtype=torch.long), 2.5,
                            aim_body=2, radius=0.1, policy_dt=0.1)
    launcher.flying[:] = True
    launcher.last_vel = torch.tensor([[5.0, 0.0, 1.0]]).expand(3, 3).clone()
    free = [5.0, 0.0, 0.0]  # one step of gravity later
    sim = _FlightLog(torch.tensor([[1.0, 0.0, 1.0], [1.0, 0.0, 1.0], [1.0, 0.0, 0.1]]),
                     torch.tensor([free, [-1.0, 0.0, 0.0], [5.0, 0.0, 3.0]]), torch.tensor([False, False, True]))
    launcher.after_step(0, sim)
    assert launcher.hit.tolist() == [False, True, False]
    assert launcher.flying.tolist() == [True, False, False]  # a ball that struck anything flies no more


def test_a_thrown_ball_hits_its_character_and_hands_it_its_momentum():
    """In the air (no ground), only gravity acts from outside on character + ball: the momentum the ball loses
    against free flight is the momentum its character gains against an unhit twin. The twin's ball, not thrown,
    stays parked and never counts as a hit."""
    ball = Ball(radius=0.1, mass=2.0, hits_character=True)
    sim = make(2, layout="worlds", ball=ball)
    airborne(sim, 0.0)
    speed = torch.tensor([15.0, 0.0])
    launcher = BallLauncher(speed, torch.zeros(2), torch.zeros(2, dtype=torch.long), 2.5,
                            aim_body=CH.body_index("chest"), radius=ball.radius, policy_dt=sim.sim_dt * sim.substeps)
    live = torch.ones(2, dtype=torch.bool)
    launcher.before_step(0, sim, live)
    thrown_vel = sim.ball_state()[1][0].clone()
    mass = float(sim.skeleton.total_mass)
    steps = int(launcher.steps[0]) + 2
    for step in range(steps):
        if step:
            launcher.before_step(step, sim, live)
        sim.step()
        launcher.after_step(step, sim)
    assert launcher.hit.tolist() == [True, False]
    t = steps * sim.sim_dt * sim.substeps
    ball_lost = ball.mass * (sim.ball_state()[1][0] - (thrown_vel + sim.gravity * t))
    state = sim.get_state()
    character_gained = (state.com_vel[0] - state.com_vel[1]) * mass
    assert float(ball_lost.norm()) > 10.0  # most of its 30 kg m/s
    torch.testing.assert_close(character_gained, -ball_lost, atol=0.05 * float(ball_lost.norm()), rtol=0)
    with pytest.raises(ValueError, match="needs layout 'worlds'"):
        make(1, layout="one_world", ball=ball)
