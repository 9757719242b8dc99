"""Target-heading task: reward and goal observation against hand-computed values, goal dynamics (timing,
determinism, partial resets), metrics, and the task inside a real MimicEnv built from ``task=heading``."""

import math

import pytest
import torch
from omegaconf import OmegaConf

from mimic import CONF_DIR
from mimic.config import TaskCfg, typed_section
from mimic.envs.tasks.heading import HeadingTask, heading_reward, planar_heading_metrics
from mimic.errors import ConfigError
from mimic.motion.rotations import heading_angle, quat_mul
from tests.character_states import axis_angle, humanoid_layout, move_whole_character, random_state

HZ = 30.0


def make_task(n=4, **overrides):
    """The paper's reward on the root's velocity unless overridden (the hand values below are written for it)."""
    params = dict(speed_min=1.0, speed_max=1.0, change_interval_min_s=2.0, change_interval_max_s=8.0,
                  max_turn_deg=90.0, reset_heading_range_deg=15.0, reward_scale=2.5, reward_form="paper",
                  velocity="root", metric_window_s=1.0, metric_settle_s=1.0)
    params.update(overrides)
    return HeadingTask(n, "cpu", HZ, **params)


def state_with_root_velocity(velocity_xy, n=None, seed=0):
    """A random character whose root COM moves with the given planar velocities [N, 2] (plus some vertical)."""
    velocity_xy = torch.as_tensor(velocity_xy, dtype=torch.float32)
    s = random_state(humanoid_layout(), n=velocity_xy.shape[0], seed=seed)
    s.root_lin_vel = torch.cat([velocity_xy, torch.full_like(velocity_xy[:, :1], -0.7)], dim=-1)
    return s


def set_goal(task, angle_deg, speed):
    task.target_angle = torch.deg2rad(torch.as_tensor(angle_deg, dtype=torch.float32))
    task.target_speed = torch.as_tensor(speed, dtype=torch.float32)


# ---------------------------------------------------------------------------------------------- reward
def test_reward_hand_values():
    v_star, theta = 1.1, math.radians(40.0)
    d = torch.tensor([math.cos(theta), math.sin(theta)])
    perp = torch.tensor([-d[1], d[0]])
    velocities = torch.stack([v_star * d, 0.5 * v_star * d, 1.3 * perp, 1.8 * v_star * d, -0.4 * d])
    task = make_task(n=5)
    set_goal(task, [40.0] * 5, [v_star] * 5)
    r = task.reward(state_with_root_velocity(velocities))
    expected = torch.tensor([
        1.0,  # exactly v* along d*
        math.exp(-2.5 * (0.5 * v_star) ** 2),  # half speed
        math.exp(-2.5 * v_star**2),  # perpendicular: no progress, whatever the speed across
        1.0,  # faster than v* is not penalized
        math.exp(-2.5 * (v_star + 0.4) ** 2),  # backwards
    ])
    torch.testing.assert_close(r, expected, atol=1e-6, rtol=1e-6)


def test_vector_reward_hand_values_on_the_com_velocity():
    v_star, theta = 1.1, math.radians(40.0)
    d = torch.tensor([math.cos(theta), math.sin(theta)])
    perp = torch.tensor([-d[1], d[0]])
    ten = math.radians(10.0)
    off_by_ten = v_star * torch.tensor([math.cos(theta + ten), math.sin(theta + ten)])
    velocities = torch.stack([v_star * d, 0.5 * v_star * d, 1.3 * perp, 1.8 * v_star * d, off_by_ten])
    task = make_task(n=5, reward_form="vector", velocity="com")
    set_goal(task, [40.0] * 5, [v_star] * 5)
    s = state_with_root_velocity(torch.zeros(5, 2))  # the root stands still: only the COM's velocity counts
    s.com_vel = torch.cat([velocities, torch.full((5, 1), 3.0)], dim=-1)
    r = task.reward(s)
    expected = torch.tensor([
        1.0,
        math.exp(-2.5 * (0.5 * v_star) ** 2),
        math.exp(-2.5 * (1.3**2 + v_star**2)),  # sideways: the whole velocity error
        math.exp(-2.5 * (0.8 * v_star) ** 2),  # faster than v* costs as slower does
        math.exp(-2.5 * (2 * v_star * math.sin(ten / 2)) ** 2),  # 10 deg off at v*: chord length
    ])
    torch.testing.assert_close(r, expected, atol=1e-6, rtol=1e-6)
    assert float(r[4]) < 0.93  # a 10 deg error is worth turning for


def test_reward_ignores_vertical_velocity_and_uses_scale():
    vel = torch.tensor([[0.0, 0.3, 5.0], [0.0, 0.3, -5.0]])
    r = heading_reward(vel, torch.full((2,), math.pi / 2), torch.full((2,), 1.0), scale=4.0)
    torch.testing.assert_close(r, torch.full((2,), math.exp(-4.0 * 0.7**2)))


# ---------------------------------------------------------------------------------------------- observation
def test_goal_observation_hand_values():
    # Character heading 30 deg (with some pitch that must not matter), target 120 deg: d* is at +90 deg, i.e.
    # to the character's left; target -150 deg is straight behind.
    yaw, pitch = axis_angle([0, 0, 1], math.radians(30.0)), axis_angle([0, 1, 0], 0.4)
    s = state_with_root_velocity(torch.zeros(2, 2))
    s.root_rot = quat_mul(yaw, pitch).expand(2, 4).clone()
    task = make_task(n=2)
    set_goal(task, [120.0, -150.0], [1.05, 0.95])
    obs = task.observe(s)
    torch.testing.assert_close(obs, torch.tensor([[0.0, 1.0, 1.05], [-1.0, 0.0, 0.95]]), atol=1e-5, rtol=0)
    assert task.goal_dim == obs.shape[1] == 3


def test_goal_observation_reward_and_metrics_invariant_to_scene_yaw():
    task = make_task(n=6, speed_min=0.8, speed_max=1.2)
    s = random_state(humanoid_layout(), n=6, seed=3)
    task.reset(torch.arange(6), s, torch.Generator().manual_seed(1))
    def metrics(state):
        return planar_heading_metrics(state.root_lin_vel, state.root_rot, task.target_angle, task.target_speed)

    before = (task.observe(s), task.reward(s), metrics(s))
    psi = 2.3
    turned = move_whole_character(s, axis_angle([0, 0, 1], psi), torch.tensor([4.0, -2.0, 0.0]))
    task.target_angle = task.target_angle + psi
    after = (task.observe(turned), task.reward(turned), metrics(turned))
    torch.testing.assert_close(after[0], before[0], atol=1e-5, rtol=0)
    torch.testing.assert_close(after[1], before[1], atol=1e-5, rtol=0)
    for key in before[2]:
        torch.testing.assert_close(after[2][key], before[2][key], atol=1e-3, rtol=0)


# ---------------------------------------------------------------------------------------------- metrics
def test_metrics_hand_values():
    target = torch.deg2rad(torch.full((4,), 10.0))
    speed = 0.8
    angles = torch.deg2rad(torch.tensor([10.0 + 45.0, 10.0 - 30.0, 10.0 + 180.0, 10.0]))
    vel = speed * torch.stack([torch.cos(angles), torch.sin(angles)], -1)
    vel[3] = 0.0  # standing: the error falls back to the facing direction
    s = state_with_root_velocity(vel)
    s.root_rot[3] = axis_angle([0, 0, 1], math.radians(-60.0))
    m = planar_heading_metrics(vel, s.root_rot, target, torch.full((4,), 0.7))
    assert set(m) == set(HeadingTask.metric_names)
    torch.testing.assert_close(m["heading_error_deg"], torch.tensor([45.0, 30.0, 180.0, 70.0]), atol=1e-3, rtol=0)
    c45, c30 = math.cos(math.radians(45)), math.cos(math.radians(30))
    torch.testing.assert_close(m["speed"], torch.tensor([speed * c45, speed * c30, -speed, 0.0]), atol=1e-5, rtol=0)
    torch.testing.assert_close(m["speed_error"], torch.tensor([abs(speed * c45 - 0.7), abs(speed * c30 - 0.7),
                                                               speed + 0.7, 0.7]), atol=1e-5, rtol=0)


def test_task_metrics_use_the_mean_velocity_of_the_window_once_settled():
    # Two envs walk at 1 m/s along +x while swaying +-0.3 m/s sideways (instantaneously up to 17 deg off their
    # path); d* is +x for env 0 and 20 deg off for env 1. The window's mean velocity sees the path, not the sway.
    task = make_task(n=2, change_interval_min_s=100.0, change_interval_max_s=100.0, metric_window_s=0.5,
                     metric_settle_s=1.0)
    s = state_with_root_velocity(torch.zeros(2, 2))
    task.reset(torch.arange(2), s, torch.Generator().manual_seed(0))
    set_goal(task, [0.0, 20.0], [1.0, 1.0])
    rng = torch.Generator().manual_seed(1)
    dt, period = 1.0 / HZ, 0.5  # the sway's period is the window: it averages out exactly
    for k in range(45):
        t = (k + 1) * dt
        sway = 0.3 * period / (2 * math.pi) * (1 - math.cos(2 * math.pi * t / period))
        s.com_pos = torch.tensor([[t, sway, 0.9], [t, sway, 0.9]])
        task.step(s, rng)
        m = task.metrics(s)
        if k + 1 < 30:  # less than metric_settle_s since the reset
            assert bool(torch.isnan(m["heading_error_deg"]).all()) and bool(torch.isnan(m["speed"]).all())
        else:
            torch.testing.assert_close(m["heading_error_deg"], torch.tensor([0.0, 20.0]), atol=1e-3, rtol=0)
            torch.testing.assert_close(m["speed"], torch.tensor([1.0, math.cos(math.radians(20.0))]), atol=1e-5,
                                       rtol=0)


def test_task_metrics_are_nan_again_right_after_a_direction_change():
    task = make_task(n=1, change_interval_min_s=1.5, change_interval_max_s=1.5, metric_window_s=0.5,
                     metric_settle_s=1.0)
    s = state_with_root_velocity(torch.zeros(1, 2))
    task.reset(torch.arange(1), s, torch.Generator().manual_seed(0))
    rng = torch.Generator().manual_seed(1)
    valid = []
    for k in range(100):
        s.com_pos = torch.tensor([[(k + 1) / HZ, 0.0, 0.9]])
        task.step(s, rng)
        valid.append(bool(torch.isfinite(task.metrics(s)["speed"]).all()))
    # changes at steps 45 and 90; valid from 30 steps after the reset and after each change
    assert [k + 1 for k, v in enumerate(valid) if v] == [*range(30, 45), *range(75, 90)]


# ---------------------------------------------------------------------------------------------- dynamics
def test_reset_starts_at_the_reference_heading_within_range():
    n = 64
    ref = random_state(humanoid_layout(), n=n, seed=11)
    exact = make_task(n=n, reset_heading_range_deg=0.0)
    exact.reset(torch.arange(n), ref, torch.Generator().manual_seed(0))
    torch.testing.assert_close(exact.target_angle, heading_angle(ref.root_rot), atol=1e-6, rtol=0)

    task = make_task(n=n, reset_heading_range_deg=15.0, speed_min=0.9, speed_max=1.1)
    task.reset(torch.arange(n), ref, torch.Generator().manual_seed(0))
    off = torch.rad2deg(torch.atan2(torch.sin(task.target_angle - heading_angle(ref.root_rot)),
                                    torch.cos(task.target_angle - heading_angle(ref.root_rot))))
    assert float(off.abs().max()) <= 15.0 + 1e-4 and float(off.abs().max()) > 5.0  # spread, not all zero
    assert float(task.target_speed.min()) >= 0.9 and float(task.target_speed.max()) <= 1.1
    assert float(task.target_speed.std()) > 0.01
    assert int(task.steps_to_change.min()) >= 60 and int(task.steps_to_change.max()) <= 240


def test_reset_touches_only_the_given_envs():
    n = 8
    rng = torch.Generator().manual_seed(4)
    task = make_task(n=n, speed_min=0.9, speed_max=1.1)
    task.reset(torch.arange(n), random_state(humanoid_layout(), n=n, seed=1), rng)
    s = random_state(humanoid_layout(), n=n, seed=2)
    for _ in range(17):
        task.step(s, rng)
    snapshot = (task.target_angle.clone(), task.target_speed.clone(), task.steps_to_change.clone())
    ids = torch.tensor([1, 6])
    ref = random_state(humanoid_layout(), n=2, seed=9)
    task.reset(ids, ref, rng)
    others = torch.ones(n, dtype=torch.bool)
    others[ids] = False
    for now, then in zip((task.target_angle, task.target_speed, task.steps_to_change), snapshot):
        assert torch.equal(now[others], then[others])
        assert not torch.equal(now[ids], then[ids])
    off = torch.atan2(torch.sin(task.target_angle[ids] - heading_angle(ref.root_rot)),
                      torch.cos(task.target_angle[ids] - heading_angle(ref.root_rot)))
    assert float(off.abs().max()) <= math.radians(15.0) + 1e-5
    kept = task.target_angle.clone()
    task.reset(torch.zeros(0, dtype=torch.long), ref.index(slice(0, 0)), rng)  # an empty reset is a no-op
    assert torch.equal(task.target_angle, kept)


def run_changes(task, steps, seed):
    """Step a freshly reset task; return the [steps + 1, N] angles and speeds (row 0: after reset)."""
    n = task.num_envs
    rng = torch.Generator().manual_seed(seed)
    s = random_state(humanoid_layout(), n=n, seed=0)
    task.reset(torch.arange(n), s, rng)
    angles, speeds = [task.target_angle.clone()], [task.target_speed.clone()]
    for _ in range(steps):
        task.step(s, rng)
        angles.append(task.target_angle.clone())
        speeds.append(task.target_speed.clone())
    return torch.stack(angles), torch.stack(speeds)


def test_fixed_interval_changes_exactly_every_interval():
    task = make_task(n=3, change_interval_min_s=1.0, change_interval_max_s=1.0, speed_min=0.9, speed_max=1.1)
    angles, speeds = run_changes(task, 95, seed=0)
    changed = (angles[1:] != angles[:-1]).any(1)
    step_numbers = (changed.nonzero().squeeze(-1) + 1).tolist()
    assert step_numbers == [30, 60, 90]  # 1 s at 30 Hz
    assert bool((angles[1:] != angles[:-1])[torch.tensor(step_numbers) - 1].all())  # every env turned
    assert torch.equal((speeds[1:] != speeds[:-1]).any(1), changed)


def test_random_intervals_and_turns_stay_in_range_and_are_deterministic():
    n, steps = 16, 1200
    task = make_task(n=n, max_turn_deg=90.0)
    angles, _ = run_changes(task, steps, seed=21)
    changes = angles[1:] != angles[:-1]
    assert int(changes.sum()) > n * 4  # 40 s at one change every ~5 s
    for env in range(n):
        times = (changes[:, env].nonzero().squeeze(-1) + 1)
        gaps = torch.diff(torch.cat([torch.zeros(1, dtype=torch.long), times]))
        assert int(gaps.min()) >= 60 and int(gaps.max()) <= 240  # 2 s .. 8 s
        turns = torch.atan2(torch.sin(angles[times, env] - angles[times - 1, env]),
                            torch.cos(angles[times, env] - angles[times - 1, env]))
        assert float(turns.abs().max()) <= math.radians(90.0) + 1e-5
    again, _ = run_changes(make_task(n=n, max_turn_deg=90.0), steps, seed=21)
    other, _ = run_changes(make_task(n=n, max_turn_deg=90.0), steps, seed=22)
    assert torch.equal(angles, again)
    assert not torch.equal(angles, other)
    assert float(angles.abs().max()) <= math.pi + 1e-6


def test_bad_parameters_are_rejected():
    with pytest.raises(ValueError, match="speed_min"):
        make_task(speed_min=1.2, speed_max=1.0)
    with pytest.raises(ValueError, match="change_interval"):
        make_task(change_interval_min_s=0.0)
    with pytest.raises(ValueError, match="metric_window_s"):
        make_task(metric_window_s=2.0, metric_settle_s=1.0)
    # Missing keys and values out of bounds are the schema's to refuse (mimic.config.HeadingTaskCfg).
    with pytest.raises(ConfigError, match=r"task\.speed_max: missing"):
        typed_section({"name": "heading", "speed_min": 1.0}, TaskCfg, "task")
    with pytest.raises(ConfigError, match=r"task\.max_turn_deg=-1\.0 is not allowed: must be >= 0"):
        typed_section(OmegaConf.merge(OmegaConf.load(CONF_DIR / "task" / "heading.yaml").task, {"max_turn_deg": -1}),
                      TaskCfg, "task")
    with pytest.raises(ConfigError, match=r"task\.reward_form='cosine' is not allowed"):
        typed_section(OmegaConf.merge(OmegaConf.load(CONF_DIR / "task" / "heading.yaml").task,
                                      {"reward_form": "cosine"}), TaskCfg, "task")


# ---------------------------------------------------------------------------------------------- in the env
@pytest.fixture(scope="module")
def heading_env():
    from mimic.envs.factory import make_env
    from tests.env_config import compose_config

    return make_env(compose_config("task=heading"), num_envs=4)


def test_env_with_heading_task(heading_env):
    from mimic.envs.rewards import task_mix

    env = heading_env
    assert isinstance(env.task, HeadingTask) and env.task_weights == (0.7, 0.3)
    td = env.reset()
    assert td["observation"].shape == (4, 197 + 36 + 3)  # paper state, reference action, goal last
    goal = td["observation"][:, -3:]
    torch.testing.assert_close(goal[:, :2].norm(dim=-1), torch.ones(4))
    clip_speed = float(env.library.mean_planar_speed.mean())  # speed_reference: clip
    assert 0.9 < clip_speed < 1.1
    assert float(goal[:, 2].min()) >= 0.9 * clip_speed - 1e-5 and float(goal[:, 2].max()) <= 1.1 * clip_speed + 1e-5
    # At reset d* is within 15 deg of the reference heading, which the character starts in.
    assert float(goal[:, 0].min()) >= math.cos(math.radians(15.0)) - 1e-5
    gen = torch.Generator().manual_seed(0)
    for _ in range(5):  # shorter than the 2 s minimum hold: the goal the reward used is still the current one
        td["action"] = torch.rand(4, 36, generator=gen) * 2 - 1
        out = env.step(td)["next"]
        r = out["reward"].view(-1)
        assert bool(torch.isfinite(r).all()) and float(r.min()) >= 0.0 and float(r.max()) <= 1.0
        state = env.sim.get_state()
        r_imitation, terms = env.imitation_reward(state, env.reference_state())
        torch.testing.assert_close(r, task_mix(r_imitation, env.task.reward(state), 0.7, 0.3))
        # The step reports every term, the imitation total and the task reward (mimic.algos.step_info logs them).
        logged = {name: value.view(-1) for name, value in out["reward_terms"].items()}
        torch.testing.assert_close(logged, {**terms, "imitation": r_imitation, "task": env.task.reward(state)})
        assert out["observation"].shape == (4, 236) and bool(torch.isfinite(out["observation"]).all())
        td = out.clone()


def test_env_resume_state_carries_the_task_goals(heading_env):
    env = heading_env
    td = env.reset()
    gen = torch.Generator().manual_seed(1)
    for _ in range(3):
        td["action"] = torch.rand(4, 36, generator=gen) * 2 - 1
        td = env.step(td)["next"].clone()
    saved = env.get_resume_state()
    goals = {key: saved[f"task.{key}"].clone() for key in ("target_angle", "target_speed", "steps_to_change")}
    set_goal(env.task, [10.0, 20.0, 30.0, 40.0], [0.5, 0.5, 0.5, 0.5])  # what a fresh env would hold instead
    env.task.steps_to_change = torch.full((4,), 7)
    env.set_resume_state(saved)
    for key, value in goals.items():
        assert torch.equal(getattr(env.task, key), value), key
    wrong = dict(saved, **{"task.steps_to_change": torch.zeros(3, dtype=torch.long),
                           "task.target_angle": torch.zeros(4)})
    with pytest.raises(ValueError, match="steps_to_change"):
        env.set_resume_state(wrong)
    assert torch.equal(env.task.target_angle, goals["target_angle"])  # nothing changed before the error


def test_goal_response_probe_walks_a_heading_run(tmp_path):
    """scripts/probe_heading.py --run: per fixed d* offset, the direction walked, from a (here untrained) run."""
    import functools

    from mimic.algos.trainer import Trainer
    from mimic.commands import probe_heading as probe
    from mimic.config import compose_config
    from mimic.envs.factory import make_env

    cfg = compose_config("task=heading", "env.num_envs=2", "algo.actor_hidden=[16,16]", "algo.critic_hidden=[16,16]",
                         "train.max_iterations=1", "train.steps_per_env=4", "train.eval_every=0",
                         f"run_dir={tmp_path / 'run'}")
    trainer = Trainer(cfg, functools.partial(make_env, cfg), run_dir=tmp_path / "run", progress=False)
    trainer.run()
    trainer.close()
    rows = probe.goal_response(str(tmp_path / "run"), [0.0, 45.0], seconds=2.5, trials=2)
    assert [r["offset"] for r in rows] == [0.0, 45.0]
    for row in rows:
        assert set(row) == {"offset", "walked", "spread", "speed_along", "fell"}
        assert -180.0 <= row["walked"] <= 180.0 and 0.0 <= row["fell"] <= 1.0
        assert all(math.isfinite(v) for v in row.values())
