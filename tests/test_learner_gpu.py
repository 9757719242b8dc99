"""The learner on CUDA (toy env on the GPU): training, evaluation, checkpoint and resume stay on the device."""

import pytest
import torch

from mimic.algos.checkpoint import load_latest
from mimic.algos.logger import read_metrics
from mimic.algos.trainer import TIME_METRICS, Trainer
from mimic.envs.toy_env import make_toy_env
from tests.test_ppo import toy_cfg

pytestmark = [
    pytest.mark.gpu,
    pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA device"),
]


def cuda_env(**kwargs):
    return make_toy_env(device="cuda:0", **kwargs)


def test_trainer_runs_and_resumes_on_cuda(tmp_path):
    full = Trainer(toy_cfg(tmp_path / "a", max_iterations=4), cuda_env, progress=False)
    assert full.device.type == "cuda"
    assert all(p.device.type == "cuda" for p in full.actor.parameters())
    assert full.normalizer.sum.device.type == "cuda"
    full.run()
    full.close()
    state = load_latest(tmp_path / "a" / "run", map_location="cpu")[1]
    assert "cuda" in state["rng"]

    first = Trainer(toy_cfg(tmp_path / "b", max_iterations=2), cuda_env, progress=False)
    first.run()
    first.close()
    cfg = toy_cfg(tmp_path / "b", max_iterations=4)
    cfg.resume, cfg.run_dir = str(tmp_path / "b" / "run"), None
    resumed = Trainer(cfg, cuda_env, progress=False)
    resumed.run()
    resumed.close()
    drop = set(TIME_METRICS)
    rows_a = [
        {k: v for k, v in r.items() if k not in drop} for r in read_metrics(tmp_path / "a" / "run" / "metrics.csv")
    ]
    rows_b = [
        {k: v for k, v in r.items() if k not in drop} for r in read_metrics(tmp_path / "b" / "run" / "metrics.csv")
    ]
    assert [r["iteration"] for r in rows_b] == [1, 2, 3, 4]
    for ra, rb in zip(rows_a, rows_b):  # CUDA kernels may differ in the last bits; the runs must agree closely
        for key in ra:
            assert rb[key] == pytest.approx(ra[key], rel=1e-3, abs=1e-5, nan_ok=True), key


def test_reward_rises_on_cuda(tmp_path):
    cfg = toy_cfg(tmp_path, max_iterations=24, eval_every=0, checkpoint_every=0)
    cfg.env.num_envs = 256
    cfg.train.steps_per_env = 16
    trainer = Trainer(cfg, cuda_env, progress=False)
    trainer.run()
    final = trainer.evaluate()
    trainer.close()
    rows = read_metrics(tmp_path / "run" / "metrics.csv")
    assert sum(r["reward_mean"] for r in rows[-3:]) / 3 > sum(r["reward_mean"] for r in rows[:3]) / 3 + 0.1
    assert final["eval_nr"] > 0.5
    print("cuda samples/s", [round(r["samples_per_s"]) for r in rows[-5:]])
