"""Skill selector (DeepMimic sec. 8): the one-hot goal, switches at the configured times (and by the user), the env's
clip following the request (phase 0 or the matching phase), the reward imitating the requested clip, a non-looping
clip restarting instead of ending the episode, and the configs it refuses."""

import pytest
import torch
from tensordict import TensorDict

from mimic.envs.factory import make_env
from mimic.envs.tasks.skill_selector import SkillSelectorTask, skill_one_hot, switched_clip_times
from mimic.errors import ConfigError
from tests.env_config import compose_config

HZ = 30.0
SKILLS = ("walk", "run", "jump", "kick")


def make_task(n=3, low=1.0, high=1.0, phase="start"):
    return SkillSelectorTask(n, "cpu", HZ, SKILLS, switch_interval_min_s=low, switch_interval_max_s=high,
                             switch_phase=phase)


def test_one_hot_goal_hand_values():
    torch.testing.assert_close(skill_one_hot(torch.tensor([2, 0, 3]), 4),
                               torch.tensor([[0.0, 0, 1, 0], [1, 0, 0, 0], [0, 0, 0, 1]]))
    task = make_task()
    task.request(torch.arange(3), torch.tensor([3, 1, 1]))
    goal = task.observe(None)
    assert goal.shape == (3, task.goal_dim) and task.goal_dim == 4
    torch.testing.assert_close(goal, torch.tensor([[0.0, 0, 0, 1], [0, 1, 0, 0], [0, 1, 0, 0]]))


def test_switch_phase_hand_values():
    old_phase = torch.tensor([0.25, 0.5])
    durations = torch.tensor([0.8, 1.267], dtype=torch.float64)
    torch.testing.assert_close(switched_clip_times("match", old_phase, durations),
                               torch.tensor([0.2, 0.6335], dtype=torch.float64))
    torch.testing.assert_close(switched_clip_times("start", old_phase, durations), torch.zeros(2, dtype=torch.float64))


def test_switches_exactly_at_the_configured_interval_to_another_skill():
    task = make_task(n=3, low=1.0, high=1.0)  # every 30 steps
    rng = torch.Generator().manual_seed(0)
    task.request(torch.arange(3), torch.tensor([0, 1, 2]))
    task.reset(torch.arange(3), None, rng)
    history = []
    for _ in range(90):
        task.step(None, rng)
        history.append(task.requested.clone())
    history = torch.stack(history)  # [90, 3]
    changed = (history[1:] != history[:-1]).nonzero()[:, 0] + 1  # step indices (0-based) where it changed
    assert sorted(set(changed.tolist())) == [29, 59, 89]  # at the 30th, 60th and 90th step
    assert (history[28] == torch.tensor([0, 1, 2])).all()
    assert (history[29] != history[28]).all() and (history[59] != history[58]).all()  # always to another skill


def test_random_intervals_stay_in_range_and_repeat_with_the_seed():
    def run(seed):
        task = make_task(n=64, low=2.0, high=4.0)
        rng = torch.Generator().manual_seed(seed)
        task.reset(torch.arange(64), None, rng)
        holds = []
        last = torch.zeros(64, dtype=torch.long)
        for step in range(1, 400):
            before = task.requested.clone()
            task.step(None, rng)
            switched = task.requested != before
            holds += (step - last[switched]).tolist()
            last[switched] = step
        return holds, task.requested.clone()

    holds, final = run(5)
    later = holds[64:]  # the first hold of each env started at its reset
    assert min(later) >= 60 and max(later) <= 120 and len(set(later)) > 20
    assert run(5)[1].tolist() == final.tolist()


def test_null_intervals_leave_the_request_to_the_user():
    task = make_task(low=None, high=None)
    task.request(torch.tensor([1]), 3)
    for _ in range(500):
        task.step(None, torch.Generator())
    assert task.requested.tolist() == [0, 3, 0]


def test_bad_selectors_are_refused():
    with pytest.raises(ConfigError, match="at least two"):
        SkillSelectorTask(1, "cpu", HZ, ("walk",), switch_interval_min_s=1.0, switch_interval_max_s=1.0,
                          switch_phase="start")
    with pytest.raises(ConfigError, match="both null"):
        make_task(low=1.0, high=None)
    with pytest.raises(ConfigError, match="min_s <= "):
        make_task(low=3.0, high=1.0)
    with pytest.raises(ConfigError, match="switch_phase"):
        make_task(phase="middle")
    with pytest.raises(ConfigError, match="reward.terms.root.*include_root_rotation=true"):
        make_env(compose_config("skill=walk_run_jump_kick", "task=skill_selector", "reward=deepmimic_release",
                                "reward.terms.com.frame=heading"), num_envs=1)
    with pytest.raises(ConfigError, match="com.frame=world"):
        make_env(compose_config("skill=walk_run_jump_kick", "task=skill_selector", "reward.terms.com.frame=world"),
                 num_envs=1)
    with pytest.raises(ConfigError, match="clip_reward"):
        make_env(compose_config("skill=walk_turns", "task=skill_selector"), num_envs=1)


# ------------------------------------------------------------------------------------------------- in the env
@pytest.fixture(scope="module")
def selector_env():
    env = make_env(compose_config("skill=walk_run_jump_kick", "task=skill_selector", "task.switch_interval_min_s=1.0",
                                  "task.switch_interval_max_s=1.0", "env.rsi=false"), num_envs=4, seed=2)
    yield env
    env.close()


def zero_action(env, td):
    td["action"] = torch.zeros(env.batch_size[0], env.action_spec.shape[-1])
    return td


def test_goal_is_the_requested_clip_and_rsi_draws_every_skill():
    env = make_env(compose_config("skill=walk_run_jump_kick", "task=skill_selector"), num_envs=24, seed=0)
    try:
        td = env.reset()
        assert sorted(set(env.clip_ids.tolist())) == [0, 1, 2, 3]
        assert env.task.requested.tolist() == env.clip_ids.tolist()
        torch.testing.assert_close(td["observation"][:, -4:], skill_one_hot(env.clip_ids, 4))
        assert env.task.skill_names == SKILLS and env.eval_horizon_steps == int(env.settings.eval_horizon_s * HZ)
    finally:
        env.close()


def test_the_env_follows_a_request_from_phase_zero_and_rewards_the_requested_clip(selector_env):
    env = selector_env
    td = env.reset(TensorDict(clip_id=torch.tensor([0, 0, 1, 3]), batch_size=[4]))
    assert env.clip_ids.tolist() == [0, 0, 1, 3] and env.task.requested.tolist() == [0, 0, 1, 3]
    td = env.step(zero_action(env, td))["next"]
    env.task.request(torch.tensor([0, 2]), torch.tensor([1, 1]))  # the user asks env 0 and env 2 to run
    td = env.step(zero_action(env, td))["next"]
    assert env.clip_ids.tolist() == [1, 0, 1, 3]  # env 0 switched; env 2 already ran
    torch.testing.assert_close(env.motion_time[0], torch.tensor(0.0, dtype=torch.float64))  # run from its start
    torch.testing.assert_close(env.motion_time[1:], torch.full((3,), 2 / HZ, dtype=torch.float64))
    obs = td["observation"]
    torch.testing.assert_close(obs[:, -4:], skill_one_hot(torch.tensor([1, 0, 1, 3]), 4))
    assert float(obs[0, 0]) == 0.0  # the observed phase is run's
    # The next step's reward imitates the requested clip at its own time.
    td = env.step(zero_action(env, td))["next"]
    own, _ = env.imitation_reward(env.sim.get_state(), env.library.sample(env.clip_ids, env.motion_time))
    torch.testing.assert_close(td["reward"].reshape(4), own)
    assert float(env.motion_time[0]) == pytest.approx(1 / HZ)


def test_random_switches_come_at_the_configured_time(selector_env):
    env = selector_env
    td = env.reset(TensorDict(clip_id=torch.tensor([0, 1, 2, 3]), batch_size=[4]))
    for step in range(1, 31):
        td = env.step(zero_action(env, td))["next"]
        if step < 30:
            assert env.clip_ids.tolist() == [0, 1, 2, 3], step
    assert all(a != b for a, b in zip(env.clip_ids.tolist(), [0, 1, 2, 3]))  # every env switched at 1 s
    assert env.task.requested.tolist() == env.clip_ids.tolist()


def test_match_phase_keeps_the_normalised_phase():
    env = make_env(compose_config("skill=walk_run_jump_kick", "task=skill_selector", "task.switch_phase=match",
                                  "task.switch_interval_min_s=null", "task.switch_interval_max_s=null",
                                  "env.rsi=false"), num_envs=1)
    try:
        td = env.reset(TensorDict(clip_id=torch.tensor([0]), batch_size=[1]))
        for _ in range(10):
            td = env.step(zero_action(env, td))["next"]
        phase = float(env.library.phase(env.clip_ids, env.motion_time))
        env.task.request(torch.tensor([0]), 1)
        env.step(zero_action(env, td))
        after = float(env.library.phase(env.clip_ids, env.motion_time))
        assert env.clip_ids.tolist() == [1]
        # walk's phase one step on, then run at that phase
        assert after == pytest.approx(phase + 1 / HZ / float(env.library.durations[0]), abs=1e-5)
    finally:
        env.close()


def test_an_ended_non_looping_clip_restarts_instead_of_ending_the_episode():
    env = make_env(compose_config("skill=walk_run_jump_kick", "task=skill_selector", "env.et=false", "env.rsi=false",
                                  "task.switch_interval_min_s=null", "task.switch_interval_max_s=null"), num_envs=1)
    try:
        kick = env.task.skill_index("kick")
        assert not bool(env.library.loop[kick])
        td = env.reset(TensorDict(clip_id=torch.tensor([kick]), batch_size=[1]))
        steps = int(float(env.library.durations[kick]) * HZ) + 1
        for _ in range(steps):
            td = env.step(zero_action(env, td))["next"]
            assert not bool(td["done"])
        assert env.clip_ids.tolist() == [kick] and float(env.motion_time[0]) < 0.05  # kicking again
    finally:
        env.close()


def test_resume_state_round_trip():
    task = make_task(n=3)
    rng = torch.Generator().manual_seed(1)
    task.request(torch.arange(3), torch.tensor([2, 0, 1]))
    task.reset(torch.arange(3), None, rng)
    saved = task.get_resume_state()
    other = make_task(n=3)
    other.set_resume_state(saved)
    assert other.requested.tolist() == [2, 0, 1] and other.steps_to_switch.tolist() == task.steps_to_switch.tolist()
    with pytest.raises(ValueError, match="shape"):
        make_task(n=2).set_resume_state(saved)
