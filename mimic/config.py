"""Hydra structured config schema of mimic, its value checks, and what a resumed run may change.

The dataclasses below are registered in Hydra's ConfigStore as ``base_config`` (first entry of the defaults list
in ``conf/config.yaml``). Because every section is typed, Hydra rejects typos and wrong types at compose time:
``env.rsi=flase`` (not a bool), ``env.foo=1`` (no such key), ``algo.lrr=1`` (no such key). The character / skill /
task / reward groups are free-form mappings owned by the env side; they are typed ``Dict[str, Any]`` so their
yaml files may carry whatever keys they need.

Allowed values are declared with each field (``spec(32, ge=1)``) and checked by :func:`validate_config`, which
also refuses keys the schema does not have when Hydra's ``+key=value`` added them to a typed section.
:data:`RESUME_SAFE_KEYS` lists the keys a resumed run may change; :func:`config_for_resume` builds a resumed run's
config from the run's own one.

Values here are schema defaults; the paper's numbers live in ``conf/*.yaml`` (they override these).
"""

from __future__ import annotations

import dataclasses
import difflib
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import Any, Dict, List, Optional

from hydra.core.config_store import ConfigStore
from omegaconf import DictConfig, ListConfig, OmegaConf

from mimic.errors import ConfigError


class Estimator(Enum):
    """Advantage / value-target estimator. Member names are the yaml spellings."""

    gae = "gae"
    td_lambda = "td_lambda"


class HiddenPrecision(Enum):
    """Arithmetic of the networks' hidden layers (the output layer is always float32). ``auto`` picks bfloat16 on
    a CPU that computes it natively (AMX or AVX512-BF16) and float32 elsewhere: on other CPUs bfloat16 is emulated
    and slower, and on CUDA it has not been measured yet."""

    float32 = "float32"
    bfloat16 = "bfloat16"
    auto = "auto"


def as_member(enum_cls: type[Enum], value) -> Enum:
    """``value`` as a member of ``enum_cls``: members pass through, names (the yaml spellings) are looked up."""
    return value if isinstance(value, enum_cls) else enum_cls[str(value)]


@dataclass(frozen=True)
class Check:
    """Allowed values of a field: bounds (``ge``/``gt``/``le``) and/or a set of ``choices``. For a list field the
    bounds apply to every item. ``None`` always passes (whether a field may be null is its type's business)."""

    ge: float | None = None
    gt: float | None = None
    le: float | None = None
    choices: tuple | None = None

    def problem(self, value) -> str | None:
        """Why ``value`` is not allowed, or None."""
        if value is None:
            return None
        if isinstance(value, (list, tuple, ListConfig)):
            for item in value:
                if (why := self.problem(item)) is not None:
                    return f"every item {why}"
            return None
        if self.choices is not None:
            return None if value in self.choices else f"must be one of {list(self.choices)}"
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return "must be a number"
        if self.ge is not None and not value >= self.ge:
            return f"must be >= {self.ge:g}"
        if self.gt is not None and not value > self.gt:
            return f"must be > {self.gt:g}"
        if self.le is not None and not value <= self.le:
            return f"must be <= {self.le:g}"
        return None


def spec(default, *, ge=None, gt=None, le=None, choices=None):
    """A dataclass field with its default and its allowed values (checked by :func:`validate_config`). A
    callable ``default`` is a default factory (for lists)."""
    check = Check(ge, gt, le, tuple(choices) if choices is not None else None)
    if callable(default):
        return field(default_factory=default, metadata={"check": check})
    return field(default=default, metadata={"check": check})


@dataclass
class EnvCfg:
    num_envs: int = spec(32, ge=1)
    device: str = "cpu"
    rsi: bool = True  # reference state initialisation (random start phase)
    et: bool = True  # early termination on a fall
    policy_hz: int = spec(30, gt=0)
    substeps: int = spec(8, ge=1)  # physics substeps per policy step
    time_limit_s: float = spec(20.0, gt=0)  # training episode length before truncation
    eval_horizon_s: float = spec(10.0, gt=0)  # evaluation episode length (looping clips)
    layout: str = spec("auto", choices=("auto", "one_world", "worlds"))
    shard_size: int = spec(32, ge=1)
    sim_threads: int = spec(1, ge=1)  # CPU: threads stepping the MuJoCo shards in parallel (mj_step releases the GIL)
    solver_iterations: Optional[int] = spec(None, ge=1)  # MuJoCo solver iterations cap (null: Newton's default, 100)
    solver_ls_iterations: Optional[int] = spec(None, ge=1)  # line-search iterations cap (null: Newton's default, 50)
    njmax: int = spec(200, ge=1)  # GPU (MuJoCo-Warp): constraint rows per world
    nconmax: int = spec(100, ge=1)  # GPU (MuJoCo-Warp): contacts per world
    reference_action_obs: bool = False  # append the action that reproduces the next reference pose (not in the paper)
    residual_action: bool = False  # the action is an offset from that reference action (not in the paper)


@dataclass
class PPOCfg:
    name: str = "ppo"
    gamma: float = spec(0.95, ge=0, le=1)
    lmbda: float = spec(0.95, ge=0, le=1)
    estimator: Estimator = Estimator.gae
    clip_epsilon: float = spec(0.2, gt=0)
    entropy_coeff: float = spec(0.0, ge=0)  # 0 disables the entropy bonus (a fixed std has constant entropy)
    critic_coeff: float = spec(1.0, ge=0)
    loss_critic_type: str = spec("l2", choices=("l1", "l2", "smooth_l1"))
    normalize_advantage: bool = True
    actor_lr: float = spec(1e-6, gt=0)  # start value when desired_kl adapts it
    actor_lr_min: float = spec(1e-7, gt=0)
    actor_lr_max: float = spec(1e-3, gt=0)
    critic_lr: float = spec(1e-3, gt=0)
    adam_eps: float = spec(1e-5, gt=0)
    num_epochs: int = spec(5, ge=1)
    num_minibatches: int = spec(4, ge=1)
    max_grad_norm: Optional[float] = spec(1.0, gt=0)  # clipped separately for actor and critic; null = no clipping
    desired_kl: Optional[float] = spec(0.02, gt=0)  # adaptive actor learning rate (null = fixed actor_lr)
    actor_hidden: List[int] = spec(lambda: [1024, 512], ge=1)
    critic_hidden: List[int] = spec(lambda: [1024, 512], ge=1)
    action_std: float = spec(0.03, gt=0)
    learn_std: bool = False
    actor_out_init: float = spec(0.0, ge=0)  # last actor layer ~ U(-x, x); 0: initial actions exactly zero
    obs_norm_clip: float = spec(5.0, gt=0)
    obs_norm_min_std: float = spec(1e-2, gt=0)
    obs_norm_freeze_samples: Optional[int] = spec(None, ge=0)
    hidden_precision: HiddenPrecision = HiddenPrecision.float32


@dataclass
class TrainCfg:
    steps_per_env: int = spec(64, ge=1)  # T: frames per env per iteration (batch = num_envs * T)
    # Budgets (null = none) are totals over the whole run, counted across resumes.
    max_iterations: Optional[int] = spec(None, ge=0)
    max_samples: Optional[int] = spec(None, ge=0)
    max_wall_seconds: Optional[float] = spec(None, ge=0)  # training time of the run, across resumes
    eval_every: int = spec(10, ge=0)  # iterations between evaluations (0 = never)
    eval_episodes: int = spec(8, ge=1)  # evaluation envs run in parallel, one episode each
    checkpoint_every: int = spec(50, ge=0)  # iterations between checkpoints (0 = by time only; one also at exit)
    checkpoint_every_s: Optional[float] = spec(60.0, ge=0)  # and seconds between them (0 or null = by iteration only)
    keep_checkpoints: int = spec(3, ge=0)  # newest checkpoints kept (0 = all)
    log_every: int = spec(10, ge=0)  # iterations between printed summary lines


@dataclass
class Config:
    env: EnvCfg = field(default_factory=EnvCfg)
    algo: PPOCfg = field(default_factory=PPOCfg)
    train: TrainCfg = field(default_factory=TrainCfg)
    character: Dict[str, Any] = field(default_factory=dict)
    skill: Dict[str, Any] = field(default_factory=dict)
    task: Dict[str, Any] = field(default_factory=dict)
    reward: Dict[str, Any] = field(default_factory=dict)
    seed: int = 0
    resume: Optional[str] = None  # run directory or checkpoint file to continue from
    run_dir: Optional[str] = None  # null: Hydra's output directory (or the resumed run's directory)


# --------------------------------------------------------------------------------------------------- checks
def _plain(cfg) -> Any:
    if isinstance(cfg, (DictConfig, ListConfig)):
        return OmegaConf.to_container(cfg, resolve=True, enum_to_str=True)
    return cfg


def _enum_name(value):
    return value.name if isinstance(value, Enum) else value


def _check_section(node: Mapping, schema: type, prefix: str, problems: list[str]) -> None:
    fields = {f.name: f for f in dataclasses.fields(schema)}
    for key in node.keys():
        if key not in fields:
            close = difflib.get_close_matches(str(key), list(fields), n=1)
            hint = f" (did you mean '{prefix}{close[0]}'?)" if close else ""
            problems.append(f"unknown config key '{prefix}{key}'{hint}: {schema.__name__} in mimic/config.py has "
                            f"no such key, so it would be ignored")
    for name, f in fields.items():
        if name not in node:
            continue
        value = node[name]
        if isinstance(f.default_factory, type) and dataclasses.is_dataclass(f.default_factory):  # a section
            if isinstance(value, Mapping):
                _check_section(value, f.default_factory, f"{prefix}{name}.", problems)
            continue
        check = f.metadata.get("check")
        if check is not None and (why := check.problem(_enum_name(value))) is not None:
            problems.append(f"{prefix}{name}={_plain(value)!r} is not allowed: {why}")


def compose_config(*overrides: str) -> DictConfig:
    """``conf/config.yaml`` composed with ``overrides``, outside a Hydra app (scripts, tests)."""
    from hydra import compose, initialize_config_dir

    from mimic import CONF_DIR

    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        return compose("config", overrides=list(overrides))


def validate_config(cfg) -> None:
    """Raise :class:`ConfigError` naming every key of ``cfg`` (a composed config) whose value its field does not
    allow, and every key the schema does not have (e.g. added with ``+env.num_env=3``). The free-form sections
    (character, skill, task, reward) are the env's to check."""
    problems: list[str] = []
    _check_section(cfg, Config, "", problems)
    if problems:
        raise ConfigError("; ".join(problems))


# --------------------------------------------------------------------------------------------------- resume
# What the command line may change when it resumes a run; everything else comes from the run's own config.
# The budgets are totals over the whole run (they count what earlier starts of the run already did).
RESUME_SAFE_KEYS = (
    "train.max_iterations", "train.max_samples", "train.max_wall_seconds",  # budgets (totals, across resumes)
    "train.eval_every", "train.eval_episodes",  # evaluation
    "train.log_every",  # logging
    "train.checkpoint_every", "train.checkpoint_every_s", "train.keep_checkpoints",  # checkpointing
    "env.device", "env.sim_threads",  # where and on how many threads it runs, not what it learns
)
# Keys that say which run to continue and where: they are the resume itself, not the run's config.
_RESUME_OWN_KEYS = ("resume", "run_dir")
_MISSING = object()


def _leaves(tree, prefix: str = "") -> dict[str, Any]:
    """Dotted key -> value of every leaf of a nested mapping (lists and empty mappings are leaves)."""
    if isinstance(tree, Mapping) and tree:
        out = {}
        for key, value in tree.items():
            out.update(_leaves(value, f"{prefix}{key}."))
        return out
    return {prefix[:-1]: tree}


def _select(tree: Mapping, key: str):
    node = tree
    for part in key.split("."):
        if not isinstance(node, Mapping) or part not in node:
            return _MISSING
        node = node[part]
    return node


def _show(value) -> str:
    return "(not set)" if value is _MISSING else repr(value)


def _same(key: str, run_value, value) -> bool:
    """Whether ``value`` keeps the run's ``run_value`` of ``key`` (``auto`` precision keeps what it resolved to)."""
    return run_value == value or (key == "algo.hidden_precision" and value == HiddenPrecision.auto.name)


def run_config(saved: Mapping) -> DictConfig:
    """A run's saved config (a checkpoint's ``config``: plain, resolved) as a typed config of this schema; keys
    the run predates get the schema's defaults."""
    try:
        return OmegaConf.merge(OmegaConf.structured(Config), saved)
    except Exception as exc:  # noqa: BLE001  (omegaconf raises several kinds)
        raise ConfigError(f"the run's saved config does not fit this version's schema: {exc}") from None


def resume_differences(saved: Mapping, cfg) -> list[str]:
    """Keys outside :data:`RESUME_SAFE_KEYS` whose value in ``cfg`` differs from the run's saved config, as
    ``key: the run has X, this config Y``. ``algo.hidden_precision: auto`` matches what the run resolved it to."""
    run = _leaves(_plain(run_config(saved)))
    now = _leaves(_plain(cfg))
    out = []
    for key in sorted(set(run) | set(now)):
        if key in RESUME_SAFE_KEYS or key.split(".")[0] in _RESUME_OWN_KEYS:
            continue
        a, b = run.get(key, _MISSING), now.get(key, _MISSING)
        if not _same(key, a, b):
            out.append(f"{key}: the run has {_show(a)}, this config {_show(b)}")
    return out


def _group_leaves(conf_dir: Path, group: str, option: str) -> list[str] | None:
    """Dotted keys that ``group=option`` sets (from conf/<group>/<option>.yaml), or None if that file is not here."""
    path = Path(conf_dir) / group / f"{option}.yaml"
    if not path.is_file():
        return None
    text = path.read_text()
    content = _plain(OmegaConf.create(text)) or {}
    content.pop("defaults", None)
    is_global = any(line.strip().replace(" ", "") == "#@package_global_" for line in text.splitlines()[:5])
    return sorted(_leaves(content if is_global else {group: content}))


def config_for_resume(saved: Mapping, cli_cfg, overrides: list[str], run_dir: str | os.PathLike,
                      conf_dir: str | os.PathLike) -> DictConfig:
    """The config of a resumed run: the run's own (``saved``, from its checkpoint) with the changes of the
    command line that :data:`RESUME_SAFE_KEYS` allows. ``cli_cfg`` is what Hydra composed from ``overrides`` (the
    command line); an override that repeats the run's value is fine, any other is refused with a
    :class:`ConfigError` naming the key and the run's value."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    cfg = run_config(saved)
    run_plain, cli_plain = _plain(cfg), _plain(cli_cfg)
    refused: list[str] = []
    for override in OverridesParser.create().parse_overrides(list(overrides)):
        key = override.key_or_group
        if key == "hydra" or key.startswith(("hydra.", "hydra/")) or key == "resume":
            continue
        if key == "run_dir":
            asked = cli_plain.get("run_dir")
            if asked is not None and Path(asked).resolve() != Path(run_dir).resolve():
                refused.append(f"run_dir={asked} (a resumed run continues in its own directory)")
            continue
        if override.is_delete():
            refused.append(f"{override.input_line} (the run has {key}={_show(_select(run_plain, key))})")
            continue
        group_keys = _group_leaves(conf_dir, key, str(override.value())) if "." not in key else None
        if group_keys is not None:  # a config group (skill=backflip): every key its file sets must match the run's
            differ = [leaf for leaf in group_keys if leaf not in RESUME_SAFE_KEYS
                      and not _same(leaf, _select(run_plain, leaf), _select(cli_plain, leaf))]
            if differ:
                refused.append(f"{override.input_line} (the run has " + ", ".join(
                    f"{leaf}={_show(_select(run_plain, leaf))}" for leaf in differ[:3]) + ")")
            continue
        a, b = _select(run_plain, key), _select(cli_plain, key)
        if _same(key, a, b):
            continue
        if key in RESUME_SAFE_KEYS:
            OmegaConf.update(cfg, key, b, merge=False)
        else:
            refused.append(f"{override.input_line} (the run has {key}={_show(a)})")
    if refused:
        raise ConfigError(
            f"resume={run_dir} continues the run with its own config ({Path(run_dir) / 'config.yaml'}), so these "
            f"overrides are refused: {'; '.join(refused)}. On resume the command line may change only "
            f"{', '.join(RESUME_SAFE_KEYS)}; start a new run to change anything else")
    cfg.resume = cli_plain.get("resume")
    cfg.run_dir = str(run_dir)
    return cfg


# --------------------------------------------------------------------------------------------------- budgets
_BUDGETS = ("max_iterations", "max_samples", "max_wall_seconds")


def budget_reached(train_cfg, iteration: int, samples: int, wall_time: float) -> str | None:
    """The first budget (``max_iterations`` / ``max_samples`` / ``max_wall_seconds``, totals over the whole run)
    that the run's counters have reached, or None."""
    done = {"max_iterations": iteration, "max_samples": samples, "max_wall_seconds": wall_time}
    for name in _BUDGETS:
        limit = train_cfg.get(name)
        if limit is not None and done[name] >= limit:
            return name
    return None


def budget_text(train_cfg, iteration: int, samples: int, wall_time: float) -> str:
    """The run's budgets and what is left of them, e.g. ``train.max_iterations=100 (20 more after iteration 80)``."""
    parts = []
    if train_cfg.get("max_iterations") is not None:
        left = max(0, train_cfg.max_iterations - iteration)
        parts.append(f"train.max_iterations={train_cfg.max_iterations} ({left} more after iteration {iteration})")
    if train_cfg.get("max_samples") is not None:
        left = max(0, train_cfg.max_samples - samples)
        parts.append(f"train.max_samples={train_cfg.max_samples} ({left} more after {samples})")
    if train_cfg.get("max_wall_seconds") is not None:
        left = max(0.0, train_cfg.max_wall_seconds - wall_time)
        parts.append(f"train.max_wall_seconds={train_cfg.max_wall_seconds:g} ({left:.0f} s more after "
                     f"{wall_time:.0f} s)")
    return "; ".join(parts) if parts else "none (until Ctrl-C, which saves a checkpoint)"


def budget_reached_message(name: str, train_cfg, iteration: int, samples: int, wall_time: float) -> str:
    done = {"max_iterations": (iteration, f"iteration {iteration}"), "max_samples": (samples, f"{samples} samples"),
            "max_wall_seconds": (wall_time, f"{wall_time:.0f} s of training")}
    where = done[name][1]
    more = {"max_iterations": f"train.max_iterations={iteration + 100} for 100 more iterations",
            "max_samples": f"train.max_samples={samples + 1_000_000} for 1M more samples",
            "max_wall_seconds": f"train.max_wall_seconds={wall_time + 600:.0f} for 10 more minutes"}[name]
    return (f"nothing to train: train.{name}={train_cfg.get(name):g} is reached (the run is at {where}). Budgets "
            f"are totals over the whole run, counted across resumes, not extra: pass e.g. {more}")


# ----------------------------------------------------------------------------------- Hydra's run directory
def resume_run_dir(target: str | os.PathLike) -> Path:
    """The run directory of a ``resume=`` target: a run directory, its ``checkpoints/`` folder or a file in it."""
    target = Path(target)
    if target.is_file():
        return target.parent.parent
    return target.parent if target.name == "checkpoints" else target


def _hydra_run_dir(run_dir, resume, default):
    """hydra.run.dir: ``run_dir`` if set, else the resumed run's directory, else Hydra's timestamped default. So
    Hydra's files (and train.log) land in the run's own directory and no stray ``outputs/...`` is made."""
    if run_dir:
        return str(run_dir)
    if resume and Path(str(resume)).exists():
        return str(resume_run_dir(str(resume)))
    return default


def _hydra_output_subdir(run_dir, resume):
    """hydra.output_subdir: none when resuming or when ``run_dir`` already holds checkpoints (the run's
    ``.hydra/`` records how it was started, and a resume or a refused start must not overwrite it)."""
    if resume or (run_dir and (Path(str(run_dir)) / "checkpoints").is_dir()):
        return None
    return ".hydra"


OmegaConf.register_new_resolver("mimic_run_dir", _hydra_run_dir, replace=True)
OmegaConf.register_new_resolver("mimic_hydra_subdir", _hydra_output_subdir, replace=True)


def register_configs() -> None:
    """Store the schema as ``base_config`` (idempotent: storing the same name again replaces it)."""
    ConfigStore.instance().store(name="base_config", node=Config)


register_configs()
