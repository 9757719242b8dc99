"""mimic's config: the typed schema Hydra composes ``conf/`` onto, its value checks, and the rules of a resumed run.

One job per module:

* ``schema.py`` — the dataclasses of every section (types, defaults, allowed values) and the name sets their
  choices come from (``SIM_LAYOUTS``, ``CLIP_REWARDS``, ``TERRAIN_NAMES``, ``TASK_NAMES``, ...), which every other
  check of those names uses; the rule of where each key's value comes from is its docstring.
* ``fields.py`` — :func:`spec` and :class:`Check`: how a field declares its allowed values.
* ``checks.py`` — :func:`validate_config` and :func:`typed_section`: a config against the schema, one
  :class:`~mimic.errors.ConfigError` naming every bad key.
* ``resume.py`` — :data:`RESUME_SAFE_KEYS`, :func:`run_config`, :func:`resume_differences`,
  :func:`config_for_resume`: a resumed run continues with its own config.
* ``budgets.py`` — a run's budgets (totals across resumes): reached or not, and how they read.
* ``store.py`` — :func:`register_configs` (the schema in Hydra's ConfigStore, the run-directory resolvers) and
  :func:`compose_config`. Importing this package registers nothing; whatever composes through Hydra calls
  :func:`register_configs` (``compose_config`` does).

Every public name of these modules is importable from ``mimic.config``.
"""

from mimic.config.budgets import budget_reached, budget_reached_message, budget_text
from mimic.config.checks import (
    field_schemas,
    section_schema,
    typed_section,
    validate_config,
)
from mimic.config.fields import Check, spec
from mimic.config.resume import (
    RESUME_SAFE_KEYS,
    config_for_resume,
    resume_differences,
    resume_run_dir,
    run_config,
)
from mimic.config.schema import (
    CLIP_REWARDS,
    PUSH_DIRECTIONS,
    ROBUSTNESS_TESTS,
    SIM_BACKENDS,
    SIM_LAYOUTS,
    TASK_NAMES,
    TASK_SCHEMAS,
    TERRAIN_NAMES,
    CharacterCfg,
    CompositeCfg,
    Config,
    EnvCfg,
    Estimator,
    HeadingTaskCfg,
    HiddenPrecision,
    JointCfg,
    PPOCfg,
    ProjectileBenchCfg,
    PushBenchCfg,
    RetargetCfg,
    RewardCfg,
    RewardTermCfg,
    RobustnessCfg,
    SkillCfg,
    SkillSelectorTaskCfg,
    StrikeTaskCfg,
    TaskCfg,
    TerrainCfg,
    ThrowSkillCfg,
    ThrowTaskCfg,
    TrainCfg,
    TraverseTaskCfg,
    TrialTimingCfg,
    VelocityGoalCfg,
    WeightedTaskCfg,
    as_member,
)
from mimic.config.store import compose_config, register_configs

__all__ = [
    # schema
    "Config", "EnvCfg", "PPOCfg", "TrainCfg", "CharacterCfg", "JointCfg", "RetargetCfg", "SkillCfg",
    "ThrowSkillCfg", "RewardCfg", "RewardTermCfg", "TerrainCfg", "TaskCfg", "WeightedTaskCfg", "VelocityGoalCfg",
    "HeadingTaskCfg", "StrikeTaskCfg", "SkillSelectorTaskCfg", "TraverseTaskCfg", "ThrowTaskCfg", "TASK_SCHEMAS",
    "CompositeCfg", "RobustnessCfg", "TrialTimingCfg", "PushBenchCfg", "ProjectileBenchCfg", "PUSH_DIRECTIONS",
    "ROBUSTNESS_TESTS", "Estimator", "HiddenPrecision", "as_member",
    # the name sets of the schema's choices
    "CLIP_REWARDS", "SIM_BACKENDS", "SIM_LAYOUTS", "TASK_NAMES", "TERRAIN_NAMES",
    # fields and checks
    "Check", "spec", "validate_config", "typed_section", "section_schema", "field_schemas",
    # resume and budgets
    "RESUME_SAFE_KEYS", "run_config", "resume_differences", "config_for_resume", "resume_run_dir",
    "budget_reached", "budget_text", "budget_reached_message",
    # Hydra
    "register_configs", "compose_config",
]
