"""Runs that cannot be lost or silently corrupted.

* a resumed run takes its config from the run; the command line may change only ``RESUME_SAFE_KEYS``;
* budgets are totals across resumes, and one already reached is an error that says so;
* checkpoints are checksummed, verified on load and finite on save and load (a fuzz of damaged files), training
  stops on NaN keeping the last good checkpoint, pruning keeps the newest verified one;
* checkpoints by wall-clock too (a SIGKILL loses at most about ``checkpoint_every_s``);
* config values checked where declared, unknown keys refused also with ``+``;
* user errors are one line without a traceback, failed invocations leave no run directory, Warp / MuJoCo
  messages go to the log.
"""

import logging
import math
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from mimic import CONF_DIR, PROJECT_ROOT
from mimic.algos.checkpoint import (
    CheckpointError,
    NonFiniteCheckpoint,
    atomic_torch_save,
    capture_rng,
    checkpoint_path,
    list_checkpoints,
    load_checkpoint,
    load_latest,
    save_checkpoint,
)
from mimic.algos.logger import read_metrics
from mimic.algos.networks import build_actor_critic
from mimic.algos.ppo import PPOUpdater, make_loss, make_optimizer
from mimic.algos.trainer import Trainer
from mimic.cli import one_line_errors, remove_empty_run_dir
from mimic.config import RESUME_SAFE_KEYS, config_for_resume, register_configs, validate_config
from mimic.envs.toy_env import ToyTrackingEnv, make_toy_env
from mimic.errors import Aborted, BudgetReached, ConfigError, NonFiniteError
from tests.subprocesses import sigint_as_from_a_terminal
from tests.test_ppo import press_ctrl_c_after, small_cfg, toy_cfg

register_configs()  # these tests call Hydra's compose themselves


def compose_cfg(overrides=()):
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        return compose("config", overrides=list(overrides))


def plain(cfg):
    return OmegaConf.to_container(cfg, resolve=True, enum_to_str=True)


# ------------------------------------------------------------------------------------------ config values
@pytest.mark.parametrize("override, key", [
    ("env.num_envs=0", "env.num_envs=0"), ("env.num_envs=-4", "env.num_envs=-4"),
    ("train.max_iterations=-1", "train.max_iterations=-1"), ("train.checkpoint_every_s=-1", "checkpoint_every_s"),
    ("algo.gamma=1.5", "algo.gamma=1.5"), ("algo.actor_hidden=[64,0]", "algo.actor_hidden"),
    ("env.layout=grid", "env.layout='grid'"), ("algo.num_minibatches=0", "algo.num_minibatches=0"),
])
def test_bad_values_name_their_key(override, key):
    with pytest.raises(ConfigError, match=key.replace("[", r"\[")):
        validate_config(compose_cfg([override]))


def test_keys_added_with_plus_are_refused_in_typed_sections():
    validate_config(compose_cfg())  # the defaults pass
    with pytest.raises(ConfigError, match=r"unknown config key 'env.num_env' \(did you mean 'env.num_envs'\?\)"):
        validate_config(compose_cfg(["+env.num_env=3"]))
    with pytest.raises(ConfigError, match="unknown config key 'nonsense'"):
        validate_config(compose_cfg(["+nonsense=1"]))
    with pytest.raises(ConfigError, match=r"unknown config key 'character.extra_gain'"):  # the groups are typed too
        validate_config(compose_cfg(["+character.extra_gain=2.0"]))


# ------------------------------------------------------------------------------------------ resume config
BENCH_LIKE = ["skill=backflip", "env.rsi=false", "env.num_envs=32", "seed=0", "train.checkpoint_every=50",
              "env.device=cpu"]


def saved_run(overrides):
    """What a run started with ``overrides`` saves as its config (resolved, plain)."""
    return plain(compose_cfg(overrides))


def test_resume_takes_the_runs_own_config_and_only_safe_changes():
    saved = saved_run(BENCH_LIKE)
    cli = ["resume=/r", "train.max_iterations=500", "train.eval_every=3", "env.device=cuda"]
    cfg = config_for_resume(saved, compose_cfg(cli), cli, "/r", CONF_DIR)
    # The run's own problem although the command line's defaults say walk / 128 envs / RSI on:
    assert cfg.skill.name == "backflip" and cfg.env.num_envs == 32 and cfg.env.rsi is False
    assert cfg.train.max_iterations == 500 and cfg.train.eval_every == 3 and cfg.env.device == "cuda"
    assert cfg.resume == "/r" and cfg.run_dir == "/r"


def test_resume_refuses_unsafe_changes_naming_key_and_the_runs_value():
    saved = saved_run(BENCH_LIKE)
    for override, message in [("env.num_envs=64", "env.num_envs=64 (the run has env.num_envs=32)"),
                              ("skill=walk", "skill=walk (the run has skill.name='backflip'"),
                              ("algo.actor_lr=0.1", "the run has algo.actor_lr=1e-06"),
                              ("+character.extra_gain=2.0", "the run has character.extra_gain=(not set)"),
                              ("run_dir=/elsewhere", "run_dir=/elsewhere (a resumed run continues in its own")]:
        cli = ["resume=/r", override]
        with pytest.raises(ConfigError, match=message.replace("(", r"\(").replace(")", r"\)")) as info:
            config_for_resume(saved, compose_cfg(cli), cli, "/r", CONF_DIR)
        assert "train.max_iterations" in str(info.value)  # says what may change
    assert "train.max_wall_seconds" in RESUME_SAFE_KEYS and "env.num_envs" not in RESUME_SAFE_KEYS


def test_bench_skills_resume_command_is_accepted():
    """bench_skills train resumes with the overrides of the first start plus resume= and its budget."""
    from mimic.bench import launch as bench

    class Args:
        device, checkpoint_every, seed, num_envs = "cpu", 50, 0, 32

    spec = bench.RunSpec.parse("backflip_no_rsi 600 skill=backflip env.rsi=false")
    first = bench.train_command(spec, Path("/root"), Args, ["train.eval_every=25"])[2:]
    saved = saved_run([o for o in first if not o.startswith("hydra.")])
    again = [*first, "resume=/root/backflip_no_rsi", "train.max_wall_seconds=900"]
    cfg = config_for_resume(saved, compose_cfg(again), again, "/root/backflip_no_rsi", CONF_DIR)
    assert cfg.train.max_wall_seconds == 900 and cfg.skill.name == "backflip" and cfg.env.rsi is False


def test_trainer_refuses_to_resume_with_another_problem(tmp_path):
    first = Trainer(toy_cfg(tmp_path, max_iterations=1), make_toy_env, progress=False)
    first.run()
    first.close()
    cfg = toy_cfg(tmp_path, max_iterations=3)
    cfg.resume, cfg.env.num_envs = str(tmp_path / "run"), 4
    with pytest.raises(ConfigError, match="env.num_envs: the run has 8, this config 4"):
        Trainer(cfg, make_toy_env, progress=False)


def test_budget_already_reached_is_an_error_that_says_budgets_are_totals(tmp_path):
    first = Trainer(toy_cfg(tmp_path, max_iterations=2), make_toy_env, progress=False)
    first.run()
    first.close()
    cfg = toy_cfg(tmp_path, max_iterations=2)
    cfg.resume = str(tmp_path / "run")
    resumed = Trainer(cfg, make_toy_env, progress=False)
    with pytest.raises(BudgetReached, match=r"max_iterations=2 is reached .*iteration 2.*totals.*max_iterations=102"):
        resumed.run()
    resumed.close()
    assert [p.name for p in list_checkpoints(tmp_path / "run")] == ["ckpt_00000002.pt"]


# ------------------------------------------------------------------------------------ checkpoints: fuzz
def realistic_state(iteration, scale=1.0):
    torch.manual_seed(iteration)
    cfg = small_cfg()
    actor, critic, norm = build_actor_critic(6, 2, cfg.algo)
    norm.update(torch.randn(50, 6) * scale)
    optim = make_optimizer(actor, critic, cfg.algo)
    sum(p.sum() for p in list(actor.parameters()) + list(critic.parameters())).backward()
    optim.step()
    return {"iteration": iteration, "samples": 10 * iteration, "wall_time": 1.0 * iteration,
            "actor": actor.state_dict(), "critic": critic.state_dict(), "optimizer": optim.state_dict(),
            "rng": capture_rng(), "config": {"seed": 0}}


def damage(data: bytes, rng: random.Random) -> tuple[str, bytes]:
    kind = rng.choice(["truncate", "overwrite", "overwrite_block", "append", "trailer"])
    if kind == "truncate":
        return kind, data[:rng.randrange(0, len(data))]
    if kind == "overwrite":
        i = rng.randrange(len(data))
        return kind, data[:i] + bytes([data[i] ^ (1 << rng.randrange(8))]) + data[i + 1:]
    if kind == "overwrite_block":
        i = rng.randrange(len(data) - 64)
        return kind, data[:i] + bytes(rng.randrange(256) for _ in range(64)) + data[i + 64:]
    if kind == "append":
        return kind, data + b"\0" * rng.randrange(1, 100)
    i = len(data) - rng.randrange(1, 49)  # one bit of the checksum trailer
    return kind, data[:i] + bytes([data[i] ^ 1]) + data[i + 1:]


def test_fuzzed_checkpoints_are_refused_and_load_latest_falls_back(tmp_path):
    good = save_checkpoint(tmp_path, realistic_state(1))
    newest = checkpoint_path(tmp_path, 2)
    pristine = save_checkpoint(tmp_path, realistic_state(2)).read_bytes()
    rng = random.Random(17)
    kinds = set()
    for _ in range(40):
        kind, data = damage(pristine, rng)
        kinds.add(kind)
        newest.write_bytes(data)
        with pytest.raises(CheckpointError, match="ckpt_00000002.pt"):
            load_checkpoint(newest)
        with pytest.warns(RuntimeWarning, match="ckpt_00000002.pt"):
            path, state = load_latest(tmp_path)
        assert path == good and state["iteration"] == 1
    assert kinds == {"truncate", "overwrite", "overwrite_block", "append", "trailer"}


@pytest.mark.parametrize("section, key", [("actor", "module.0.module.1.0.weight"), ("critic", "module.0.sumsq"),
                                          ("actor", "module.0.module.0.count"), ("optimizer", "exp_avg")])
def test_nan_checkpoints_are_refused_on_save_and_on_load(tmp_path, section, key):
    save_checkpoint(tmp_path, realistic_state(1))
    state = realistic_state(2)
    target = state[section]
    if section == "optimizer":
        target = target["state"][0]
    name = next(k for k in target if k.endswith(key))
    target[name] = torch.full_like(target[name], math.nan)
    with pytest.raises(NonFiniteCheckpoint, match=f"{section}.*{name}"):
        save_checkpoint(tmp_path, state)  # nothing written
    assert [p.name for p in (tmp_path / "checkpoints").iterdir()] == ["ckpt_00000001.pt"]
    # Written anyway (bypassing the check, with a valid checksum): refused on load, the previous one is used.
    atomic_torch_save({"format_version": 2, **state}, checkpoint_path(tmp_path, 2))
    with pytest.raises(NonFiniteCheckpoint, match="non-finite"):
        load_checkpoint(checkpoint_path(tmp_path, 2))
    with pytest.warns(RuntimeWarning, match="non-finite"):
        assert load_latest(tmp_path)[1]["iteration"] == 1


def test_pruning_never_deletes_the_newest_verified_checkpoint(tmp_path):
    save_checkpoint(tmp_path, realistic_state(1))
    checkpoint_path(tmp_path, 3).write_bytes(b"damaged")  # higher number, unusable
    written = save_checkpoint(tmp_path, realistic_state(2), keep=1)  # keeps the new one, not just the "newest" name
    assert written.exists()
    with pytest.warns(RuntimeWarning, match="ckpt_00000003.pt"):
        assert load_latest(tmp_path)[0] == written


def test_legacy_checkpoints_without_checksum_still_load(tmp_path):
    state = {"format_version": 1, **realistic_state(1)}
    path = checkpoint_path(tmp_path, 1)
    path.parent.mkdir(parents=True)
    torch.save(state, path)
    with pytest.warns(RuntimeWarning, match="no checksum"):
        assert load_checkpoint(path)["iteration"] == 1


# ---------------------------------------------------------------------------------- never training on NaN
def test_resume_skips_a_nan_checkpoint_and_sets_it_aside(tmp_path):
    trainer = Trainer(toy_cfg(tmp_path, max_iterations=2, checkpoint_every=1, eval_every=0), make_toy_env,
                      progress=False)
    trainer.run()
    trainer.close()
    newest = checkpoint_path(tmp_path / "run", 2)
    state = torch.load(newest, weights_only=True)
    actor = state["actor"]
    state["actor"] = {k: torch.full_like(v, math.nan) if v.is_floating_point() else v for k, v in actor.items()}
    atomic_torch_save(state, newest)  # valid checksum, NaN actor (as from a bad disk write before the checksum)
    cfg = toy_cfg(tmp_path, max_iterations=3, checkpoint_every=1, eval_every=0)
    cfg.resume = str(tmp_path / "run")
    with pytest.warns(RuntimeWarning, match="non-finite"):
        resumed = Trainer(cfg, make_toy_env, progress=False)
    assert resumed.iteration == 1 and (tmp_path / "run" / "checkpoints" / "ckpt_00000002.pt.rejected").exists()
    assert all(torch.isfinite(p).all() for p in resumed.actor.parameters())
    resumed.run()
    resumed.close()
    assert [int(p.stem.split("_")[1]) for p in list_checkpoints(tmp_path / "run")] == [1, 2, 3]
    assert load_latest(tmp_path / "run")[1]["iteration"] == 3  # finite, trained from iteration 1's checkpoint
    assert [r["iteration"] for r in read_metrics(tmp_path / "run" / "metrics.csv")] == [1, 2, 3]


def test_training_stops_when_parameters_turn_nan_and_keeps_the_last_good_checkpoint(tmp_path):
    trainer = Trainer(toy_cfg(tmp_path, max_iterations=10, checkpoint_every=2, eval_every=0), make_toy_env,
                      progress=False)
    update = trainer.updater.update

    def poisoned_update(data):
        out = update(data)
        if trainer.iteration == 4:  # the update of iteration 5
            next(trainer.critic.parameters()).data.fill_(math.nan)
        return out

    trainer.updater.update = poisoned_update
    with pytest.raises(NonFiniteError, match=r"iteration 5: parameters turned non-finite.*last checkpoint is .*"
                                             r"ckpt_00000004.pt \(iteration 4\)"):
        trainer.run()
    trainer.close()
    assert [p.name for p in list_checkpoints(tmp_path / "run")] == ["ckpt_00000002.pt", "ckpt_00000004.pt"]
    assert load_latest(tmp_path / "run")[1]["iteration"] == 4  # finite (verified on load)
    assert [r["iteration"] for r in read_metrics(tmp_path / "run" / "metrics.csv")] == [1, 2, 3, 4]


class PoisonedEnv(ToyTrackingEnv):
    """Rewards turn NaN after ``poison_after`` steps (as a simulation that blows up without a reset would)."""

    poison_after = 40

    def _step(self, tensordict):
        out = super()._step(tensordict)
        self.calls = getattr(self, "calls", 0) + 1
        if self.calls > self.poison_after:
            out["reward"] = torch.full_like(out["reward"], math.nan)
        return out


def test_a_nan_batch_is_never_learned_from(tmp_path):
    def env_fn(num_envs=None, eval_mode=False, seed=None):
        return PoisonedEnv(num_envs=num_envs, rsi=not eval_mode, seed=seed)

    trainer = Trainer(toy_cfg(tmp_path, max_iterations=10, checkpoint_every=1, eval_every=0), env_fn, progress=False)
    before = {}

    def snapshot_then_iterate(step=trainer.train_iteration):
        before.update({k: v.clone() for k, v in trainer.actor.state_dict().items()})
        return step()

    trainer.train_iteration = snapshot_then_iterate
    with pytest.raises(NonFiniteError, match=r"iteration 2: the collected batch holds non-finite .*reward"):
        trainer.run()  # 16 steps per batch: the warm-up batch and iteration 1 are clean, iteration 2 is not
    assert all(torch.equal(before[k], v) for k, v in trainer.actor.state_dict().items())  # no update on it
    trainer.close()
    assert [p.name for p in list_checkpoints(tmp_path / "run")] == ["ckpt_00000001.pt"]


def test_ppo_update_stops_before_a_nan_step():
    cfg = small_cfg(num_epochs=1, num_minibatches=2)
    actor, critic, _ = build_actor_critic(4, 2, cfg.algo)
    loss = make_loss(actor, critic, cfg.algo)
    updater = PPOUpdater(actor, critic, loss, make_optimizer(actor, critic, cfg.algo), cfg.algo)
    from tensordict import TensorDict

    data = TensorDict(observation=torch.randn(8, 4), batch_size=[8])
    with torch.no_grad():
        data = actor(data)
    data["advantage"] = torch.randn(8, 1)
    data["value_target"] = torch.full((8, 1), math.nan)
    data["state_value"] = torch.zeros(8, 1)
    params = [p.clone() for p in list(actor.parameters()) + list(critic.parameters())]
    with pytest.raises(NonFiniteError, match="non-finite PPO loss or gradient at epoch 1, minibatch 1"):
        updater.update(data)
    assert all(torch.equal(a, b) for a, b in zip(params, list(actor.parameters()) + list(critic.parameters())))


# ---------------------------------------------------------------------------------- wall-clock checkpoints
def test_checkpoints_by_wall_clock(tmp_path):
    trainer = Trainer(toy_cfg(tmp_path, max_iterations=3, checkpoint_every=0, checkpoint_every_s=1e-9,
                              keep_checkpoints=0, eval_every=0), make_toy_env, progress=False)
    trainer.run()
    trainer.close()
    assert [int(p.stem.split("_")[1]) for p in list_checkpoints(tmp_path / "run")] == [1, 2, 3]
    assert trainer.last_save_seconds < 5.0


def test_second_ctrl_c_aborts_naming_the_last_checkpoint(tmp_path):
    trainer = Trainer(toy_cfg(tmp_path, max_iterations=50, checkpoint_every=1, eval_every=0), make_toy_env,
                      progress=False)
    press_ctrl_c_after(trainer, 2, presses=2)
    with pytest.raises(Aborted, match=r"second Ctrl-C.*without saving iteration 2.*ckpt_00000001.pt"):
        trainer.run()
    trainer.close()


# ------------------------------------------------------------------------------------------ CLI and logs
def test_user_errors_are_one_line_and_debug_keeps_the_traceback(capsys, monkeypatch):
    monkeypatch.delenv("HYDRA_FULL_ERROR", raising=False)
    monkeypatch.delenv("MIMIC_DEBUG", raising=False)
    with pytest.raises(SystemExit) as info, one_line_errors():
        raise ConfigError("env.num_envs=0 is not allowed: must be >= 1")
    assert info.value.code == 1
    assert capsys.readouterr().err == "error: env.num_envs=0 is not allowed: must be >= 1\n"
    with pytest.raises(SystemExit) as info, one_line_errors():
        raise KeyboardInterrupt
    assert info.value.code == 130
    with pytest.raises(ValueError), one_line_errors():  # a bug keeps its traceback
        raise ValueError("internal")
    monkeypatch.setenv("HYDRA_FULL_ERROR", "1")
    with pytest.raises(ConfigError), one_line_errors():
        raise ConfigError("shown with its traceback")


def test_bad_clip_files_are_clear_errors(tmp_path):
    from mimic.envs.factory import make_env

    frames = [[1 / 30] + [0.0] * 43 for _ in range(6)]
    frames[5] = frames[5][:41]
    bad = tmp_path / "bad_clip.txt"
    bad.write_text(f'{{"Loop": "wrap", "Frames": {frames}}}')
    from mimic.motion.clip import ClipFormatError

    with pytest.raises(ClipFormatError, match="frame 5.*expected 44 numbers per frame, got 41"):
        make_env(compose_cfg([f"skill.clips=[{bad}]"]), num_envs=1)
    with pytest.raises(FileNotFoundError, match="skill.clips: no clip file .*missing.txt"):
        make_env(compose_cfg([f"skill.clips=[{tmp_path / 'missing.txt'}]"]), num_envs=1)


def test_remove_empty_run_dir_keeps_anything_of_value(tmp_path):
    (tmp_path / "a" / ".hydra").mkdir(parents=True)
    (tmp_path / "a" / "train.log").write_text("x")
    assert remove_empty_run_dir(tmp_path / "a") and not (tmp_path / "a").exists()
    (tmp_path / "b" / "checkpoints").mkdir(parents=True)
    (tmp_path / "b" / "checkpoints" / "ckpt_00000001.pt").write_bytes(b"x")
    (tmp_path / "c").mkdir()
    (tmp_path / "c" / "notes.txt").write_text("mine")
    assert not remove_empty_run_dir(tmp_path / "b") and not remove_empty_run_dir(tmp_path / "c")


def test_mujoco_warnings_go_to_the_log_not_mujoco_log_txt(tmp_path, monkeypatch, caplog):
    import mujoco

    from mimic.envs.sim.native_log import c_output_to_log

    monkeypatch.chdir(tmp_path)
    model = mujoco.MjModel.from_xml_string("<mujoco><worldbody><body><freejoint/><geom size='.1'/></body>"
                                           "</worldbody></mujoco>")
    data = mujoco.MjData(model)
    data.qvel[0] = math.nan
    with caplog.at_level(logging.WARNING, logger="mimic.native"):
        mujoco.mj_step(model, data)
        with c_output_to_log():
            os.write(2, b"native chatter on fd 2\n")
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
    assert any("MuJoCo: Nan, Inf or huge value in QVEL" in r.getMessage() for r in caplog.records)


TOY_RUNNER = '''
"""scripts/train.py with mimic.envs.factory replaced by the toy env, imported only when an env is built."""
import runpy, sys, types
sys.path.insert(0, {root!r})

def make_env(cfg, num_envs=None, eval_mode=False, seed=None):
    from mimic.envs.toy_env import make_toy_env
    return make_toy_env(num_envs=cfg.env.num_envs if num_envs is None else num_envs, eval_mode=eval_mode, seed=seed)

factory = types.ModuleType("mimic.envs.factory")
factory.make_env = make_env
sys.modules["mimic.envs.factory"] = factory
sys.argv = [{script!r}] + sys.argv[1:]
runpy.run_path({script!r}, run_name="__main__")
'''
SMALL = ["env.num_envs=8", "train.steps_per_env=16", "train.eval_every=0", "algo.actor_hidden=[16]",
         "algo.critic_hidden=[16]", "algo.num_epochs=1", "train.log_every=1"]


def run_train(cwd, *args, toy=False, wait=True, **env):
    """scripts/train.py in ``cwd`` (with the toy env when ``toy``)."""
    script = PROJECT_ROOT / "scripts" / "train.py"
    if toy:
        runner = Path(cwd) / "run_toy_train.py"
        runner.write_text(TOY_RUNNER.format(root=str(PROJECT_ROOT), script=str(script)))
        script = runner
    env = {"OMP_NUM_THREADS": "1", "PATH": os.environ.get("PATH", "/usr/bin:/bin"), "HOME": str(cwd), **env}
    cmd = [sys.executable, str(script), *args]
    if wait:
        return subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=300, env=env)
    return subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            preexec_fn=sigint_as_from_a_terminal)


def test_cli_user_errors_are_one_line_and_leave_no_run_directory(tmp_path):
    out = run_train(tmp_path, "env.num_envs=0")
    assert out.returncode == 1 and out.stdout == ""
    assert out.stderr.splitlines() == ["error: env.num_envs=0 is not allowed: must be >= 1"]
    out = run_train(tmp_path, "+env.num_env=3")
    assert out.returncode == 1 and "unknown config key 'env.num_env'" in out.stderr and "Traceback" not in out.stderr
    out = run_train(tmp_path, "train.max_iterations=0")  # an empty invocation
    assert out.returncode == 1 and "nothing to train: train.max_iterations=0 is reached" in out.stderr
    out = run_train(tmp_path, "env.num_envs=0", HYDRA_FULL_ERROR="1")  # developers keep the traceback
    assert out.returncode == 1 and "Traceback" in out.stderr and "ConfigError" in out.stderr
    proc = run_train(tmp_path, "env.num_envs=2", wait=False)
    assert "loading torch" in proc.stdout.readline()  # start-up says what it does; Ctrl-C while it loads
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130 and "Traceback" not in err and "Ctrl-C during start-up" in err, err
    assert not (tmp_path / "outputs").exists() and not (tmp_path / "MUJOCO_LOG.TXT").exists()


def test_cli_resume_refuses_changes_and_explains_budgets(tmp_path):
    trainer = Trainer(toy_cfg(tmp_path, max_iterations=2), make_toy_env, progress=False)
    trainer.run()
    trainer.close()
    run = tmp_path / "run"
    config = (run / "config.yaml").read_text()
    out = run_train(tmp_path, f"resume={run}", "env.num_envs=4", "skill=backflip", "train.max_iterations=9")
    assert out.returncode == 1 and "Traceback" not in out.stderr
    assert "env.num_envs=4 (the run has env.num_envs=8)" in out.stderr and "skill=backflip (the run has" in out.stderr
    out = run_train(tmp_path, f"resume={run}", "train.max_iterations=2")
    assert out.returncode == 1 and "train.max_iterations=2 is reached" in out.stderr
    assert "totals over the whole run" in out.stderr and "train.max_iterations=102" in out.stderr
    assert (run / "config.yaml").read_text() == config and [p.name for p in list_checkpoints(run)] == [
        "ckpt_00000002.pt"]
    assert not (tmp_path / "outputs").exists() and not (run / ".hydra").exists()


@pytest.mark.slow
def test_sigkill_loses_at_most_about_checkpoint_every_s(tmp_path):
    """Checkpoints by wall-clock only: a SIGKILL loses at most ~checkpoint_every_s of training; the resume
    continues from the newest checkpoint and says so."""
    run = tmp_path / "run"
    every_s = 0.5
    proc = run_train(tmp_path, *SMALL, f"run_dir={run}", "train.checkpoint_every=0",
                     f"train.checkpoint_every_s={every_s}", "train.keep_checkpoints=2", toy=True, wait=False)
    deadline = time.time() + 120
    while time.time() < deadline and (len(list_checkpoints(run)) < 2 or not (run / "metrics.csv").exists()
                                      or len((run / "metrics.csv").read_text().splitlines()) < 40):
        time.sleep(0.2)
    proc.send_signal(signal.SIGKILL)
    proc.communicate()
    rows = read_metrics(run / "metrics.csv")
    path, state = load_latest(run)
    lost_s = rows[-1]["wall_s"] - state["wall_time"]
    iteration_s = max(b["wall_s"] - a["wall_s"] for a, b in zip(rows, rows[1:]))
    print(f"SIGKILL at iteration {int(rows[-1]['iteration'])}: newest checkpoint iteration {state['iteration']}, "
          f"{lost_s:.2f} s of training lost (checkpoint_every_s={every_s}, longest iteration {iteration_s:.3f} s)")
    assert len(rows) >= 40 and 0 <= lost_s <= every_s + 2 * iteration_s
    iteration = int(state["iteration"])
    out = run_train(tmp_path, *SMALL, f"resume={run}", f"train.max_iterations={iteration + 2}", toy=True)
    assert out.returncode == 0, out.stderr[-2000:]
    assert f"resumed {path} (iteration {iteration}," in out.stdout
    assert f"2 more after iteration {iteration}" in out.stdout
    assert f"done: run directory {run} | stopped (max_iterations) at iteration {iteration + 2}" in out.stdout
    log = (run / "train.log").read_text()
    assert "resumed" in log and "done: run directory" in log
    assert not (tmp_path / "outputs").exists()
