"""What Hydra needs from mimic before it composes ``conf/``: the schema in its ConfigStore, and the resolvers that
``conf/config.yaml`` names for Hydra's run directory.

:func:`register_configs` does both; whatever composes through Hydra calls it first (``scripts/train.py`` before
``hydra.main``, :func:`compose_config`, the tests that call Hydra's ``compose`` themselves). It is a call, not a
side effect of importing the schema, so that reading a config (the env, the learner, a checkpoint) neither imports
Hydra nor touches its global state.
"""

from __future__ import annotations

from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from mimic.config.resume import resume_run_dir
from mimic.config.schema import TASK_SCHEMAS, Config

_registered = False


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


def register_configs() -> None:
    """Store the schema as ``base_config`` and each task's as ``schema/task/<name>``, and register the resolvers
    ``mimic_run_dir`` and ``mimic_hydra_subdir`` of ``conf/config.yaml``. Idempotent: later calls do nothing."""
    global _registered
    if _registered:
        return
    from hydra.core.config_store import ConfigStore

    OmegaConf.register_new_resolver("mimic_run_dir", _hydra_run_dir, replace=True)
    OmegaConf.register_new_resolver("mimic_hydra_subdir", _hydra_output_subdir, replace=True)
    store = ConfigStore.instance()
    store.store(name="base_config", node=Config)
    for name, schema in TASK_SCHEMAS.items():
        store.store(group="schema/task", name=name, node=schema)
    _registered = True


def compose_config(*overrides: str) -> DictConfig:
    """``conf/config.yaml`` composed with ``overrides``, outside a Hydra app (scripts, tests)."""
    from hydra import compose, initialize_config_dir

    from mimic import CONF_DIR

    register_configs()
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        return compose("config", overrides=list(overrides))
