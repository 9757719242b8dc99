"""Compose the real Hydra config for env tests (no Hydra app needed)."""

from __future__ import annotations

from hydra import compose, initialize_config_dir

from mimic import CONF_DIR


def compose_config(*overrides: str):
    import mimic.config  # noqa: F401  registers the structured schema

    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        return compose("config", overrides=list(overrides))
