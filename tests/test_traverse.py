"""Terrain traversal task: d* along the terrain's path (straight strips, the winding beam, flat ground), v* per
episode, progress along d*, resume state, and the task in a real env built from ``task=traverse``."""

from __future__ import annotations

import math

import pytest
import torch

from mimic.config import TerrainCfg, compose_config, typed_section
from mimic.envs.factory import make_env
from mimic.envs.tasks.heading import HeadingTask
from mimic.envs.tasks.traverse import TraverseTask
from mimic.envs.terrain import build_terrain
from tests.character_states import humanoid_layout, random_state

HZ = 30.0


def traverse(n: int, terrain=None) -> TraverseTask:
    heading = HeadingTask(n, "cpu", HZ, speed_min=0.8, speed_max=1.2, change_interval_min_s=1e6,
                          change_interval_max_s=1e6, max_turn_deg=0.0, reset_heading_range_deg=0.0,
                          reward_scale=2.5, reward_form="vector", velocity="com", metric_window_s=1.0,
                          metric_settle_s=1.0)
    return TraverseTask(heading, terrain)


def state_at(x, com_velocity, seed=0):
    """A random character with its root at (x, 0, 0.9) and the given COM velocity [N, 3]."""
    s = random_state(humanoid_layout(), n=len(x), seed=seed)
    x = torch.as_tensor(x, dtype=torch.float32)
    s.root_pos = torch.stack([x, torch.zeros_like(x), torch.full_like(x, 0.9)], -1)
    s.com_vel = torch.as_tensor(com_velocity, dtype=torch.float32)
    return s


def beam_terrain(n: int):
    cfg = typed_section(compose_config("terrain=beam", "terrain.strips=2", "terrain.strip_length=30.0").terrain,
                        TerrainCfg, "terrain")
    return build_terrain(cfg, n, 0, "cpu")


def test_on_flat_ground_d_star_is_plus_x_and_never_turns():
    task, rng = traverse(3), torch.Generator().manual_seed(0)
    ref = state_at([0.0, 1.0, 2.0], torch.zeros(3, 3))
    ref.root_rot = torch.tensor([[0.0, 0.0, math.sin(0.4), math.cos(0.4)]]).expand(3, 4)  # facing 46 deg off
    task.reset(torch.arange(3), ref, rng)
    assert torch.equal(task.heading.target_angle, torch.zeros(3))
    assert ((task.heading.target_speed >= 0.8) & (task.heading.target_speed <= 1.2)).all()
    speeds = task.heading.target_speed.clone()
    moving = state_at([0.0, 1.0, 2.0], [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-0.5, 0.0, 0.2]])
    for _ in range(90):
        task.step(moving, rng)
    assert torch.equal(task.heading.target_angle, torch.zeros(3)) and torch.equal(task.heading.target_speed, speeds)
    # Progress integrates the COM velocity along d*: 3 s at 1, 0 and -0.5 m/s.
    torch.testing.assert_close(task.metrics(moving)["progress_m"], torch.tensor([3.0, 0.0, -1.5]), atol=1e-4, rtol=0)
    goal = task.observe(moving)
    assert goal.shape == (3, 3)
    torch.testing.assert_close(task.reward(moving), torch.exp(-2.5 * ((moving.com_vel[:, :2] - torch.stack(
        [speeds, torch.zeros(3)], -1)).square().sum(-1))))


def test_on_the_beam_d_star_follows_its_centre_line():
    terrain = beam_terrain(2)
    task, rng = traverse(2, terrain), torch.Generator().manual_seed(1)
    task.reset(torch.arange(2), state_at([0.5, 0.5], torch.zeros(2, 3)), rng)
    assert torch.equal(task.heading.target_angle, torch.zeros(2))  # on the run-up the path is straight
    # 6 m past the origin (5 m into the winding part of each strip), d* is the path's yaw at that column.
    x = torch.tensor([10.0, 10.0])
    yaw = terrain.path_yaw_at(torch.stack([x, torch.zeros(2)], -1))
    assert float(yaw.abs().min()) > 0.01 and not torch.equal(yaw[0], yaw[1])  # two strips, two beams
    task.step(state_at(x, torch.zeros(2, 3)), rng)
    torch.testing.assert_close(task.heading.target_angle, yaw)


def test_resume_state_round_trips():
    task, rng = traverse(2), torch.Generator().manual_seed(2)
    task.reset(torch.arange(2), state_at([0.0, 0.0], torch.zeros(2, 3)), rng)
    task.step(state_at([0.0, 0.0], [[1.0, 0.0, 0.0], [2.0, 0.0, 0.0]]), rng)
    saved = task.get_resume_state()
    other = traverse(2)
    other.set_resume_state(saved)
    assert torch.equal(other.progress, task.progress)
    assert torch.equal(other.heading.target_speed, task.heading.target_speed)
    with pytest.raises(ValueError, match="lacks \\['progress'\\]"):
        other.set_resume_state({k: v for k, v in saved.items() if k != "progress"})
    with pytest.raises(ValueError, match="this task has 3 envs"):
        traverse(3).set_resume_state(saved)


def test_traverse_in_an_env_reports_progress_at_the_episode_end():
    env = make_env(compose_config("task=traverse"), num_envs=2)  # flat ground: d* = +x
    assert env.final_metric_names == ("progress_m",) and "progress_m" in env.metric_names
    td = env.reset()
    for _ in range(3):
        td = env.step(td.set("action", torch.zeros(2, env.action_spec.shape[-1])))["next"]
    # The walk clip's start moves the COM forward (+x) at about its mean speed, ~1 m/s, for these 0.1 s.
    assert 0.02 < float(td["progress_m"].min()) and float(td["progress_m"].max()) < 0.3
