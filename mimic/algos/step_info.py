"""What an env reports per step besides the standard keys, as named numbers for the logs and the evaluation.

An env may write, in each step's ``next`` entry, scalar float keys of its own (a task's metrics, e.g.
``heading_error_deg``) and a ``reward_terms`` entry: name -> that step's value of each reward term (MimicEnv: every
imitation term before weighting, the weighted ``imitation`` total and, with a task, the ``task`` reward). Their
log names are the key itself and ``reward_<name>`` (a column of metrics.csv, e.g. ``reward_pose``).
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase

REWARD_TERMS_KEY = "reward_terms"
# Keys of a step's "next" entry that are not per-step info.
_STANDARD_KEYS = {"observation", "reward", "done", "terminated", "truncated", "step_count"}


def reward_term_column(name: str) -> str:
    return f"reward_{name}"


def step_info(step: TensorDictBase, num_envs: int) -> dict[str, torch.Tensor]:
    """Log name -> [num_envs] value of every per-step number in ``step`` (a step's ``next`` entry): the env's own
    scalar float keys and its reward terms."""
    info = {}
    for key in step.keys(include_nested=True, leaves_only=True):
        if isinstance(key, str):
            if key in _STANDARD_KEYS:
                continue
            name = key
        elif len(key) == 2 and key[0] == REWARD_TERMS_KEY:
            name = reward_term_column(key[1])
        else:
            continue
        value = step.get(key)
        if value.is_floating_point() and value.numel() == num_envs:
            info[name] = value.reshape(num_envs)
    return info


def reward_term_means(batch: TensorDictBase) -> dict[str, float]:
    """``reward_<name>`` -> mean over all steps of a collected batch of every reward term the env wrote (empty for
    an env that writes none)."""
    if (("next", REWARD_TERMS_KEY)) not in batch.keys(include_nested=True):
        return {}
    terms = batch.get(("next", REWARD_TERMS_KEY))
    names = list(terms.keys())
    if not names:
        return {}
    means = torch.stack([terms.get(name).float().mean() for name in names]).tolist()
    return {reward_term_column(name): mean for name, mean in zip(names, means)}
