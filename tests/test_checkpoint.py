"""Checkpoints: atomic writes, keep-last-K, corrupted-file fallback, RNG snapshot, exact resume, Ctrl-C."""

import os
import random
import signal

import numpy as np
import pytest
import torch
from tensordict import TensorDict

from mimic.algos.checkpoint import (
    CheckpointError,
    capture_rng,
    list_checkpoints,
    load_checkpoint,
    load_latest,
    resolve_resume,
    restore_rng,
    save_checkpoint,
)
from mimic.algos.logger import read_metrics
from mimic.algos.networks import build_actor_critic
from mimic.algos.trainer import TIME_METRICS, Trainer
from mimic.envs.toy_env import ToyTrackingEnv, make_toy_env
from tests.test_ppo import press_ctrl_c_after, small_cfg, toy_cfg


def minimal_state(iteration, **extra):
    return {"iteration": iteration, "samples": 10 * iteration, "actor": {"w": torch.full((3,), float(iteration))},
            "critic": {}, "optimizer": {}, "rng": capture_rng(), "config": {"seed": 0}, **extra}


def test_save_is_atomic_and_keeps_last_k(tmp_path):
    for it in range(1, 6):
        save_checkpoint(tmp_path, minimal_state(it), keep=3)
    assert [p.name for p in list_checkpoints(tmp_path)] == [f"ckpt_{i:08d}.pt" for i in (3, 4, 5)]
    assert not [p for p in (tmp_path / "checkpoints").iterdir() if p.suffix == ".tmp"]
    path, state = load_latest(tmp_path)
    assert path.name == "ckpt_00000005.pt" and state["iteration"] == 5


def test_failed_write_leaves_previous_checkpoint_and_no_temp_file(tmp_path):
    save_checkpoint(tmp_path, minimal_state(1))

    class Unpicklable:
        def __reduce__(self):
            raise RuntimeError("disk full (simulated)")

    with pytest.raises(RuntimeError, match="simulated"):
        save_checkpoint(tmp_path, minimal_state(2, bad=Unpicklable()))
    assert [p.name for p in (tmp_path / "checkpoints").iterdir()] == ["ckpt_00000001.pt"]
    assert load_latest(tmp_path)[1]["iteration"] == 1


def test_corrupted_newest_falls_back_with_warning_naming_it(tmp_path):
    save_checkpoint(tmp_path, minimal_state(1))
    newest = save_checkpoint(tmp_path, minimal_state(2))
    newest.write_bytes(newest.read_bytes()[:100])  # truncated, as by a crash of a non-atomic writer
    with pytest.warns(RuntimeWarning, match="ckpt_00000002.pt"):
        path, state = load_latest(tmp_path)
    assert path.name == "ckpt_00000001.pt" and state["iteration"] == 1
    with pytest.raises(CheckpointError, match="ckpt_00000002.pt.*unreadable"):
        resolve_resume(newest)


def test_no_valid_checkpoint_is_a_clear_error(tmp_path):
    with pytest.raises(CheckpointError, match="no checkpoint found"):
        load_latest(tmp_path)
    path = save_checkpoint(tmp_path, minimal_state(1))
    path.write_bytes(b"not a checkpoint")
    torch.save({"iteration": 3}, tmp_path / "checkpoints" / "ckpt_00000003.pt")  # readable but incomplete
    with pytest.warns(RuntimeWarning), pytest.raises(CheckpointError, match="none of the 2 checkpoints"):
        load_latest(tmp_path)
    with pytest.raises(CheckpointError, match="missing"):
        load_checkpoint(tmp_path / "checkpoints" / "ckpt_00000003.pt")
    with pytest.raises(CheckpointError, match="neither"):
        resolve_resume(tmp_path / "does_not_exist")


def test_resolve_resume_accepts_run_dir_checkpoint_dir_and_file(tmp_path):
    save_checkpoint(tmp_path, minimal_state(4))
    for target in (tmp_path, tmp_path / "checkpoints", tmp_path / "checkpoints" / "ckpt_00000004.pt"):
        path, run_dir, state = resolve_resume(target)
        assert run_dir == tmp_path and path.name == "ckpt_00000004.pt" and state["iteration"] == 4


def test_rng_snapshot_restores_all_streams():
    torch.manual_seed(3), np.random.seed(3), random.seed(3)
    state = capture_rng()
    first = (torch.rand(3), np.random.rand(3), random.random())
    torch.rand(5), np.random.rand(7), random.random()
    restore_rng(state)
    second = (torch.rand(3), np.random.rand(3), random.random())
    assert torch.equal(first[0], second[0]) and np.array_equal(first[1], second[1]) and first[2] == second[2]


def test_normalizer_round_trip_through_checkpoint(tmp_path):
    cfg = small_cfg()
    actor, critic, norm = build_actor_critic(5, 2, cfg.algo)
    norm.update(torch.randn(100, 5) * 4 + 2)
    save_checkpoint(tmp_path, minimal_state(1, actor=actor.state_dict(), critic=critic.state_dict()))
    actor2, critic2, norm2 = build_actor_critic(5, 2, cfg.algo)
    state = load_latest(tmp_path)[1]
    actor2.load_state_dict(state["actor"])
    critic2.load_state_dict(state["critic"])
    td = TensorDict(observation=torch.randn(7, 5) * 4, batch_size=[7])
    assert torch.equal(norm2.count, norm.count) and torch.equal(norm2.std, norm.std)
    assert torch.equal(actor2.module[0](td.clone())["loc"], actor.module[0](td.clone())["loc"])
    assert torch.equal(critic2(td.clone())["state_value"], critic(td.clone())["state_value"])


def _comparable(rows):
    return [{k: v for k, v in r.items() if k not in TIME_METRICS} for r in rows]


def test_resume_reproduces_uninterrupted_run_exactly(tmp_path):
    full = Trainer(toy_cfg(tmp_path / "a", max_iterations=4), make_toy_env, progress=False)
    full.run()
    full_weights = {k: v.clone() for k, v in full.actor.state_dict().items()}
    full.close()

    first = Trainer(toy_cfg(tmp_path / "b", max_iterations=2), make_toy_env, progress=False)
    first.run()
    first.close()
    cfg = toy_cfg(tmp_path / "b", max_iterations=4)
    cfg.resume = str(tmp_path / "b" / "run")
    cfg.run_dir = None  # continue in the resumed run's directory
    resumed = Trainer(cfg, make_toy_env, progress=False)
    assert resumed.iteration == 2 and resumed.samples == (2 + 1) * 8 * 16  # + the normaliser's warm-up batch
    resumed.run()
    resumed_weights = resumed.actor.state_dict()
    resumed.close()

    rows_full = read_metrics(tmp_path / "a" / "run" / "metrics.csv")
    rows_resumed = read_metrics(tmp_path / "b" / "run" / "metrics.csv")
    assert [r["iteration"] for r in rows_resumed] == [1, 2, 3, 4]
    assert _comparable(rows_resumed) == _comparable(rows_full)  # bit-identical metrics, eval included
    for key, value in full_weights.items():
        assert torch.equal(value, resumed_weights[key]), key


def test_runs_in_one_process_do_not_share_state(tmp_path):
    """Hydra's basic launcher runs sweep jobs in one process: a Trainer must seed everything itself."""
    rows = []
    for name in ("first", "second"):
        trainer = Trainer(toy_cfg(tmp_path / name, max_iterations=2), make_toy_env, progress=False)
        trainer.run()
        trainer.close()
        rows.append(_comparable(read_metrics(tmp_path / name / "run" / "metrics.csv")))
    assert rows[0] == rows[1]


def test_resume_drops_log_rows_after_the_checkpoint(tmp_path):
    trainer = Trainer(toy_cfg(tmp_path, max_iterations=3, checkpoint_every=2, keep_checkpoints=5), make_toy_env,
                      progress=False)
    trainer.run()
    trainer.close()
    os.remove(tmp_path / "run" / "checkpoints" / "ckpt_00000003.pt")  # as if killed before the exit save
    cfg = toy_cfg(tmp_path, max_iterations=2)
    cfg.resume = str(tmp_path / "run")
    resumed = Trainer(cfg, make_toy_env, progress=False)
    resumed.close()
    assert [r["iteration"] for r in read_metrics(tmp_path / "run" / "metrics.csv")] == [1, 2]


def test_fresh_run_refuses_a_directory_with_checkpoints(tmp_path):
    save_checkpoint(tmp_path / "run", minimal_state(1))
    with pytest.raises(CheckpointError, match="resume="):
        Trainer(toy_cfg(tmp_path), make_toy_env, progress=False)


class NoResumeToyEnv(ToyTrackingEnv):
    """An env that does not offer the optional resume protocol."""

    get_resume_state = None
    set_resume_state = None


def test_env_without_resume_protocol_resumes_with_warning(tmp_path):
    def plain_env(num_envs=None, eval_mode=False, seed=None):
        return NoResumeToyEnv(num_envs=num_envs, rsi=not eval_mode, seed=seed)

    trainer = Trainer(toy_cfg(tmp_path, max_iterations=1), plain_env, progress=False)
    trainer.run()
    trainer.close()
    assert load_latest(tmp_path / "run")[1]["env_state"] is None
    cfg = toy_cfg(tmp_path, max_iterations=2)
    cfg.resume = str(tmp_path / "run")
    with pytest.warns(RuntimeWarning, match="not bit-identically"):
        resumed = Trainer(cfg, plain_env, progress=False)
    assert resumed.run()["iteration"] == 2
    resumed.close()


def test_sigint_saves_and_exits_cleanly(tmp_path):
    trainer = Trainer(toy_cfg(tmp_path, max_iterations=50, checkpoint_every=0, eval_every=0), make_toy_env,
                      progress=False)
    press_ctrl_c_after(trainer, 2)  # Ctrl-C during iteration 2
    before = signal.getsignal(signal.SIGINT)
    result = trainer.run()
    trainer.close()
    assert result["stop_reason"] == "interrupted" and result["iteration"] == 2
    assert [p.name for p in list_checkpoints(tmp_path / "run")] == ["ckpt_00000002.pt"]
    assert signal.getsignal(signal.SIGINT) is before
