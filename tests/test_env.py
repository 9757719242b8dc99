"""MimicEnv on the CPU: specs, reward at the reference, RSI/ET switches, partial resets, determinism, failures."""

import math

import pytest
import torch
from torchrl.envs.utils import check_env_specs

from mimic.envs.factory import make_env
from tests.env_config import compose_config


def env_of(*overrides, num_envs=4, **kw):
    return make_env(compose_config(*overrides), num_envs=num_envs, **kw)


@pytest.fixture(scope="module")
def env4():
    return env_of()


def hold_reference_action(env):
    """The action whose PD targets are the reference pose one policy step ahead."""
    return env.reference_action(env.motion_time + env.policy_dt)


@pytest.mark.parametrize("n", [1, 64])
def test_check_env_specs(n):
    env = env4_like = env_of(num_envs=n)
    check_env_specs(env4_like)
    td = env.reset()
    # The paper's 197 state features, then (default env.reference_action_obs) the 36-number reference action.
    assert td["observation"].shape == (n, 197 + 36)
    assert env.action_spec.shape == (n, 36)
    paper = env_of("env.reference_action_obs=false", num_envs=n)
    assert paper.reset()["observation"].shape == (n, 197)


def test_reward_is_one_at_the_reference(env4):
    env = env4
    env.reset()
    for t in (0.0, 0.37, 0.8, 1.2):
        times = torch.full((4,), t, dtype=torch.float64) + torch.arange(4) * 0.05
        ref = env.library.sample(env.clip_ids, times)
        env.sim.reset_envs(torch.arange(4), ref.joint_q, ref.joint_qd)
        total, terms = env.imitation_reward(env.sim.get_state(), ref)
        assert set(terms) == {"pose", "velocity", "end_effector", "root", "com"}
        for name, r in terms.items():
            assert float(r.min()) >= 0.99, (name, r)
        assert float(total.min()) >= 0.99


def test_step_reports_every_reward_term(env4):
    """The step's "reward_terms" hold each term's reward (before weighting) and the imitation total, as the
    env's ImitationReward gives them for the simulated state against the reference of that step."""
    env = env4
    td = env.reset()
    for _ in range(3):
        ref = env._reference_ahead()  # the reference at the end of the step: the reward's
        td["action"] = torch.zeros(4, 36)  # the residual policy's "play the reference"
        out = env.step(td)["next"]
        total, terms = env.imitation_reward(env.sim.get_state(), ref)
        assert set(out["reward_terms"].keys()) == {"pose", "velocity", "end_effector", "root", "com", "imitation"}
        for name, value in {**terms, "imitation": total}.items():
            torch.testing.assert_close(out["reward_terms", name].view(-1), value)
        torch.testing.assert_close(out["reward"].view(-1), total)
        td = out.clone()
    assert env.reset()["reward_terms", "pose"].shape == (4, 1)  # reset reports them too (zeros)


def test_hold_reference_stays_up_and_zero_action_falls():
    env = env_of("env.rsi=true", "env.et=true", "env.residual_action=false", num_envs=8)
    td = env.reset()
    steps_up = int(math.ceil(0.5 * env.settings.policy_hz))
    for _ in range(steps_up):
        td["action"] = hold_reference_action(env)
        td = env.step(td)["next"].clone()
        assert not bool(td["terminated"].any()), "the humanoid fell while tracking its reference pose"
    assert float(env.sim.get_state().root_pos[:, 2].min()) > 0.6

    env.reset()
    zero = env.action_spec.zero()
    fell = torch.zeros(8, dtype=torch.bool)
    td = env.reset()
    for _ in range(90):
        td["action"] = zero
        td = env.step(td)["next"].clone()
        fell |= td["fell"].view(-1)
        if bool(fell.all()):
            break
    assert bool(fell.all()), "zero actions (every target at mid-range) must make the humanoid fall under ET"


def test_et_off_never_terminates_and_rsi_off_starts_at_phase_zero():
    env = env_of("env.et=false", "env.rsi=false", "env.time_limit_s=2.0", num_envs=4)
    td = env.reset()
    assert torch.all(env.start_time == 0)
    torch.testing.assert_close(td["observation"][:, 0], torch.zeros(4))  # phase is the first feature
    zero = env.action_spec.zero()
    for step in range(env.max_steps):
        td["action"] = zero
        out = env.step(td)["next"]
        assert not bool(out["terminated"].any())
        assert bool(out["truncated"].all()) == (step == env.max_steps - 1)
        td = out.clone()


def test_partial_reset_touches_only_masked_envs():
    env = env_of(num_envs=16)
    td = env.reset()
    for _ in range(3):
        td["action"] = env.action_spec.rand()
        td = env.step(td)["next"].clone()
    before = env.sim.get_state().clone()
    clip_time_before = env.motion_time.clone()
    mask = torch.zeros(16, 1, dtype=torch.bool)
    mask[[3, 7]] = True
    from tensordict import TensorDict

    out = env.reset(TensorDict({"_reset": mask}, batch_size=[16]))
    after = env.sim.get_state()
    others = torch.ones(16, dtype=torch.bool)
    others[[3, 7]] = False
    assert torch.equal(after.joint_q[others], before.joint_q[others])
    assert torch.equal(after.joint_qd[others], before.joint_qd[others])
    assert torch.equal(env.motion_time[others], clip_time_before[others])
    assert not torch.equal(after.joint_q[[3, 7]], before.joint_q[[3, 7]])
    assert torch.all(env.step_count[[3, 7]] == 0) and torch.all(env.step_count[others] == 3)
    assert out["observation"].shape == (16, 197 + 36)
    # Only the restarted rows are recomputed: they must equal a full recomputation, and so must the cached
    # step-ahead reference that the next residual action and reward use.
    ahead = env._reference_ahead()
    env._ref_ahead, env._last_obs = None, None
    full = env._observe(env.sim.get_state())
    assert torch.allclose(out["observation"][[3, 7]], full[[3, 7]], atol=1e-6)
    fresh = env._reference_ahead()
    assert torch.allclose(ahead.joint_q, fresh.joint_q, atol=1e-6)
    assert torch.allclose(ahead.body_pos, fresh.body_pos, atol=1e-6)


def test_reference_action_observation_is_the_next_reference_pose():
    env = env_of("env.residual_action=false", num_envs=4)  # the default env.reference_action_obs=true
    td = env.reset()
    assert td["observation"].shape == (4, 197 + 36) and env.observation_spec["observation"].shape == (4, 233)
    for _ in range(3):
        expected = hold_reference_action(env)
        assert torch.allclose(td["observation"][:, 197:], expected, atol=1e-6)
        # Acting on that feature reproduces the reference pose as PD targets, up to the axis-angle round trip.
        targets = env.action_map(td["observation"][:, 197:])
        ref = env.library.sample(env.clip_ids, env.motion_time + env.policy_dt)
        ball = env.action_map.ball_idx
        dots = (targets[:, ball] * ref.joint_q[:, 7:][:, ball]).sum(-1).abs()
        assert float(dots.min()) > 1 - 1e-5
        td["action"] = td["observation"][:, 197:]
        td = env.step_and_maybe_reset(td)[1]


def test_residual_action_is_an_offset_from_the_reference_action():
    """env.residual_action: action a acts as (reference action + a) does without the option."""
    plain = env_of("env.residual_action=false", num_envs=4)
    residual = env_of("env.residual_action=true", num_envs=4)
    for env in (plain, residual):
        env.set_seed(5)
    td_p, td_r = plain.reset(), residual.reset()
    offset = torch.zeros(4, plain.action_spec.shape[-1])
    offset[:, 0] = 0.05
    for _ in range(5):
        td_p["action"] = (hold_reference_action(plain) + offset).clamp(-1, 1)
        td_r["action"] = offset.clone()
        td_p, td_r = plain.step_and_maybe_reset(td_p)[1], residual.step_and_maybe_reset(td_r)[1]
    torch.testing.assert_close(td_r["observation"], td_p["observation"], atol=1e-5, rtol=0)


def test_same_seed_same_first_100_steps():
    def run():
        env = env_of(num_envs=4)
        env.set_seed(123)
        gen = torch.Generator().manual_seed(5)
        td = env.reset()
        obs = []
        for _ in range(100):
            td["action"] = torch.rand(4, 36, generator=gen) * 2 - 1
            td = env.step_and_maybe_reset(td)[1]
            obs.append(td["observation"].clone())
        return torch.stack(obs)

    assert torch.equal(run(), run())


def test_physics_failure_resets_only_that_env(env4):
    env = env4
    td = env.reset()
    td["action"] = env.action_spec.zero()
    td = env.step(td)["next"].clone()
    before = env.sim.get_state().clone()
    count = env.sim_failures
    broken = before.joint_qd.clone()
    broken[2, 10] = float("nan")
    env.sim.reset_envs(torch.tensor([2]), before.joint_q[2:3], broken[2:3])
    td["action"] = env.action_spec.zero()
    out = env.step(td)["next"]
    assert out["sim_failure"].view(-1).tolist() == [False, False, True, False]
    assert bool(out["terminated"][2]) and float(out["reward"][2]) == 0.0
    assert bool(torch.isfinite(out["observation"]).all())
    assert env.sim_failures == count + 1
    assert int(env.step_count[2]) == 0  # restarted on its own
    assert bool(env.sim.get_state().is_finite().all())


def test_bad_configs_name_the_key():
    from omegaconf import OmegaConf

    def plain():
        return OmegaConf.to_container(compose_config(), resolve=True)

    with pytest.raises(Exception, match="unicorn"):
        env_of("character=unicorn")
    cfg = plain()
    cfg["character"]["clip_joints"]["chest"] = "spine"
    with pytest.raises(ValueError, match="spine"):
        make_env(cfg, num_envs=1)
    cfg = plain()
    del cfg["character"]["joints"]["neck"]["kp"]
    with pytest.raises(ValueError, match="neck"):
        make_env(cfg, num_envs=1)
    cfg = plain()
    cfg["skill"]["name"] = "moonwalk"
    with pytest.raises(ValueError, match="no skill 'moonwalk'"):
        make_env(cfg, num_envs=1)


def test_heading_task_env_specs_and_metrics():
    env = env_of("task=heading", "env.et=false", num_envs=2)
    check_env_specs(env)
    td = env.reset()
    assert td["observation"].shape == (2, 197 + 36 + 3)
    for step in range(1, 31):
        td["action"] = env.action_spec.zero()
        out = env.step(td)["next"]
        assert out["heading_error_deg"].shape == (2, 1)
        # NaN (skipped by the evaluation) until 1 s (task.metric_settle_s) after the reset
        assert bool(torch.isfinite(out["speed"]).all()) == (step >= 30)
        td = out.clone()
    task = env.task
    torch.testing.assert_close(out["speed_error"].squeeze(-1), (out["speed"].squeeze(-1) - task.target_speed).abs())


def test_training_episode_length_plays_each_env_to_its_end():
    from mimic.algos.evaluate import training_episode_length

    def zero_policy(td):
        td["action"] = torch.zeros(td.batch_size + (36,))
        return td

    falls = training_episode_length(zero_policy, env_of(num_envs=4), horizon=200)
    assert 1.0 <= falls["episode_length"] < 200 and falls["unfinished_fraction"] == 0.0
    assert 0.0 < falls["reward_per_step"] <= 1.0
    capped = training_episode_length(zero_policy, env_of("env.et=false", num_envs=4), horizon=5)
    assert capped["episode_length"] == 5.0 and capped["unfinished_fraction"] == 1.0
