"""Compose the real Hydra config for env tests (no Hydra app needed)."""

from mimic.config import compose_config

__all__ = ["compose_config"]
