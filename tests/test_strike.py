"""Strike task: reward and goal observation against hand-computed values, the hit flag's persistence, target
placement, the clip's strike point, and the task inside a real MimicEnv built from ``task=strike``."""

import math

import pytest
import torch

from mimic.envs.tasks.strike import StrikeTask, clip_strike_point, strike_goal_observation, strike_reward
from tests.character_states import axis_angle, humanoid_layout, random_state

EFFECTOR = 3


def make_task(n=4, center=(0.5, 0.0, 1.0), **overrides):
    params = dict(target_spread=0.4, min_height=0.3, hit_radius=0.2, distance_scale=4.0)
    params.update(overrides)
    return StrikeTask(n, "cpu", EFFECTOR, torch.tensor(center), **params)


def state_with_effector_at(points):
    points = torch.as_tensor(points, dtype=torch.float32)
    s = random_state(humanoid_layout(), n=points.shape[0], seed=0)
    s.body_pos[:, EFFECTOR] = points
    return s


def test_reward_hand_values():
    effector = torch.tensor([[0.0, 0.0, 1.0], [0.3, 0.4, 1.0], [0.0, 0.0, 0.0]])
    target = torch.tensor([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [0.0, 0.0, 1.0]])
    hit = torch.tensor([False, False, True])
    r = strike_reward(effector, target, hit, distance_scale=4.0)
    torch.testing.assert_close(r, torch.tensor([1.0, math.exp(-4.0 * 0.25), 1.0]))


def test_goal_observation_is_in_the_heading_frame():
    s = random_state(humanoid_layout(), n=2, seed=1)
    s.root_pos = torch.tensor([[1.0, 2.0, 0.9], [0.0, 0.0, 0.9]])
    s.root_rot = axis_angle([0, 0, 1], math.radians(90.0)).expand(2, 4).clone()  # facing +y
    target = torch.tensor([[1.0, 3.0, 1.4], [-0.5, 0.0, 0.4]])
    obs = strike_goal_observation(s, target, torch.tensor([False, True]))
    # 1 m ahead and 0.5 up; 0.5 m along -x is the character's left when it faces +y
    torch.testing.assert_close(obs, torch.tensor([[1.0, 0.0, 0.5, 0.0], [0.0, 0.5, -0.5, 1.0]]), atol=1e-5,
                               rtol=0)


def test_hit_persists_and_the_closest_approach_is_kept():
    task = make_task(n=1, target_spread=0.0)
    task.reset(torch.arange(1), random_state(humanoid_layout(), n=1), torch.Generator().manual_seed(0))
    target = task.target_pos[0]
    rewards, hits = [], []
    for offset in (0.5, 0.15, 0.9):  # far, within hit_radius, far again
        s = state_with_effector_at((target + torch.tensor([offset, 0.0, 0.0]))[None])
        rewards.append(float(task.reward(s)))
        hits.append(float(task.metrics(s)["target_hit"]))
    assert rewards[0] == pytest.approx(math.exp(-4.0 * 0.25)) and rewards[1:] == [1.0, 1.0]
    assert hits == [0.0, 1.0, 1.0]
    assert float(task.metrics(s)["strike_distance"]) == pytest.approx(0.15, abs=1e-6)
    task.reset(torch.arange(1), random_state(humanoid_layout(), n=1), torch.Generator().manual_seed(0))
    assert not bool(task.hit.any()) and math.isinf(float(task.closest))


def test_targets_lie_in_the_ball_above_min_height_and_resets_touch_only_their_envs():
    n = 512
    task = make_task(n=n, center=(0.5, 0.0, 0.5), target_spread=0.4, min_height=0.3)
    rng = torch.Generator().manual_seed(3)
    task.reset(torch.arange(n), random_state(humanoid_layout(), n=n), rng)
    offset = task.target_pos - torch.tensor([0.5, 0.0, 0.5])
    lifted = task.target_pos[:, 2] == 0.3
    assert float(offset[~lifted].norm(dim=-1).max()) <= 0.4 + 1e-5
    assert float(offset.norm(dim=-1).mean()) > 0.2  # spread through the ball, not at its centre
    assert float(task.target_pos[:, 2].min()) >= 0.3 - 1e-6 and bool(lifted.any())
    before = task.target_pos.clone()
    task.hit[:] = True
    ids = torch.tensor([2, 7])
    task.reset(ids, random_state(humanoid_layout(), n=2), rng)
    others = torch.ones(n, dtype=torch.bool)
    others[ids] = False
    assert torch.equal(task.target_pos[others], before[others]) and bool(task.hit[others].all())
    assert not torch.equal(task.target_pos[ids], before[ids]) and not bool(task.hit[ids].any())


def test_bad_parameters_are_rejected_by_the_schema():
    from omegaconf import OmegaConf

    from mimic import CONF_DIR
    from mimic.config import TaskCfg, typed_section
    from mimic.errors import ConfigError

    with pytest.raises(ConfigError, match=r"task\.hit_radius: missing"):
        typed_section({"name": "strike", "effector": "right_ankle"}, TaskCfg, "task")
    strike = OmegaConf.load(CONF_DIR / "task" / "strike.yaml").task
    with pytest.raises(ConfigError, match=r"task\.hit_radius=0\.0 is not allowed: must be > 0"):
        typed_section(OmegaConf.merge(strike, {"hit_radius": 0.0}), TaskCfg, "task")


# ---------------------------------------------------------------------------------------------- in the env
@pytest.fixture(scope="module")
def strike_env():
    from mimic.envs.factory import make_env
    from tests.env_config import compose_config

    return make_env(compose_config("skill=spinkick", "task=strike"), num_envs=4)


def test_clip_strike_point_is_the_effector_at_its_fastest(strike_env):
    lib, effector = strike_env.library, strike_env.character.body_index("right_ankle")
    point, time = clip_strike_point(lib, effector)
    times = torch.linspace(0.0, float(lib.durations[0]), 512, dtype=torch.float64)
    ref = lib.sample(torch.zeros(512, dtype=torch.long), times)
    speed = ref.body_lin_vel[:, effector].norm(dim=-1)
    assert time == pytest.approx(float(times[int(speed.argmax())]))
    torch.testing.assert_close(point, ref.body_pos[int(speed.argmax()), effector], atol=1e-5, rtol=0)
    torch.testing.assert_close(strike_env.task.center, point)
    with pytest.raises(ValueError, match="strike_time_s"):
        clip_strike_point(lib, effector, strike_time_s=99.0)


def test_env_with_strike_task(strike_env):
    from mimic.envs.rewards import task_mix

    env = strike_env
    assert isinstance(env.task, StrikeTask) and env.final_metric_names == ("target_hit", "strike_distance")
    td = env.reset()
    assert td["observation"].shape == (4, 197 + 36 + 4)
    gen = torch.Generator().manual_seed(0)
    for _ in range(4):
        td["action"] = torch.rand(4, 36, generator=gen) * 0.2 - 0.1
        out = env.step(td)["next"]
        state = env.sim.get_state()
        r_imitation, _ = env.imitation_reward(state, env.reference_state())
        r_task = strike_reward(state.body_pos[:, env.task.effector], env.task.target_pos, env.task.hit, 4.0)
        torch.testing.assert_close(out["reward"].view(-1), task_mix(r_imitation, r_task, 0.7, 0.3))
        torch.testing.assert_close(out["observation"][:, -4:], strike_goal_observation(state, env.task.target_pos,
                                                                                         env.task.hit))
        td = out.clone()
    saved = env.get_resume_state()
    kept = env.task.target_pos.clone()
    env.task.target_pos.zero_()
    env.set_resume_state(saved)
    assert torch.equal(env.task.target_pos, kept)


def test_evaluation_reads_the_hit_flag_at_the_episode_end():
    from mimic.algos.evaluate import evaluate
    from mimic.envs.factory import make_env
    from tests.env_config import compose_config

    env = make_env(compose_config("skill=spinkick", "task=strike"), num_envs=4, eval_mode=True)  # clip-start episodes
    calls = []

    def policy(td):
        # From the third step on, envs 0 and 1 get their target on the effector (hit at once), 2 and 3 far off:
        # a hit rate of 0.5, where an average over the steps would give less.
        calls.append(1)
        if len(calls) == 3:
            effector = env.sim.get_state().body_pos[:, env.task.effector]
            env.task.target_pos[:2] = effector[:2]
            env.task.target_pos[2:] = effector[2:] + torch.tensor([10.0, 0.0, 0.0])
        td["action"] = torch.zeros(td.batch_size + (36,))
        return td

    metrics = evaluate(policy, env, horizon=8)
    assert metrics["episode_length"] == 8.0
    assert metrics["target_hit"] == 0.5
    assert 0.0 <= metrics["strike_distance"] < 5.0
