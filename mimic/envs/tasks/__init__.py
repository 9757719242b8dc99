"""Task goals layered on imitation. ``make_task`` maps ``conf/task/<name>.yaml`` to a Task (``none``: pure
imitation, no goal)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from mimic.envs.tasks.base import Task
from mimic.envs.tasks.heading import HeadingTask
from mimic.envs.tasks.strike import StrikeTask

# name -> constructor(cfg, character, settings, library)
_TASKS: dict[str, Any] = {"heading": HeadingTask.from_config, "strike": StrikeTask.from_config}


def make_task(cfg: Mapping[str, Any], character, settings, library=None) -> Task | None:
    name = cfg.get("name", "none")
    if name == "none":
        return None
    if name not in _TASKS:
        raise ValueError(f"task.name: unknown task '{name}' (known: {sorted(['none', *_TASKS])})")
    return _TASKS[name](cfg, character, settings, library)
