"""Hydra config: composition, typed schema (typos rejected), and the train.py entry point with a multirun."""

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from hydra.errors import ConfigCompositionException
from omegaconf import OmegaConf
from omegaconf.errors import ConfigKeyError, ValidationError

import mimic.config  # noqa: F401  (registers base_config)
from mimic import CONF_DIR, PROJECT_ROOT
from mimic.config import Estimator


def compose_cfg(overrides=()):
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        return compose("config", overrides=list(overrides))


def test_defaults_compose_with_paper_values():
    cfg = compose_cfg()
    assert cfg.env.rsi is True and cfg.env.et is True and cfg.env.policy_hz == 30
    assert cfg.algo.gamma == 0.95 and cfg.algo.lmbda == 0.95 and cfg.algo.clip_epsilon == 0.2
    assert cfg.algo.actor_hidden == [1024, 512] and cfg.algo.estimator == Estimator.gae
    assert "walk" in cfg.skill.values() and cfg.character.name == "humanoid"
    assert cfg.resume is None and cfg.run_dir is None


def test_overrides_are_typed():
    cfg = compose_cfg(["env.rsi=false", "env.num_envs=7", "algo.estimator=td_lambda", "train.max_iterations=3",
                       "seed=5"])
    assert cfg.env.rsi is False and cfg.env.num_envs == 7 and cfg.seed == 5
    assert cfg.algo.estimator == Estimator.td_lambda and cfg.train.max_iterations == 3


@pytest.mark.parametrize("override", ["env.rsi=flase", "env.foo=1", "algo.lrr=1", "train.max_iterations=many",
                                      "algo.estimator=monte_carlo", "nonsense=1"])
def test_typos_are_rejected(override):
    with pytest.raises((ConfigCompositionException, ValidationError, ConfigKeyError)):
        compose_cfg([override])


def test_free_form_groups_accept_new_keys_with_plus():
    cfg = compose_cfg(["+character.extra_gain=2.0", "+task.goal_speed=1.0"])
    assert cfg.character.extra_gain == 2.0 and cfg.task.goal_speed == 1.0


def test_group_yaml_with_wrong_algo_key_is_rejected(tmp_path):
    (tmp_path / "algo").mkdir()
    (tmp_path / "algo" / "bad.yaml").write_text("name: bad\nlearning_rate: 1.0\n")
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        with pytest.raises(ConfigCompositionException):
            compose("config", overrides=["algo=bad", f"hydra.searchpath=[file://{tmp_path}]"])


FAKE_FACTORY_RUNNER = '''
"""Runs scripts/train.py with mimic.envs.factory replaced by the toy env (the real factory is not needed)."""
import runpy, sys, types
sys.path.insert(0, {root!r})
from mimic.envs.toy_env import make_toy_env

def make_env(cfg, num_envs=None, eval_mode=False, seed=None):
    num_envs = cfg.env.num_envs if num_envs is None else num_envs
    env = make_toy_env(num_envs=num_envs, eval_mode=eval_mode, seed=seed, et=cfg.env.et)
    env.rsi = cfg.env.rsi and not eval_mode
    print("JOB", cfg.env.rsi, cfg.env.et, cfg.seed, flush=True)
    return env

factory = types.ModuleType("mimic.envs.factory")
factory.make_env = make_env
sys.modules["mimic.envs.factory"] = factory
sys.argv = [{script!r}] + sys.argv[1:]
runpy.run_path({script!r}, run_name="__main__")
'''


def test_train_entry_point_multirun_runs_four_seeded_jobs(tmp_path):
    runner = tmp_path / "run_train.py"
    runner.write_text(FAKE_FACTORY_RUNNER.format(root=str(PROJECT_ROOT),
                                                 script=str(PROJECT_ROOT / "scripts" / "train.py")))
    small = ["env.num_envs=4", "train.steps_per_env=8", "train.max_iterations=2", "train.eval_every=1",
             "train.eval_episodes=2", "algo.actor_hidden=[8]", "algo.critic_hidden=[8]", "seed=3",
             f"hydra.sweep.dir={tmp_path / 'sweep'}"]
    proc = subprocess.run([sys.executable, str(runner), "-m", "env.rsi=true,false", "env.et=true,false", *small],
                          cwd=tmp_path, capture_output=True, text=True, timeout=300,
                          env={"OMP_NUM_THREADS": "1", "PATH": "/usr/bin:/bin", "HOME": str(tmp_path)})
    assert proc.returncode == 0, proc.stderr[-3000:]
    jobs = {tuple(line.split()[1:]) for line in proc.stdout.splitlines() if line.startswith("JOB")}
    assert jobs == {(r, e, "3") for r in ("True", "False") for e in ("True", "False")}
    job_dirs = sorted(p for p in (tmp_path / "sweep").iterdir() if p.is_dir())
    assert len(job_dirs) == 4
    combos = []
    for job in job_dirs:
        cfg = OmegaConf.load(job / "config.yaml")
        assert cfg.seed == 3
        assert (job / "checkpoints" / "ckpt_00000002.pt").exists()
        assert len((job / "metrics.csv").read_text().splitlines()) == 3  # header + 2 iterations
        combos.append((cfg.env.rsi, cfg.env.et))
    assert sorted(combos) == [(False, False), (False, True), (True, False), (True, True)]
