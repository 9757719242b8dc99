"""Rollouts: the same batches as TorchRL's Collector, episode counters from StepCounter / RewardSum, resume."""

import pytest
import torch
from tensordict import TensorDict
from torchrl.collectors import Collector

from mimic.algos.networks import build_actor_critic
from mimic.algos.rollout import EPISODE_RETURN_KEY, STEP_COUNT_KEY, Rollouts, finished_episodes
from mimic.algos.trainer import Trainer
from mimic.envs.toy_env import make_toy_env
from tests.test_ppo import small_cfg, toy_cfg

N, T = 8, 16


def toy_actor(env):
    actor, _, _ = build_actor_critic(env.observation_spec["observation"].shape[-1], env.action_spec.shape[-1],
                                     small_cfg(action_std=0.3).algo, action_spec=env.action_spec)
    return actor


def batches_of(kind: str, count: int, seed: int = 0):
    """``count`` batches of the toy env (short episodes, so many end mid-batch) and the pending step after them."""
    torch.manual_seed(seed)
    env = make_toy_env(num_envs=N, seed=seed, time_limit_steps=20)
    actor = toy_actor(env)
    if kind == "collector":
        collector = Collector(env, actor, frames_per_batch=N * T, total_frames=-1, track_traj_ids=False,
                              auto_register_policy_transforms=False)
        batches = iter(collector)
        return [next(batches) for _ in range(count)], None
    rollouts = Rollouts(env, actor, T)
    return [rollouts.collect() for _ in range(count)], rollouts


def test_batches_are_those_of_torchrls_collector():
    expected, _ = batches_of("collector", 5)
    got, _ = batches_of("rollouts", 5)
    assert sum(int(b["next", "done"].sum()) for b in got) > 20  # episodes end inside and across batches
    for k, (a, b) in enumerate(zip(expected, got)):
        assert b.batch_size == (N, T) and b.names == [None, "time"]
        for key in a.keys(True, True):
            assert torch.equal(a[key], b[key]), (k, key)


def test_counters_are_length_and_return_of_each_episode_so_far():
    batches, _ = batches_of("rollouts", 4)
    steps = torch.zeros(N, dtype=torch.long)
    returns = torch.zeros(N)
    for data in batches:
        done = data["next", "done"].reshape(N, T)
        reward = data["next", "reward"].reshape(N, T)
        want = {"finished": 0, "terminated": 0, "length": 0, "return": 0.0}
        for t in range(T):
            steps, returns = steps + 1, returns + reward[:, t]
            assert torch.equal(data["next", STEP_COUNT_KEY][:, t, 0], steps)
            torch.testing.assert_close(data["next", EPISODE_RETURN_KEY][:, t, 0], returns)
            want["finished"] += int(done[:, t].sum())
            want["length"] += int(steps[done[:, t]].sum())
            want["return"] += float(returns[done[:, t]].sum())
            steps = torch.where(done[:, t], 0, steps)
            returns = torch.where(done[:, t], 0.0, returns)
        want["terminated"] = int(data["next", "terminated"].sum())
        got = finished_episodes(data)
        assert {k: int(got[k]) for k in ("finished", "terminated", "length")} == {
            k: want[k] for k in ("finished", "terminated", "length")}
        assert float(got["return"]) == pytest.approx(want["return"], rel=1e-5)


def test_state_dict_continues_the_rollout_exactly():
    torch.manual_seed(0)
    env = make_toy_env(num_envs=N, seed=0, time_limit_steps=20)
    actor = toy_actor(env)
    rollouts = Rollouts(env, actor, T)
    rollouts.collect()
    saved, env_state, rng = rollouts.state_dict(), env.get_resume_state(), torch.get_rng_state()
    expected = rollouts.collect()

    other_env = make_toy_env(num_envs=N, seed=1, time_limit_steps=20)
    other = Rollouts(other_env, actor, T)
    other_env.set_resume_state(env_state)
    other.load_state_dict(saved)
    torch.set_rng_state(rng)
    got = other.collect()
    for key in expected.keys(True, True):
        assert torch.equal(expected[key], got[key]), key
    with pytest.raises(KeyError, match="step_count"):
        other.load_state_dict({"carrier": {"observation": torch.zeros(N, 8)}})


def test_trainer_episode_statistics_read_the_counters_at_done(tmp_path):
    trainer = Trainer(toy_cfg(tmp_path), make_toy_env, progress=False)
    trainer.close()
    done = torch.zeros(8, 4, 1, dtype=torch.bool)
    terminated = torch.zeros(8, 4, 1, dtype=torch.bool)
    steps = torch.arange(1, 5).repeat(8, 1)[..., None] + 5 * (torch.arange(8) == 0)[:, None, None]
    done[0, 1] = terminated[0, 1] = True  # env 0: 5 steps of an earlier batch + 2, terminated
    done[1, 3] = True  # env 1: 4 steps, truncated
    episode_return = steps * 0.5
    data = TensorDict(next=TensorDict(done=done, terminated=terminated, reward=torch.full((8, 4, 1), 0.5),
                                      step_count=steps, episode_reward=episode_return, batch_size=[8, 4]),
                      batch_size=[8, 4])
    stats = trainer._episode_stats(data)
    assert stats["episodes_finished"] == 2
    assert stats["episode_length_mean"] == pytest.approx((7 + 4) / 2)
    assert stats["episode_return_mean"] == pytest.approx((3.5 + 2.0) / 2)
    assert stats["terminated_fraction"] == pytest.approx(0.5)
    assert stats["reward_mean"] == pytest.approx(0.5)
