"""PPO learner: normaliser, networks, clipped loss, GAE / TD(lambda) vs hand loops, trainer on the toy env."""

import math
import os
import signal

import pytest
import torch
from omegaconf import OmegaConf
from tensordict import TensorDict
from torchrl.envs.utils import ExplorationType, check_env_specs, set_exploration_type

from mimic.algos import networks
from mimic.algos.evaluate import evaluate
from mimic.algos.logger import read_metrics
from mimic.algos.networks import MixedPrecisionMLP, actor_normalizer, build_actor_critic, hidden_layers_in_bf16
from mimic.algos.normalizer import RunningNormalizer
from mimic.algos.ppo import AdaptiveKL, compute_advantages, explained_variance, kl_estimate, make_loss, refresh_log_prob
from mimic.algos.trainer import Trainer
from mimic.config import Config, HiddenPrecision, PPOCfg
from mimic.envs.toy_env import ToyTrackingEnv, make_toy_env

# Learning tests run under both: float32 is what ``hidden_precision: auto`` picks on CPUs without native bfloat16
# (and on GPUs), bfloat16 what it picks on CPUs with AMX / AVX512-BF16 (emulated, slower, elsewhere).
PRECISIONS = ("float32", "bfloat16")


def small_cfg(**algo):
    """Small networks in float32, so that no test's numbers depend on which precision ``auto`` picks here."""
    cfg = OmegaConf.structured(Config)
    cfg.algo.hidden_precision = "float32"  # the schema's default is auto, which follows the CPU
    cfg.algo.actor_hidden = [16, 16]
    cfg.algo.critic_hidden = [16, 16]
    for key, value in algo.items():
        cfg.algo[key] = value
    return cfg


# ------------------------------------------------------------------------------------------------ normaliser
def test_normalizer_matches_batch_statistics_and_clips():
    torch.manual_seed(0)
    norm = RunningNormalizer(3, clip=5.0, min_std=1e-3)
    x = torch.randn(2, 50, 3) * torch.tensor([1.0, 10.0, 0.1]) + torch.tensor([2.0, -3.0, 7.0])
    y = torch.randn(30, 3) * 2.0
    norm.update(x)
    norm.update(y)
    allx = torch.cat([x.reshape(-1, 3), y]).double()
    torch.testing.assert_close(norm.mean, allx.mean(0).float())
    torch.testing.assert_close(norm.std, allx.var(0, correction=0).sqrt().float())
    probe = torch.tensor([[2.0, -3.0, 7.0], [1e3, -1e3, 7.0]])
    out = norm(probe)
    torch.testing.assert_close(out[0], (probe[0] - norm.mean) / norm.std)
    assert out[1, 0] == 5.0 and out[1, 1] == -5.0


def test_normalizer_identity_before_data_min_std_and_freeze():
    norm = RunningNormalizer(2, min_std=0.5, freeze_after=10)
    x = torch.tensor([[1.0, -2.0]])
    torch.testing.assert_close(norm(x), x)  # count 0: mean 0, std 1
    norm.update(torch.full((10, 2), 3.0))  # constant feature: std floored at min_std
    torch.testing.assert_close(norm.std, torch.full((2,), 0.5))
    torch.testing.assert_close(norm.mean, torch.full((2,), 3.0))
    norm.update(torch.full((10, 2), -100.0))  # frozen after 10 samples
    assert float(norm.count) == 10.0
    torch.testing.assert_close(norm.mean, torch.full((2,), 3.0))


def test_normalizer_merge_is_exact():
    torch.manual_seed(1)
    a, b, both = RunningNormalizer(4), RunningNormalizer(4), RunningNormalizer(4)
    xa, xb = torch.randn(37, 4) * 3 + 1, torch.randn(11, 4) - 2
    a.update(xa), b.update(xb), both.update(xa), both.update(xb)
    a.merge(*b.sufficient_stats())
    for name in ("count", "sum", "sumsq", "mean", "std"):
        assert torch.equal(getattr(a, name), getattr(both, name)), name


def test_normalizer_forward_is_vmap_safe():
    norm = RunningNormalizer(3)
    norm.update(torch.randn(20, 3))
    x = torch.randn(4, 5, 3)
    torch.testing.assert_close(torch.vmap(norm)(x), norm(x))


# -------------------------------------------------------------------------------------------------- networks
def test_networks_share_normalizer_and_start_near_zero():
    cfg = small_cfg()
    actor, critic, norm = build_actor_critic(8, 3, cfg.algo)
    assert actor_normalizer(actor) is norm
    assert next(m for m in critic.modules() if isinstance(m, RunningNormalizer)) is norm
    td = TensorDict(observation=torch.randn(64, 8) * 3, batch_size=[64])
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        out = actor(td.clone())
    assert out["loc"].abs().max() < 0.05  # last layer ~ U(-0.01, 0.01), zero bias
    torch.testing.assert_close(out["action"], out["loc"])  # deterministic = Gaussian mean
    torch.testing.assert_close(out["scale"], torch.full_like(out["scale"], cfg.algo.action_std))
    assert not any(p.requires_grad for n, p in actor.named_parameters() if "scale" in n)
    learned, _, _ = build_actor_critic(8, 3, small_cfg(learn_std=True).algo)
    assert any("state_independent_scale" in n for n, _ in learned.named_parameters())


def test_bf16_hidden_layers_keep_names_float32_outputs_and_gradients():
    torch.manual_seed(0)
    # A non-zero last layer, so that the two precisions' outputs can differ at all.
    plain, plain_critic, _ = build_actor_critic(8, 3, small_cfg(actor_out_init=0.1).algo)
    mixed, mixed_critic, _ = build_actor_critic(8, 3, small_cfg(hidden_precision="bfloat16",
                                                                actor_out_init=0.1).algo)
    assert any(isinstance(m, MixedPrecisionMLP) for m in mixed.modules())
    assert not any(isinstance(m, MixedPrecisionMLP) for m in plain.modules())
    # Same parameter names: a float32 checkpoint loads into the mixed-precision networks and back.
    mixed.load_state_dict(plain.state_dict())
    mixed_critic.load_state_dict(plain_critic.state_dict())
    mlp = next(m for m in mixed.modules() if isinstance(m, MixedPrecisionMLP))
    hidden_dtypes = []
    mlp[0].register_forward_hook(lambda module, args, out: hidden_dtypes.append(out.dtype))
    td = TensorDict(observation=torch.randn(64, 8), batch_size=[64])
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        a, b = plain(td.clone()), mixed(td.clone())
    assert hidden_dtypes == [torch.bfloat16]
    assert b["loc"].dtype == torch.float32 and mixed_critic(td.clone())["state_value"].dtype == torch.float32
    # bfloat16 keeps 8 mantissa bits: close to the float32 network but not equal to it.
    diff = (a["loc"] - b["loc"]).abs().max()
    assert 0 < diff < 0.01 * a["loc"].abs().max()
    mixed_critic(td.clone())["state_value"].sum().backward()
    grads = [p.grad for p in mixed_critic.parameters() if p.requires_grad]
    assert all(g is not None and g.dtype == torch.float32 and g.abs().sum() > 0 for g in grads)


def test_hidden_precision_auto_follows_native_bf16_support(monkeypatch):
    assert not hidden_layers_in_bf16("float32", "cpu")
    assert hidden_layers_in_bf16(HiddenPrecision.bfloat16, "cpu")
    for native in (True, False):
        monkeypatch.setattr(networks, "cpu_has_native_bf16", lambda native=native: native)
        assert hidden_layers_in_bf16("auto", "cpu") is native
    assert not hidden_layers_in_bf16("auto", "cuda")  # float32 on GPUs until measured there


# ------------------------------------------------------------------------------------------------------ loss
def test_clipped_objective_matches_hand_computation():
    torch.manual_seed(0)
    eps = 0.2
    cfg = small_cfg(clip_epsilon=eps, critic_coeff=0.5)
    actor, critic, _ = build_actor_critic(2, 1, cfg.algo)
    loss = make_loss(actor, critic, cfg.algo)
    n = 6
    obs = torch.randn(n, 2)
    action = torch.randn(n, 1) * 0.1
    with torch.no_grad():
        loc = actor.module[0](TensorDict(observation=obs, batch_size=[n]))["loc"]
        logp = torch.distributions.Normal(loc, cfg.algo.action_std).log_prob(action).sum(-1)
        value = critic(TensorDict(observation=obs, batch_size=[n]))["state_value"]
    # ratios exp(delta): inside the clip range, above 1 + eps and below 1 - eps, with both advantage signs
    delta = torch.tensor([0.1, 0.5, -0.5, 0.1, 0.5, -0.5])
    adv = torch.tensor([1.0, 2.0, 0.5, -1.0, -0.5, -2.0])[:, None]
    target = torch.randn(n, 1)
    data = TensorDict(observation=obs, action=action, action_log_prob=logp - delta, advantage=adv,
                      value_target=target, batch_size=[n])
    out = loss(data)
    a = (adv - adv.mean()) / adv.std()  # per-minibatch normalisation (Bessel-corrected std)
    ratio = delta.exp()[:, None]
    hand = -torch.minimum(ratio * a, ratio.clamp(1 - eps, 1 + eps) * a).mean()
    torch.testing.assert_close(out["loss_objective"], hand, rtol=1e-5, atol=1e-6)
    torch.testing.assert_close(out["loss_critic"], 0.5 * (value - target).square().mean(), rtol=1e-5, atol=1e-6)
    torch.testing.assert_close(out["clip_fraction"], torch.tensor(4 / 6))
    torch.testing.assert_close(out["kl_approx"], -delta.mean(), rtol=1e-5, atol=1e-6)


def _hand_estimates(r, v, v_next, term, done, gamma, lmbda):
    """GAE advantages and TD(lambda) returns by explicit backward loops over time."""
    n, t_len = r.shape
    adv = torch.zeros(n, t_len)
    ret = torch.zeros(n, t_len)
    for i in range(n):
        a_next, g_next = 0.0, 0.0
        for t in reversed(range(t_len)):
            not_term = 1.0 - float(term[i, t])
            cont = 0.0 if (done[i, t] or t == t_len - 1) else 1.0
            delta = r[i, t] + gamma * not_term * v_next[i, t] - v[i, t]
            a_next = delta + gamma * lmbda * cont * a_next
            adv[i, t] = a_next
            bootstrap = (1 - lmbda * cont) * v_next[i, t] + lmbda * cont * g_next
            g_next = r[i, t] + gamma * not_term * bootstrap
            ret[i, t] = g_next
    return adv, ret


@pytest.mark.parametrize("estimator", ["gae", "td_lambda"])
def test_advantages_match_hand_loop_with_truncation_and_termination(estimator):
    torch.manual_seed(0)
    gamma, lmbda = 0.95, 0.9
    cfg = small_cfg(estimator=estimator, gamma=gamma, lmbda=lmbda)
    actor, critic, norm = build_actor_critic(3, 1, cfg.algo)
    norm.update(torch.randn(50, 3) * 2)  # a non-trivial normaliser inside the critic
    loss = make_loss(actor, critic, cfg.algo)
    n, t_len = 2, 6
    reward = torch.rand(n, t_len, 1)
    terminated = torch.zeros(n, t_len, 1, dtype=torch.bool)
    truncated = torch.zeros(n, t_len, 1, dtype=torch.bool)
    truncated[0, 2] = True  # bootstraps gamma * V(terminal obs), cuts the lambda chain
    terminated[1, 3] = True  # no bootstrap
    done = terminated | truncated
    # As a collector lays it out: next obs [t] is obs [t + 1], except after a done (auto-reset obs follows).
    next_obs = torch.randn(n, t_len, 3)
    obs = torch.cat([torch.randn(n, 1, 3), next_obs[:, :-1]], 1)
    obs[:, 1:][done[:, :-1, 0]] = torch.randn(int(done[:, :-1].sum()), 3)
    data = TensorDict(
        observation=obs, action=torch.zeros(n, t_len, 1),
        next=TensorDict(observation=next_obs, reward=reward, done=done, terminated=terminated,
                        truncated=truncated, batch_size=[n, t_len]),
        batch_size=[n, t_len],
    ).refine_names(None, "time")
    compute_advantages(loss, data)
    with torch.no_grad():
        v = critic(TensorDict(observation=obs, batch_size=[n, t_len]))["state_value"][..., 0]
        v_next = critic(TensorDict(observation=next_obs, batch_size=[n, t_len]))["state_value"][..., 0]
    adv, ret = _hand_estimates(reward[..., 0], v, v_next, terminated[..., 0], done[..., 0], gamma, lmbda)
    torch.testing.assert_close(data["value_target"][..., 0], ret, rtol=1e-5, atol=1e-5)
    torch.testing.assert_close(data["advantage"][..., 0], adv, rtol=1e-5, atol=1e-5)
    # the two special steps, written out
    torch.testing.assert_close(data["value_target"][0, 2, 0], reward[0, 2, 0] + gamma * v_next[0, 2])
    torch.testing.assert_close(data["value_target"][1, 3, 0], reward[1, 3, 0])


def test_loss_sees_normalizer_updates_in_place():
    """ClipPPOLoss holds functional copies of the parameters and buffers: the normaliser must be updated in place
    so that the loss, the value estimator and the modules agree."""
    torch.manual_seed(0)
    cfg = small_cfg()
    actor, critic, norm = build_actor_critic(3, 2, cfg.algo)
    loss = make_loss(actor, critic, cfg.algo)
    td = TensorDict(observation=torch.randn(5, 4, 3) * 10 + 5, action=torch.randn(5, 4, 2) * 0.05,
                    next=TensorDict(observation=torch.randn(5, 4, 3) * 10 + 5, reward=torch.zeros(5, 4, 1),
                                    done=torch.zeros(5, 4, 1, dtype=torch.bool),
                                    terminated=torch.zeros(5, 4, 1, dtype=torch.bool), batch_size=[5, 4]),
                    batch_size=[5, 4]).refine_names(None, "time")
    norm.update(td["observation"])
    refresh_log_prob(actor, loss, td)
    compute_advantages(loss, td)
    with torch.no_grad():
        direct = critic(td.select("observation").clone())["state_value"]
    torch.testing.assert_close(td["state_value"], direct)
    out = loss(td.reshape(-1))
    assert abs(float(out["kl_approx"])) < 1e-6  # behaviour log-probs refreshed under the new statistics


def test_kl_estimate_and_adaptive_actor_lr():
    # r = [0.5, 2]: E[r] - 1 - E[log r] = 0.25 - 0 ; matches (r - 1 - log r) averaged
    r = torch.tensor([0.5, 2.0])
    out = {"mean_ratio": r.mean(), "kl_approx": (-r.log()).mean()}
    torch.testing.assert_close(kl_estimate(out), (r - 1 - r.log()).mean())
    schedule = AdaptiveKL(0.01, factor=2.0, min_lr=1e-6, max_lr=1e-3)
    group = {"lr": 1e-4}
    schedule.step(group, 0.03)
    assert group["lr"] == pytest.approx(5e-5)
    schedule.step(group, 0.01)  # inside [kl/2, 2 kl]: unchanged
    assert group["lr"] == pytest.approx(5e-5)
    for _ in range(20):
        schedule.step(group, 0.001)
    assert group["lr"] == pytest.approx(1e-3)
    for _ in range(30):
        schedule.step(group, 1.0)
    assert group["lr"] == pytest.approx(1e-6)


def test_adaptive_kl_takes_its_target_and_bounds_from_the_algo_config():
    cfg = PPOCfg()
    schedule = AdaptiveKL.of(cfg)
    assert (schedule.desired_kl, schedule.min_lr, schedule.max_lr) == (cfg.desired_kl, cfg.actor_lr_min,
                                                                       cfg.actor_lr_max)
    assert AdaptiveKL.of(PPOCfg(desired_kl=None)) is None  # a fixed actor lr


def test_explained_variance():
    target = torch.tensor([1.0, 2.0, 3.0, 4.0])
    assert float(explained_variance(target, target)) == pytest.approx(1.0)
    assert float(explained_variance(target, torch.full_like(target, 2.5))) == pytest.approx(0.0)


# ---------------------------------------------------------------------------------------- toy env, evaluation
def test_toy_env_specs_and_partial_reset():
    env = ToyTrackingEnv(num_envs=4, seed=0)
    check_env_specs(env)
    env.reset()
    env.rand_step(env.reset())
    before = env.pos.clone()
    env.reset(TensorDict(_reset=torch.tensor([[True], [False], [False], [True]]), batch_size=[4]))
    assert torch.equal(env.pos[1:3], before[1:3]) and not torch.equal(env.pos[[0, 3]], before[[0, 3]])


def test_evaluate_counts_each_env_until_first_done():
    env = ToyTrackingEnv(num_envs=3, rsi=False, et=True, eval_horizon_steps=30, seed=0)
    still = lambda td: td.set("action", torch.zeros(3, 3))  # noqa: E731  (the target runs away: a "fall")
    result = evaluate(still, env)
    assert result["terminated_fraction"] == 1.0
    assert 1 <= result["episode_length"] < 30
    assert result["nr"] < result["episode_length"] / 30  # each step's reward < 1
    assert "tracking_error" in result
    # a perfect tracker: action = (target_next - pos) / (speed * dt), never falls, NR close to 1
    def tracker(td):
        pos = env.pos
        t = env.phase0[:, None] + env.omega * env.dt * (env.steps[:, None].float() + 1)
        target_next = 0.5 * torch.sin(t + env.dim_offsets)
        return td.set("action", ((target_next - pos) / (env.speed * env.dt)).clamp(-1, 1))
    result = evaluate(tracker, env)
    assert result["episode_length"] == 30 and result["terminated_fraction"] == 0.0
    assert result["nr"] > 0.99


# ---------------------------------------------------------------------------------------------------- trainer
def toy_cfg(tmp_path, **train):
    cfg = small_cfg(action_std=0.3, actor_lr=1e-3, num_epochs=3, num_minibatches=2)
    cfg.env.num_envs = 8
    cfg.train.steps_per_env = 16
    cfg.train.eval_every = 2
    cfg.train.eval_episodes = 4
    cfg.train.checkpoint_every = 2
    cfg.train.log_every = 0
    cfg.run_dir = str(tmp_path / "run")
    for key, value in train.items():
        cfg.train[key] = value
    return cfg


def press_ctrl_c_after(trainer: Trainer, iteration: int, presses: int = 1) -> None:
    """Make ``trainer`` receive ``presses`` SIGINTs right after its iteration ``iteration``."""
    step = trainer.train_iteration

    def interrupting_iteration():
        metrics = step()
        if trainer.iteration == iteration:
            for _ in range(presses):
                os.kill(os.getpid(), signal.SIGINT)
        return metrics

    trainer.train_iteration = interrupting_iteration


def test_trainer_writes_csv_tensorboard_and_checkpoints(tmp_path):
    cfg = toy_cfg(tmp_path, max_iterations=3)
    trainer = Trainer(cfg, make_toy_env, progress=False)
    result = trainer.run()
    trainer.close()
    run = tmp_path / "run"
    # Three iterations and the batch that filled the empty observation normaliser first.
    assert result["stop_reason"] == "max_iterations" and result["samples"] == 4 * 8 * 16
    rows = read_metrics(run / "metrics.csv")
    assert [r["iteration"] for r in rows] == [1, 2, 3]
    assert math.isnan(rows[0]["eval_nr"]) and 0.0 <= rows[1]["eval_nr"] <= 1.0
    for key in ("samples_per_s", "reward_mean", "loss_policy", "loss_critic", "kl_approx", "clip_fraction",
                "explained_variance", "episode_length_mean", "terminated_fraction", "eval_episode_length"):
        assert key in rows[0], key
    assert sorted(p.name for p in (run / "checkpoints").iterdir()) == ["ckpt_00000002.pt", "ckpt_00000003.pt"]
    assert list((run / "tb").glob("events.out.tfevents.*"))
    assert OmegaConf.load(run / "config.yaml").env.num_envs == 8


def test_trainer_checkpoints_the_precision_auto_resolved_to(tmp_path, monkeypatch):
    from mimic.algos.checkpoint import load_latest
    from mimic.algos.policy_io import load_policy

    monkeypatch.setattr(networks, "cpu_has_native_bf16", lambda: True)
    cfg = toy_cfg(tmp_path, max_iterations=1, eval_every=0)
    cfg.algo.hidden_precision = "auto"
    trainer = Trainer(cfg, make_toy_env, progress=False)
    trainer.run()
    trainer.close()
    assert any(isinstance(m, MixedPrecisionMLP) for m in trainer.actor.modules())
    _, state = load_latest(tmp_path / "run", map_location="cpu")
    assert state["config"]["algo"]["hidden_precision"] == "bfloat16"
    # A machine whose auto would give float32 still replays the policy as it was trained.
    monkeypatch.setattr(networks, "cpu_has_native_bf16", lambda: False)
    loaded = load_policy(tmp_path / "run", make_toy_env(num_envs=2, eval_mode=True, seed=0))
    assert any(isinstance(m, MixedPrecisionMLP) for m in loaded.actor.modules())


def test_trainer_stops_on_samples_and_wall_clock(tmp_path):
    trainer = Trainer(toy_cfg(tmp_path, max_samples=300, eval_every=0), make_toy_env, progress=False)
    assert trainer.run()["samples"] == 384  # 3 iterations of 128 reach 300
    trainer.close()
    trainer = Trainer(toy_cfg(tmp_path / "w", max_wall_seconds=1e-9, eval_every=0), make_toy_env, progress=False)
    out = trainer.run()
    trainer.close()
    assert out["stop_reason"] == "max_wall_seconds" and out["iteration"] == 1


@pytest.mark.parametrize("precision", PRECISIONS)
def test_reward_rises_on_toy_env(tmp_path, precision):
    """24 iterations learn to track the target. The untrained policy's mean training reward is 0.62 and its
    evaluation NR 0.25 whatever the precision and seed; seeds 0-2 measured on a Xeon without native bfloat16
    (float32 / bfloat16): reward gains (last three iterations over the first three) +0.153 +0.178 +0.199 /
    +0.182 +0.139 +0.217, final NR 0.98 0.93 0.98 / 0.82 0.995 0.86; an AMD EPYC's float32 arithmetic gave +0.140.
    The bounds sit about halfway between untrained and the weakest of those runs, so no CPU's rounding decides."""
    cfg = toy_cfg(tmp_path, max_iterations=24, eval_every=0, checkpoint_every=0)
    cfg.env.num_envs = 32
    cfg.algo.actor_hidden = [64, 64]
    cfg.algo.critic_hidden = [64, 64]
    cfg.algo.hidden_precision = precision
    cfg.train.steps_per_env = 32
    torch.set_flush_denormal(True)
    trainer = Trainer(cfg, make_toy_env, progress=False)
    trainer.run()
    final = trainer.evaluate()
    trainer.close()
    rows = read_metrics(tmp_path / "run" / "metrics.csv")
    first = sum(r["reward_mean"] for r in rows[:3]) / 3
    last = sum(r["reward_mean"] for r in rows[-3:]) / 3
    assert last > first + 0.07, (first, last)
    assert final["eval_nr"] > 0.55, final
