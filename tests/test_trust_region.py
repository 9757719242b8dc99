"""PPO stays in its trust region on the humanoid walk at the default settings.

Before the fix the first update of a fresh run had KL 11.8-21.3 and clip fraction 0.88 and the next batch's reward
was half the first's (0.51 -> 0.23): the observation normaliser's first statistics changed the policy between
collecting a batch and updating on it, and the last actor layer's initial weights gave offsets of many stds once
the inputs were normalised. The bounds below sit far from both regimes (fixed: KL 0.022-0.031, clip fraction
0.23-0.30, reward 0.50 -> 0.55 on this box, in float32 and bfloat16 alike: the zero last actor layer makes the
first batch the same in both, and the later ones differ in the fourth digit), so no CPU's rounding decides them.
Both precisions run, pinned, rather than the one ``auto`` picks on this CPU.
"""

from __future__ import annotations

import functools

import pytest

from mimic.algos.trainer import Trainer
from mimic.envs.factory import make_env
from tests.env_config import compose_config
from tests.test_ppo import PRECISIONS


@pytest.mark.parametrize("precision", PRECISIONS)
def test_first_updates_of_humanoid_walk_stay_near_the_kl_target(tmp_path, precision):
    cfg = compose_config("env.num_envs=64", "env.shard_size=32", "train.steps_per_env=16", "train.max_iterations=3",
                         "train.eval_every=0", "train.checkpoint_every=0", "train.log_every=0",
                         f"algo.hidden_precision={precision}", f"run_dir={tmp_path / 'run'}")
    trainer = Trainer(cfg, functools.partial(make_env, cfg), progress=False)
    try:
        trainer.warm_up_normalizer()
        first, second, third = (trainer.train_iteration() for _ in range(3))
    finally:
        trainer.close()
    target = float(cfg.algo.desired_kl)
    assert first["kl"] <= 2.0 * target, first
    # The batch after the first update was collected by the updated policy: it must not have fallen apart.
    assert second["reward_mean"] >= 0.8 * first["reward_mean"], (first["reward_mean"], second["reward_mean"])
    for metrics in (first, second, third):
        assert 0.02 <= metrics["clip_fraction"] <= 0.4, metrics["clip_fraction"]
        assert metrics["kl"] <= 3.0 * target, metrics["kl"]
