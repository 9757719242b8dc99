"""The released recipe's options besides the reward and the root sync: the annealed time limit and the clipped
advantages (the tracking-error termination is in test_root_sync.py)."""

import functools

import pytest
import torch
from omegaconf import OmegaConf

from mimic.algos.distributed import SingleProcess
from mimic.algos.networks import build_actor_critic
from mimic.algos.ppo import PPOUpdater, clipped_advantages, compute_advantages, make_loss, make_optimizer
from mimic.algos.rollout import Rollouts
from mimic.algos.trainer import Trainer, annealed_time_limit
from mimic.config import EnvCfg, compose_config
from mimic.envs.factory import make_env
from mimic.envs.toy_env import make_toy_env
from mimic.errors import ConfigError
from tests.test_ppo import toy_cfg


def test_annealed_time_limit_by_hand():
    """The release's humanoid args: 0.5 s -> 20 s over 32M samples, annealer t ** 4."""
    cfg = OmegaConf.structured(EnvCfg(time_limit_s=20.0, time_limit_start_s=0.5, time_limit_anneal_samples=32_000_000,
                                      time_limit_anneal_power=4.0))
    assert annealed_time_limit(cfg, 0) == 0.5
    assert annealed_time_limit(cfg, 16_000_000) == pytest.approx(0.5 + 19.5 * 0.0625)
    assert annealed_time_limit(cfg, 32_000_000) == 20.0
    assert annealed_time_limit(cfg, 64_000_000) == 20.0
    cfg.time_limit_anneal_power = 1.0
    assert annealed_time_limit(cfg, 8_000_000) == pytest.approx(0.5 + 19.5 * 0.25)
    cfg.time_limit_start_s = None
    assert annealed_time_limit(cfg, 8_000_000) is None


def test_the_trainer_anneals_the_training_envs_time_limit(tmp_path):
    cfg = compose_config("env.num_envs=4", "train.steps_per_env=8", "train.max_iterations=2", "train.eval_every=0",
                         "env.time_limit_start_s=0.2", "env.time_limit_anneal_samples=64", "env.time_limit_s=2.0",
                         "env.time_limit_anneal_power=1.0", f"run_dir={tmp_path}")
    trainer = Trainer(cfg, functools.partial(make_env, cfg), progress=False)
    try:
        assert trainer.env.max_steps == 60  # built with time_limit_s
        trainer.warm_up_normalizer()  # 0 samples before it: 0.2 s = 6 steps, and at most 6 steps it lasted
        assert trainer.env.max_steps == 6
        metrics = trainer.train_iteration()  # 32 samples of 64: 0.2 + 1.8 * 0.5 = 1.1 s = 33 steps
        assert metrics["time_limit_s"] == pytest.approx(1.1)
        assert trainer.env.max_steps == 33
    finally:
        trainer.close()


def test_an_env_without_a_time_limit_setter_is_refused(tmp_path):
    cfg = toy_cfg(tmp_path, max_iterations=1)
    cfg.env.time_limit_start_s = 0.5
    trainer = Trainer(cfg, make_toy_env, progress=False)
    try:
        with pytest.raises(ConfigError, match="time_limit_start_s"):
            trainer.train_iteration()
    finally:
        trainer.close()


def test_clipped_advantages_by_hand():
    adv = torch.tensor([0.0, 0.0, 0.0, 0.0, 100.0])
    # mean 20, Bessel std sqrt((4 * 400 + 6400) / 4) = sqrt(2000)
    std = 2000.0 ** 0.5
    out = clipped_advantages(adv, 1.0, SingleProcess())
    assert torch.allclose(out, torch.tensor([-20 / std] * 4 + [1.0]), atol=1e-6)
    assert torch.allclose(clipped_advantages(adv, 4.0, SingleProcess())[-1], torch.tensor(80 / std), atol=1e-6)


def test_the_update_clips_batch_standardised_advantages(tmp_path):
    cfg = toy_cfg(tmp_path)
    cfg.algo.advantage_clip = 0.5
    env = make_toy_env(num_envs=8, eval_mode=False, seed=0)
    actor, critic, _ = build_actor_critic(env.observation_spec["observation"].shape[-1], env.action_spec.shape[-1],
                                          cfg.algo, action_spec=env.action_spec)
    loss = make_loss(actor, critic, cfg.algo)
    updater = PPOUpdater(actor, critic, loss, make_optimizer(actor, critic, cfg.algo), cfg.algo)
    assert loss.normalize_advantage is False  # the batch-wide standardisation replaces the per-minibatch one
    data = Rollouts(env, actor, 16).collect()
    compute_advantages(loss, data)
    expected = clipped_advantages(data["advantage"].reshape(-1, 1), 0.5, SingleProcess())
    seen = []

    class Spy:
        def __init__(self, inner):
            self.inner = inner

        def __getattr__(self, name):
            return getattr(self.inner, name)

        def __call__(self, batch):
            seen.append(batch["advantage"].clone())
            return self.inner(batch)

    updater.loss = Spy(loss)
    updater.update(data)
    minibatches = torch.cat(seen)
    assert float(minibatches.abs().max()) <= 0.5 + 1e-6
    # every minibatch draws from the batch's clipped advantages
    assert torch.isin(minibatches, expected).all()
    assert float(expected.abs().max()) == pytest.approx(0.5)
