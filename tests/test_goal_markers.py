"""Goal markers and captions: what each task shows of its goal for a known state (hand-computed positions and
directions), what the env hands a video (env-local, on the terrain's ground), and scripts/replay.py drawing them
into its MP4 for a heading and a strike run."""

from __future__ import annotations

import math

import imageio.v3 as iio
import numpy as np
import pytest
import torch

from mimic.envs.sim.ball import Ball
from mimic.envs.tasks.base import goal_caption, goal_markers
from mimic.envs.tasks.heading import ARROW_RADIUS, ARROW_SECONDS, HeadingTask
from mimic.envs.tasks.strike import StrikeTask
from mimic.envs.tasks.throw import BALL_MARKER_RADIUS, ThrowTask
from mimic.envs.tasks.traverse import TraverseTask
from mimic.markers import BALL_RGBA, DIRECTION_RGBA, GROUND_LIFT, HIT_RGBA, TARGET_RGBA, Marker
from tests.character_states import humanoid_layout, random_state

HZ = 30.0


def heading_task(n=2, velocity="com"):
    return HeadingTask(n, "cpu", HZ, speed_min=1.0, speed_max=1.0, change_interval_min_s=2.0,
                       change_interval_max_s=8.0, max_turn_deg=90.0, reset_heading_range_deg=15.0, reward_scale=2.5,
                       reward_form="vector", velocity=velocity, metric_window_s=1.0, metric_settle_s=1.0)


def state_at(root_xyz, com_vel_xyz, seed=0):
    s = random_state(humanoid_layout(), n=len(root_xyz), seed=seed)
    s.root_pos = torch.tensor(root_xyz, dtype=torch.float32)
    s.com_vel = torch.tensor(com_vel_xyz, dtype=torch.float32)
    return s


def assert_marker(marker: Marker, kind, position, radius, rgba, tip=None):
    assert marker.kind == kind and marker.rgba == rgba
    assert marker.position == pytest.approx(position, abs=1e-5)
    assert marker.radius == pytest.approx(radius)
    if tip is None:
        assert marker.tip is None
    else:
        assert marker.tip == pytest.approx(tip, abs=1e-5)


# ------------------------------------------------------------------ the markers each task returns


def test_marker_refuses_bad_shapes():
    with pytest.raises(ValueError, match="kind"):
        Marker("cube", (0, 0, 0), 0.1, TARGET_RGBA)
    with pytest.raises(ValueError, match="needs tip"):
        Marker("arrow", (0, 0, 0), 0.1, TARGET_RGBA)
    with pytest.raises(ValueError, match="takes no tip"):
        Marker("sphere", (0, 0, 0), 0.1, TARGET_RGBA, tip=(1, 0, 0))
    with pytest.raises(ValueError, match="radius"):
        Marker("disc", (0, 0, 0), 0.0, TARGET_RGBA)


def test_heading_arrow_runs_from_under_the_root_along_d_star_for_a_second_at_v_star():
    task = heading_task()
    task.target_angle = torch.tensor([0.0, math.radians(90.0)])
    task.target_speed = torch.tensor([1.0, 1.2])
    state = state_at([[0.0, 0.0, 0.9], [1.0, 2.0, 1.1]], [[0.0, 0.0, 0.0], [0.5, 1.0, -0.3]])
    (arrow,) = task.goal_markers(state, 1, 0.25)
    z = 0.25 + GROUND_LIFT
    assert_marker(arrow, "arrow", (1.0, 2.0, z), ARROW_RADIUS, DIRECTION_RGBA, tip=(1.0, 2.0 + 1.2 * ARROW_SECONDS, z))
    # The COM moves 1.0 m/s along d* (+y); its x and z parts do not count.
    assert task.goal_caption(state, 1) == "v* 1.20 m/s | along d* 1.00 m/s"
    (arrow,) = task.goal_markers(state, 0, 0.0)
    assert arrow.tip == pytest.approx((ARROW_SECONDS, 0.0, GROUND_LIFT), abs=1e-6)


def test_heading_caption_reads_the_velocity_the_reward_reads():
    task = heading_task(velocity="root")
    task.target_angle, task.target_speed = torch.tensor([math.pi, 0.0]), torch.tensor([0.8, 0.8])
    state = state_at([[0.0, 0.0, 0.9]] * 2, [[9.0, 9.0, 0.0]] * 2)
    state.root_lin_vel = torch.tensor([[-0.6, 0.2, 0.0], [-0.6, 0.2, 0.0]])
    assert task.goal_caption(state, 0) == "v* 0.80 m/s | along d* 0.60 m/s"


def test_traverse_shows_its_heading_goal():
    task = TraverseTask(heading_task())
    task.heading.target_angle = torch.tensor([0.3, -0.4])
    state = state_at([[0.0, 0.0, 0.9], [3.0, -1.0, 0.9]], [[1.0, 0.0, 0.0]] * 2)
    assert task.goal_markers(state, 1, 0.5) == task.heading.goal_markers(state, 1, 0.5)
    assert task.goal_caption(state, 1) == task.heading.goal_caption(state, 1)


def test_strike_target_is_a_sphere_of_the_hit_radius_that_turns_green_when_hit():
    effector = 3
    task = StrikeTask(2, "cpu", effector, torch.tensor([0.5, 0.0, 1.0]), target_spread=0.0, min_height=0.3,
                      hit_radius=0.2, distance_scale=4.0)
    task.target_pos = torch.tensor([[0.5, 0.0, 1.0], [1.0, -0.5, 1.2]])
    state = random_state(humanoid_layout(), n=2)
    state.body_pos[:, effector] = torch.tensor([[0.5, 0.6, 1.0], [1.0, -0.5, 1.3]])
    (target,) = task.goal_markers(state, 1, 0.0)
    assert_marker(target, "sphere", (1.0, -0.5, 1.2), 0.2, TARGET_RGBA)
    assert task.goal_caption(state, 0) == "target 0.60 m away"
    task.reward(state)  # env 1's effector is 0.1 m from its target: a hit
    (target,) = task.goal_markers(state, 1, 0.0)
    assert target.rgba == HIT_RGBA and task.goal_caption(state, 1) == "target 0.10 m away | hit"
    assert task.goal_markers(state, 0, 0.0)[0].rgba == TARGET_RGBA


class BallSim:
    """The part of a simulator the throw task's markers read: the balls' env-local positions."""

    def __init__(self, pos):
        self.pos = torch.tensor(pos, dtype=torch.float32)

    def ball_state(self):
        return self.pos, torch.zeros_like(self.pos)


def throw_task(ball_pos):
    task = ThrowTask(2, "cpu", HZ, ball=Ball(0.037, 0.145), hand=3, hand_com=torch.zeros(3), hold_offset=[0, 0, 0],
                     release_time_s=1.0, release_pos=torch.tensor([0.0, 0.0, 1.5]),
                     release_vel=torch.tensor([6.0, 0.0, 4.0]), reward_form="target", distance_scale=0.25,
                     forward_scale=10.0, target_distance_min=8.0, target_distance_max=12.0, target_angle_deg=10.0,
                     hit_radius=0.5)
    task.sim = BallSim(ball_pos)
    task.target_pos = torch.tensor([[10.0, 1.0, 0.037], [9.0, -2.0, 0.037]])
    return task


def test_throw_shows_the_target_on_the_ground_and_the_ball_where_the_sim_has_it():
    task = throw_task([[0.2, -0.3, 1.4], [9.2, -2.3, 0.037]])
    task.held = torch.tensor([True, False])
    target, ball = task.goal_markers(random_state(humanoid_layout(), n=2), 0, 0.0)
    assert_marker(target, "disc", (10.0, 1.0, GROUND_LIFT), 0.5, TARGET_RGBA)
    assert_marker(ball, "sphere", (0.2, -0.3, 1.4), max(0.037, BALL_MARKER_RADIUS), BALL_RGBA)
    state = random_state(humanoid_layout(), n=2)
    assert task.goal_caption(state, 0) == "ball in hand" and task.goal_caption(state, 1) == "ball in flight"
    # Env 1's ball lands 0.36 m from its target: within hit_radius, the target turns green.
    task.released, task.landed = torch.tensor([False, True]), torch.tensor([False, True])
    task.landing_pos = torch.tensor([[0.0, 0.0, 0.0], [9.2, -2.3, 0.037]])
    target, ball = task.goal_markers(state, 1, 0.0)
    assert target.rgba == HIT_RGBA and ball.position == pytest.approx((9.2, -2.3, 0.037), abs=1e-6)
    assert task.goal_caption(state, 1) == "ball landed 0.36 m from the target"
    task.landing_pos[1] = torch.tensor([8.0, -2.0, 0.037])  # 1 m short: missed
    assert task.goal_markers(state, 1, 0.0)[0].rgba == TARGET_RGBA


def test_tasks_that_show_no_goal_give_nothing():
    from mimic.envs.tasks.skill_selector import SkillSelectorTask

    state = random_state(humanoid_layout(), n=1)
    assert goal_markers(None, state, 0, 0.0) == [] and goal_caption(None, state, 0) is None
    assert not hasattr(SkillSelectorTask, "goal_markers")  # its caption is the requested skill (scripts/replay.py)
    task = heading_task(n=1)
    assert goal_markers(task, state, 0, 0.0) == task.goal_markers(state, 0, 0.0)


# ------------------------------------------------------------------ what the env hands a video


def test_env_markers_are_env_local_on_the_terrain_under_the_root():
    from mimic.envs.factory import make_env
    from tests.env_config import compose_config

    env = make_env(compose_config("terrain=stairs", "task=traverse", "terrain.cell=0.1", "terrain.strips=3",
                                  "terrain.strip_length=14.0", "terrain.strip_width=2.0"), num_envs=3)
    env.reset()
    state = env.sim.get_state()
    for env_id in range(3):
        (arrow,) = env.goal_markers(env_id)
        root = state.root_pos[env_id]
        ground = float(env.terrain.height(root[None, None, :2], torch.tensor([env_id]))[0, 0])
        assert arrow.position == pytest.approx((float(root[0]), float(root[1]), ground + GROUND_LIFT), abs=1e-5)
    assert env.goal_caption(0).startswith("v* ")
    env.close()

    plain = make_env(compose_config(), num_envs=1)
    plain.reset()
    assert plain.goal_markers(0) == [] and plain.goal_caption(0) is None
    plain.close()


# ------------------------------------------------------------------ scripts/replay.py draws them


TINY = ["env.num_envs=2", "train.steps_per_env=4", "train.max_iterations=1", "train.eval_every=0",
        "algo.actor_hidden=[16]", "algo.critic_hidden=[16]", "algo.num_epochs=1", "algo.num_minibatches=1"]


def direction_pixels(img: np.ndarray) -> np.ndarray:
    """Mask of the d* arrow's magenta (red and blue high, green low: nothing else in the shot)."""
    r, g, b = (img[..., i].astype(int) for i in range(3))
    return (r > 140) & (b > 140) & (g < 110)


def target_pixels(img: np.ndarray) -> np.ndarray:
    """Mask of a target's red or (once hit) green: one channel far above the other two."""
    r, g, b = (img[..., i].astype(int) for i in range(3))
    red = (r > 160) & (r - g > 100) & (r - b > 100)
    green = (g > 140) & (g - r > 80) & (g - b > 60)
    return red | green


@pytest.mark.parametrize("task, overrides, pixels", [("heading", ["task=heading"], direction_pixels),
                                                     ("strike", ["task=strike", "skill=spinkick"], target_pixels)])
def test_replay_draws_the_goal(task, overrides, pixels, tmp_path, monkeypatch):
    from mimic.commands.replay import replay
    from mimic.envs.mimic_env import MimicEnv
    from tests.tiny_run import write_run

    run = write_run(tmp_path / task, *TINY, *overrides, train=True)
    args = [f"run={run}", "seconds=0.3", "backend=matplotlib"]
    shown = replay([*args, f"out={tmp_path / 'goal.mp4'}"])
    monkeypatch.setattr(MimicEnv, "goal_markers", lambda self, env_id=0: [])
    hidden = replay([*args, f"out={tmp_path / 'none.mp4'}"])
    assert shown["frames"] == hidden["frames"] == shown["episode_length"] + 1 and shown["nr"] == hidden["nr"]
    with_goal, without = iio.imread(tmp_path / "goal.mp4"), iio.imread(tmp_path / "none.mp4")
    assert with_goal.shape == without.shape == (shown["frames"], 480, 640, 3)
    for a, b in zip(with_goal, without):
        drawn = pixels(a) & ~pixels(b)
        assert drawn.sum() > 100  # the goal's own colour, where the video without markers has none
        assert pixels(b).sum() < 20
