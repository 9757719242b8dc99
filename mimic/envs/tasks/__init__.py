"""Task goals layered on imitation. ``make_task`` maps ``conf/task/<name>.yaml`` to a Task (``none``: pure
imitation, no goal); each task's keys are typed by its schema in ``mimic.config.TASK_SCHEMAS``."""

from __future__ import annotations

from collections.abc import Callable

from mimic.config import TASK_NAMES, EnvCfg, SkillCfg, TaskCfg
from mimic.envs.tasks.base import Task
from mimic.envs.tasks.heading import HeadingTask
from mimic.envs.tasks.skill_selector import SkillSelectorTask
from mimic.envs.tasks.strike import StrikeTask
from mimic.envs.tasks.throw import ThrowTask
from mimic.envs.tasks.traverse import TraverseTask


def _skill_free(build: Callable[..., Task]) -> Callable[..., Task]:
    """The constructor of a task whose goal does not depend on the skill's config."""
    return lambda cfg, character, env_cfg, library, *, skill, terrain: build(cfg, character, env_cfg, library,
                                                                             terrain=terrain)


# name -> constructor(task config, character, env config, motion library, *, skill=the skill's config,
# terrain=the env's terrain or None), for every name of TASK_NAMES but none
TASKS: dict[str, Callable[..., Task]] = {"heading": _skill_free(HeadingTask.from_config),
                                         "strike": _skill_free(StrikeTask.from_config),
                                         "skill_selector": _skill_free(SkillSelectorTask.from_config),
                                         "traverse": _skill_free(TraverseTask.from_config),
                                         "throw": ThrowTask.from_config}


def make_task(cfg: TaskCfg, character, env_cfg: EnvCfg, library=None, skill: SkillCfg | None = None,
              terrain=None) -> Task | None:
    if cfg.name == "none":
        return None
    if cfg.name not in TASK_NAMES:
        raise ValueError(f"task.name: unknown task '{cfg.name}' (known: {sorted(TASK_NAMES)})")
    return TASKS[cfg.name](cfg, character, env_cfg, library, skill=skill, terrain=terrain)
