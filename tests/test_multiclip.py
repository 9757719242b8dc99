"""Multi-clip reward (DeepMimic sec. 8): r_I = max over the skill's clips at one phase, against hand-computed numbers;
the same-phase times; RSI over every clip; the env's step reward, terms and clip-share metrics; the switch back to
one sampled clip per episode."""

import math

import pytest
import torch

from mimic.algos.evaluate import evaluate
from mimic.envs.factory import make_env
from mimic.envs.multiclip import clip_metric_names, max_over_clips, same_phase_times
from tests.env_config import compose_config

WALK_TURNS = ("walk_forward", "turn_left0", "turn_left1", "turn_right0", "turn_right1")


def test_max_over_clips_hand_values():
    rewards = torch.tensor([[0.2, 0.7, 0.5], [0.9, 0.1, 0.3], [0.4, 0.4, 0.1]])
    terms = {"pose": torch.tensor([[0.1, 0.8, 0.6], [0.95, 0.2, 0.3], [0.5, 0.3, 0.2]]),
             "com": torch.tensor([[1.0, 0.5, 0.4], [0.7, 0.6, 0.1], [0.2, 0.9, 0.0]])}
    reward, best, winner = max_over_clips(rewards, terms)
    torch.testing.assert_close(reward, torch.tensor([0.7, 0.9, 0.4]))
    assert winner.tolist() == [1, 0, 0]  # a tie goes to the first clip
    torch.testing.assert_close(best["pose"], torch.tensor([0.8, 0.95, 0.5]))  # the winner's terms, not each max
    torch.testing.assert_close(best["com"], torch.tensor([0.5, 0.7, 0.2]))


def test_same_phase_times_hand_values():
    durations = torch.tensor([1.0, 2.0, 0.5], dtype=torch.float64)
    loop = torch.tensor([True, True, False])
    lead = torch.tensor([0, 1, 2, 0])
    t = torch.tensor([2.25, 1.0, 0.6, 0.0], dtype=torch.float64)
    times = same_phase_times(durations, loop, lead, t)
    expected = torch.tensor([
        [2.25, 4.5, 1.125],  # two cycles and a quarter of the 1 s lead: every clip two cycles and a quarter in
        [0.5, 1.0, 0.25],  # half of the 2 s lead
        [1.0, 2.0, 0.5],  # past the end of a non-looping lead: phase 1, no cycles
        [0.0, 0.0, 0.0],
    ], dtype=torch.float64)
    torch.testing.assert_close(times, expected)


def test_clip_metric_names_drop_the_folder_and_refuse_twins():
    assert clip_metric_names(("walker/turn_left0", "walk")) == ("clip_share_turn_left0", "clip_share_walk")
    with pytest.raises(ValueError, match="share a name"):
        clip_metric_names(("walker/walk", "walk"))


@pytest.fixture(scope="module")
def walk_run_env():
    env = make_env(compose_config("skill.clips=[walk,run]", "skill.clip_reward=max"), num_envs=3)
    yield env
    env.close()


def test_reward_is_one_for_the_clip_the_character_is_on(walk_run_env):
    """A character exactly on run's reference at the phase walk's clock gives scores 1 through run, and run wins;
    on walk's reference, walk wins; between them, the reward is the better clip's."""
    env = walk_run_env
    lib, multi = env.library, env.multi_clip
    walk_duration, run_duration = float(lib.durations[0]), float(lib.durations[1])
    lead = torch.zeros(3, dtype=torch.long)  # walk keeps the clock
    lead_time = torch.tensor([1.5 * walk_duration, 0.25 * walk_duration, 0.25 * walk_duration], dtype=torch.float64)
    # run one cycle and a half in, walk a quarter in, run a quarter in (all at the lead's phase)
    states = lib.sample(torch.tensor([1, 0, 1]), torch.tensor([1.5 * run_duration, 0.25 * walk_duration,
                                                               0.25 * run_duration], dtype=torch.float64))
    reward, terms = multi(states, lead, lead_time)
    torch.testing.assert_close(reward, torch.ones(3), atol=1e-5, rtol=0)
    assert multi.winner.tolist() == [1, 0, 1]
    for value in terms.values():
        torch.testing.assert_close(value, torch.ones(3), atol=1e-5, rtol=0)
    # The loser's own reward is below 1: the max chose.
    walk_ref = lib.sample(torch.tensor([0]), lead_time[:1])
    own, _ = env.imitation_reward(states.index(torch.tensor([0])), walk_ref)
    assert float(own) < 0.9
    metrics = multi.metrics()
    assert metrics["clip_share_run"].tolist() == [1.0, 0.0, 1.0] and metrics["clip_share_walk"].tolist() == [0, 1, 0]


@pytest.fixture(scope="module")
def walk_turns_env():
    env = make_env(compose_config("skill=walk_turns", "task=heading"), num_envs=40, seed=3)
    yield env
    env.close()


def test_rsi_draws_from_every_clip(walk_turns_env):
    env = walk_turns_env
    env.reset()
    assert sorted(set(env.clip_ids.tolist())) == list(range(5))
    assert env.library.clip_names == tuple(f"walker/{'0' if c == 'walk_forward' else ''}{c}" for c in WALK_TURNS)
    # Each env starts on its own clip's reference, at a random time of it.
    ref = env.library.sample(env.clip_ids, env.start_time)
    torch.testing.assert_close(env.sim.get_state().joint_q, ref.joint_q, atol=1e-5, rtol=0)
    assert float(env.start_time.min()) < 0.3 and float(env.start_time.max()) > 0.9


def test_step_rewards_the_best_clip_and_reports_the_winner(walk_turns_env):
    env = walk_turns_env
    td = env.reset()
    td["action"] = torch.zeros(env.batch_size[0], env.action_spec.shape[-1])
    step = env.step(td)["next"]
    assert all(math.isnan(v) for v in td["clip_share_turn_left0"].reshape(-1).tolist())  # no step yet
    # The reward by hand: every clip's imitation reward at the episode clip's phase, then the max.
    state = env.sim.get_state()
    n, c = env.batch_size[0], env.library.num_clips
    times = same_phase_times(env.library.durations, env.library.loop, env.clip_ids, env.motion_time)
    per_clip = torch.stack([env.imitation_reward(state, env.library.sample(torch.full((n,), k), times[:, k]))[0]
                            for k in range(c)], dim=1)
    imitation = step["reward_terms", "imitation"].reshape(n)
    torch.testing.assert_close(imitation, per_clip.max(dim=1).values, atol=1e-6, rtol=0)
    shares = torch.cat([step[f"clip_share_{name.rsplit('/', 1)[-1]}"] for name in env.library.clip_names], dim=1)
    assert shares.sum(dim=1).tolist() == [1.0] * n  # one winner per env ...
    assert shares.argmax(dim=1).tolist() == per_clip.argmax(dim=1).tolist()  # ... the best clip
    # One step from its own reference, an env's own clip wins almost always.
    assert float((shares.argmax(dim=1) == env.clip_ids).float().mean()) > 0.8


def test_evaluation_reports_each_clips_share_of_the_wins(walk_turns_env):
    env = make_env(compose_config("skill=walk_turns", "task=heading"), num_envs=5, eval_mode=True, seed=1)

    def hold_reference(td):  # under the residual action, 0 holds the reference pose
        td["action"] = torch.zeros(td.batch_size[0], env.action_spec.shape[-1])
        return td

    result = evaluate(hold_reference, env, horizon=6)
    env.close()
    shares = [result[f"clip_share_{c}"] for c in ("0walk_forward", "turn_left0", "turn_left1", "turn_right0",
                                                 "turn_right1")]
    assert abs(sum(shares) - 1.0) < 1e-6 and min(shares) >= 0.0


def test_the_skill_switch_selects_one_sampled_clip_per_episode():
    env = make_env(compose_config("skill=walk_turns", "skill.clip_reward=sampled"), num_envs=2)
    try:
        assert env.multi_clip is None and not any(k.startswith("clip_share") for k in env.metric_names)
        td = env.reset()
        td["action"] = torch.zeros(2, env.action_spec.shape[-1])
        step = env.step(td)["next"]
        own, _ = env.imitation_reward(env.sim.get_state(), env.reference_state())
        torch.testing.assert_close(step["reward"].reshape(2), own)
    finally:
        env.close()
