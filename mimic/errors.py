"""Errors whose message is the whole story: the command-line scripts print them as one line, without a traceback
(``mimic.cli``), and exit non-zero. Anything else is a bug and keeps its traceback.

This module imports nothing, so the scripts can catch these before torch is loaded.
"""

from __future__ import annotations


class UserError(Exception):
    """Something the user can fix from the message alone: a config value, a file, a run directory."""


class ConfigError(UserError, ValueError):
    """A config value or key that is not allowed; the message names the key (``env.num_envs``)."""


class NonFiniteError(UserError, ArithmeticError):
    """NaN or infinity where training needs finite numbers (losses, parameters, optimiser state, normaliser
    statistics, a batch of data). Training stops instead of learning from it or saving it."""


class BudgetReached(UserError):
    """A run was asked to train but its budget (a total over the whole run, across resumes) is already used."""


class Aborted(KeyboardInterrupt):
    """A second Ctrl-C: stop now, without saving; the message says which checkpoint is the last one."""
