"""Pushes of the robustness test (mimic.envs.push_force): a force on the root body only, over its window only, in
the heading frame; through the simulator's external wrenches on both backends."""

from __future__ import annotations

import math

import pytest
import torch

from mimic.envs.push_force import PushSchedule, direction_vectors, heading_to_world, root_wrench, window_steps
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
