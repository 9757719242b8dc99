"""Trainer: the caller's config stays as given; checkpoints of the collector-based trainer still resume exactly."""

import copy

import torch
from omegaconf import OmegaConf

from mimic.algos.checkpoint import list_checkpoints, load_checkpoint, save_checkpoint
from mimic.algos.logger import read_metrics
from mimic.algos.trainer import TIME_METRICS, Trainer
from mimic.envs.toy_env import make_toy_env
from tests.test_ppo import toy_cfg


def test_trainer_leaves_the_callers_config_unchanged(tmp_path):
    cfg = toy_cfg(tmp_path, max_iterations=1, eval_every=1)
    cfg.algo.hidden_precision = "auto"  # the trainer resolves it, in its own copy
    before = copy.deepcopy(cfg)
    trainer = Trainer(cfg, make_toy_env, progress=False)
    trainer.run()
    trainer.close()
    assert trainer.iteration == 1
    assert cfg == before and OmegaConf.to_yaml(cfg) == OmegaConf.to_yaml(before)
    assert trainer.cfg.algo.hidden_precision != "auto"


def _comparable(rows, without=()):
    return [{k: v for k, v in r.items() if k not in TIME_METRICS and k not in without} for r in rows]


def test_checkpoint_of_the_collector_based_trainer_resumes_exactly(tmp_path):
    """Checkpoints written before mimic.algos.rollout hold TorchRL's collector carrier and the trainer's per-env
    step counters instead of the rollout state; such a run goes on as it would have (only the in-flight episodes'
    returns, not kept then, count from the resume)."""
    full = Trainer(toy_cfg(tmp_path / "a", max_iterations=4), make_toy_env, progress=False)
    full.run()
    full.close()

    first = Trainer(toy_cfg(tmp_path / "b", max_iterations=2), make_toy_env, progress=False)
    first.run()
    first.close()
    path = list_checkpoints(tmp_path / "b" / "run")[-1]
    state = load_checkpoint(path)
    carrier = state.pop("rollout")["carrier"]
    state["episode_steps"] = carrier.pop("step_count").reshape(-1)
    del carrier["episode_reward"]
    state["collector_carrier"] = carrier
    path.unlink()
    save_checkpoint(tmp_path / "b" / "run", state)

    cfg = toy_cfg(tmp_path / "b", max_iterations=4)
    cfg.resume = str(tmp_path / "b" / "run")
    cfg.run_dir = None
    resumed = Trainer(cfg, make_toy_env, progress=False)
    resumed.run()
    resumed.close()
    assert resumed.iteration == 4
    rows_full = read_metrics(tmp_path / "a" / "run" / "metrics.csv")
    rows_resumed = read_metrics(tmp_path / "b" / "run" / "metrics.csv")
    assert _comparable(rows_resumed, without=("episode_return_mean",)) == _comparable(
        rows_full, without=("episode_return_mean",))
    for key, value in full.actor.state_dict().items():
        assert torch.equal(value, resumed.actor.state_dict()[key]), key
