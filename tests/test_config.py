"""Hydra config: composition, typed schema (typos rejected), and the train.py entry point with a multirun."""

import dataclasses
import shutil
import subprocess
import sys
import textwrap
import typing

import pytest
import torch
from hydra import compose, initialize_config_dir
from hydra.errors import ConfigCompositionException
from omegaconf import MISSING, OmegaConf, open_dict
from omegaconf.errors import ConfigKeyError, ValidationError

import mimic.config
from mimic import CONF_DIR, PROJECT_ROOT
from mimic.config import Estimator, register_configs, validate_config
from mimic.envs.character import load_character
from mimic.envs.rewards import ImitationReward
from mimic.errors import ConfigError
from tests.character_states import random_state

register_configs()  # these tests call Hydra's compose themselves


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


@pytest.mark.parametrize("override", ["character.joints.neck.kp=stiff", "character.armature=[1]", "skill.clips=walk",
                                      "reward.terms.pose.scale=big", "task=heading task.speed_min=fast",
                                      "character.joints.neck.gain=1", "task.speed_min=1.0"])
def test_group_typos_are_rejected(override):
    """The groups are typed too: a wrong type, or a key their schema (or this task's) does not have."""
    with pytest.raises((ConfigCompositionException, ValidationError, ConfigKeyError)):
        compose_cfg(override.split())


def test_keys_added_with_plus_to_a_group_are_refused():
    cfg = compose_cfg(["+character.extra_gain=2.0", "+task.goal_speed=1.0"])  # Hydra's + adds them ...
    with pytest.raises(ConfigError, match=r"unknown config key 'character.extra_gain'.*unknown config key "
                                          r"'task.goal_speed'"):
        validate_config(cfg)  # ... and the schema refuses them


def test_importing_the_config_registers_nothing_until_asked():
    """The schema is plain data: importing mimic.config leaves Hydra's ConfigStore and OmegaConf's resolvers as they
    were; register_configs() fills both, and calling it again changes nothing."""
    code = textwrap.dedent("""
        from omegaconf import OmegaConf
        import mimic.config
        from hydra.core.config_store import ConfigStore
        def registered():
            return OmegaConf.has_resolver("mimic_run_dir"), "base_config.yaml" in ConfigStore.instance().list("")
        assert registered() == (False, False), registered()
        mimic.config.register_configs()
        mimic.config.register_configs()
        assert registered() == (True, True), registered()
        assert ConfigStore.instance().list("schema/task") == sorted(f"{t}.yaml" for t in mimic.config.TASK_SCHEMAS)
    """)
    out = subprocess.run([sys.executable, "-c", code], cwd=PROJECT_ROOT, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]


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


# four training subprocesses (~7 s); the default suite runs the entry point in test_run_safety.py (test_cli_*)
@pytest.mark.slow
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


# ------------------------------------------------------------------------------------- every option, one default
def options(group):
    return sorted(p.stem for p in (CONF_DIR / group).glob("*.yaml"))


def compose_all(choices):
    """Compose and validate one config per choice (a list of overrides), under one Hydra initialisation."""
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        for overrides in choices:
            cfg = compose("config", overrides=list(overrides))
            validate_config(cfg)  # types, unknown keys, missing keys (every MISSING key is set), bounds
            yield overrides, cfg


def test_every_task_and_terrain_name_of_the_schema_has_its_implementation():
    from mimic.envs.tasks import TASKS
    from mimic.envs.terrain_kinds import KIND_KEYS

    assert {"none", *TASKS} == set(mimic.config.TASK_NAMES) == set(mimic.config.TASK_SCHEMAS)
    assert {"flat", *KIND_KEYS} == set(mimic.config.TERRAIN_NAMES)


def test_every_group_option_composes_and_validates():
    """Every option of every group (the others at their defaults), and every task with every reward (a task may
    set reward keys). The full character x skill x task x reward product is the slow test below."""
    choices = [[f"{group}={option}"] for group in ("character", "skill", "task", "reward", "algo", "terrain")
               for option in options(group)]
    choices += [[f"task={t}", f"reward={r}"] for t in options("task") for r in options("reward")]
    choices += [[f"task={t}", f"terrain={g}"] for t in options("task") for g in options("terrain")]
    seen = {tuple(o) for o, _ in compose_all(choices)}
    assert len(seen) == len(choices) and len(choices) > 25


def test_every_character_builds_the_imitation_reward_of_every_reward_option():
    """Each reward option fits every character: its per-joint weights line up with the character's joints (the
    released reward's from the character: its yaml's, else the same for the root and every joint, summing to 1),
    and a perfect imitation scores 1."""
    choices = [[f"character={c}", f"reward={r}"] for c in options("character") for r in options("reward")]
    built, uniform = 0, set()
    for _, cfg in compose_all(choices):
        character = load_character(cfg.character)
        reward = ImitationReward.of_character(cfg.reward, character)
        inputs = reward.inputs
        if cfg.reward.joint_weights_from == "character":
            weights = dict(zip(character.joint_names, inputs.joint_weights.tolist()))
            assert inputs.root_weight + sum(weights.values()) == pytest.approx(1.0, abs=1e-4)
            if cfg.character.reward_joint_weights is None:
                assert all(w == pytest.approx(inputs.root_weight) for w in weights.values())
                uniform.add(character.name)
        state = random_state(character.layout, n=2, num_bodies=character.num_bodies)
        total, _ = reward(state, state.clone())
        torch.testing.assert_close(total, torch.ones(2))
        built += 1
    assert built == len(choices) and uniform >= {"atlas", "trex", "dragon"}


def test_a_character_may_pick_the_reward_option(tmp_path, monkeypatch):
    """A character's defaults list may choose the reward (conf/config.yaml lists character after reward for it); the
    command line's reward= still wins, and the character loads from its file as before."""
    conf = tmp_path / "conf"
    shutil.copytree(CONF_DIR, conf)
    trex = conf / "character" / "trex.yaml"
    trex.write_text("defaults:\n  - override /reward@_global_.reward: paper\n  - _self_\n\n" + trex.read_text())

    def reward_of(*overrides):
        with initialize_config_dir(config_dir=str(conf), version_base="1.3"):
            cfg = compose("config", overrides=list(overrides), return_hydra_config=True)
        choice = cfg.hydra.runtime.choices.reward
        with open_dict(cfg):
            del cfg["hydra"]
        validate_config(cfg)
        return choice, cfg.reward.joint_weights_from

    assert reward_of() == ("deepmimic_release", "character")
    assert reward_of("character=trex") == ("paper", None)
    assert reward_of("character=trex", "reward=deepmimic_release") == reward_of(
        "reward=deepmimic_release", "character=trex") == ("deepmimic_release", "character")
    monkeypatch.setattr("mimic.envs.character.CHARACTER_CONF_DIR", conf / "character")
    assert load_character("trex").name == "trex"


@pytest.mark.slow
def test_every_combination_of_group_options_validates():
    choices = [[f"character={c}", f"skill={s}", f"task={t}", f"reward={r}"] for c in options("character")
               for s in options("skill") for t in options("task") for r in options("reward")]
    assert sum(1 for _ in compose_all(choices)) == len(choices)


def _is_trivial(default) -> bool:
    return default is dataclasses.MISSING or default == MISSING or default is None or default in ("", [], {})


def schema_default(key: str, task: str):
    """The schema's default of the dotted ``key`` (a task key: of task ``task``'s schema)."""
    schema, parts = mimic.config.Config, key.split(".")
    while parts:
        name = parts.pop(0)
        fields = {f.name: f for f in dataclasses.fields(schema)}
        assert name in fields, f"{key}: {schema.__name__} has no '{name}'"
        f, hint = fields[name], typing.get_type_hints(schema)[name]
        hint = next((a for a in typing.get_args(hint) if a is not type(None)), hint)  # Optional[X] -> X
        if dataclasses.is_dataclass(hint):
            schema = mimic.config.TASK_SCHEMAS[task] if hint is mimic.config.TaskCfg else hint
            continue
        value_type = typing.get_args(hint)[1] if typing.get_origin(hint) is dict else None
        if parts and dataclasses.is_dataclass(value_type):  # Dict[str, <schema>]: skip the entry's name
            parts.pop(0)
            schema = value_type
            continue
        return f.default_factory() if f.default_factory is not dataclasses.MISSING else f.default
    raise AssertionError(f"{key} is a section, not a key")


def test_every_key_has_exactly_one_default():
    """mimic/config/schema.py's rule: env / algo / train / top-level values are the schema's defaults and no yaml
    sets them; the groups' values are their yamls' and the schema gives them no default (MISSING or None)."""
    assert set(OmegaConf.load(CONF_DIR / "config.yaml")) == {"defaults", "hydra"}  # no values of its own
    checked = 0
    for group in ("character", "skill", "task", "reward", "algo", "terrain"):
        for option in options(group):
            keys = mimic.config.resume._group_leaves(CONF_DIR, group, option)
            for key in keys:
                default = schema_default(key, task=option if group == "task" else "none")
                assert _is_trivial(default), (f"conf/{group}/{option}.yaml sets {key}, which also has the default "
                                              f"{default!r} in mimic/config/schema.py")
                checked += 1
    assert checked > 200
    # ... and the defaults are the ones measured for them (benchmarks/CPU.md; the recipe: benchmarks/RECIPE.md).
    cfg = compose_cfg()
    assert (cfg.env.num_envs, cfg.env.sim_threads, cfg.env.reference_action_obs, cfg.env.residual_action) == (
        128, 2, True, True)
    assert (cfg.algo.num_epochs, cfg.algo.action_std, cfg.algo.desired_kl, cfg.algo.hidden_precision.name) == (
        3, 0.05, 0.02, "auto")
    assert (cfg.algo.gamma, cfg.env.sync_root_position, cfg.env.sync_root_rotation) == (0.95, True, False)
    assert cfg.train.steps_per_env == 16 and cfg.train.checkpoint_every_s == 60


def test_resume_of_a_run_that_predates_a_key_keeps_what_it_had():
    """A saved config without ``env.residual_action`` (a run from before the key) resumes without it, not with
    today's default; a saved config without a key whose meaning has not changed gets the schema's default."""
    saved = OmegaConf.to_container(compose_cfg(), resolve=True, enum_to_str=True)
    for key in ("residual_action", "reference_action_obs", "max_body_speed"):
        del saved["env"][key]
    del saved["algo"]["hidden_precision"]
    cfg = mimic.config.run_config(saved)
    assert cfg.env.residual_action is False and cfg.env.reference_action_obs is False
    assert cfg.algo.hidden_precision.name == "float32" and cfg.env.max_body_speed == 100.0
    assert mimic.config.run_config(OmegaConf.to_container(compose_cfg(), enum_to_str=True)).env.residual_action
