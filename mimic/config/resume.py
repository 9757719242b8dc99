"""What a resumed run may change, and the config it continues with.

A resumed run takes its own config (the one saved in its checkpoints): :data:`RESUME_SAFE_KEYS` lists the keys
the command line may still change (budgets, evaluation, logging, checkpointing, device), :func:`config_for_resume`
builds the resumed run's config and refuses any other override, :func:`resume_differences` names the keys in which
a config differs from a run's, and :func:`run_config` reads a saved config of any earlier version into this
schema (keys the run predates get the value they had before they existed).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

from mimic.config.checks import _plain, section_schema
from mimic.config.schema import Config, HiddenPrecision, TaskCfg, TerrainCfg
from mimic.errors import ConfigError

# What the command line may change when it resumes a run; everything else comes from the run's own config.
# The budgets are totals over the whole run (they count what earlier starts of the run already did).
RESUME_SAFE_KEYS = (
    "train.max_iterations", "train.max_samples", "train.max_wall_seconds",  # budgets (totals, across resumes)
    "train.eval_every", "train.eval_episodes", "train.eval_in_background",  # evaluation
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


# What a run saved before these keys existed did; its config gets these values, not the defaults of later runs.
_BEFORE_THE_KEY = {"env.reference_action_obs": False, "env.residual_action": False, "env.sim_threads": 1,
                   "algo.hidden_precision": HiddenPrecision.float32.name, "env.sync_root_position": False}


def run_config(saved: Mapping) -> DictConfig:
    """A run's saved config (a checkpoint's ``config``: plain, resolved) as a typed config of this schema; keys
    the run predates get the value they had before they existed (:data:`_BEFORE_THE_KEY`), else the schema's."""
    typed = OmegaConf.structured(Config)
    task = saved.get("task")
    if isinstance(task, Mapping):
        typed.task = OmegaConf.structured(section_schema(task, TaskCfg))
    if isinstance(saved, Mapping) and "terrain" not in saved:  # saved before terrains existed: it ran on the plane
        typed.terrain = OmegaConf.structured(TerrainCfg(name="flat"))
    for key, value in _BEFORE_THE_KEY.items():
        section = _select(saved, key.rsplit(".", 1)[0])
        if isinstance(section, Mapping) and _select(saved, key) is _MISSING:
            OmegaConf.update(typed, key, value)
    try:
        return OmegaConf.merge(typed, saved)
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
    if not content:  # an option that only names itself (conf/algo/ppo.yaml) sets no key
        return []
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


def resume_run_dir(target: str | os.PathLike) -> Path:
    """The run directory of a ``resume=`` target: a run directory, its ``checkpoints/`` folder or a file in it."""
    target = Path(target)
    if target.is_file():
        return target.parent.parent
    return target.parent if target.name == "checkpoints" else target
