"""Deterministic evaluation: normalised return (NR) of episodes started at the clip start.

NR of one episode = undiscounted return until its first ``done`` / (eval_horizon_steps * max_step_reward), so an
early fall scores low. Each of the E evaluation envs plays one episode; steps after an env's first ``done`` are
ignored (the env auto-resets and keeps stepping until all are done or the horizon is reached).
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from torchrl.envs import EnvBase
from torchrl.envs.utils import ExplorationType, set_exploration_type

from mimic.algos.step_info import step_info


def normalized_return(total, horizon: int, max_step_reward: float):
    """NR of returns ``total`` (a float or a tensor): the undiscounted return so far over the most a full
    evaluation episode of ``horizon`` steps can score, so a return still being collected (a live episode) reads as
    the share of the full episode's maximum earned so far, and a finished one as the evaluation's NR."""
    return total / (horizon * max_step_reward)


@torch.no_grad()
def _play_first_episodes(policy, env: EnvBase, horizon: int, exploration: ExplorationType, start=None):
    """Step every env until its first ``done`` (or ``horizon`` steps); per env: return, length, terminated and,
    per info key, (sum, count) of its finite values in that first episode, or for the env's
    ``final_metric_names`` (the value at the episode's last step, 1). ``start``: what ``env.reset`` gets."""
    final_keys = set(getattr(env, "final_metric_names", ()))
    n = int(env.batch_size.numel())
    device = env.device
    alive = torch.ones(n, dtype=torch.bool, device=device)
    total = torch.zeros(n, device=device)
    length = torch.zeros(n, device=device)
    terminated = torch.zeros(n, dtype=torch.bool, device=device)
    info_sums: dict[str, torch.Tensor] = {}
    info_counts: dict[str, torch.Tensor] = {}  # steps with a finite value (a task marks unsettled steps NaN)
    with set_exploration_type(exploration):
        td = env.reset(start)
        for _ in range(horizon):
            td = policy(td)
            td, next_td = env.step_and_maybe_reset(td)
            step = td["next"]
            weight = alive.float()
            total += step["reward"].reshape(n) * weight
            length += weight
            for key, value in step_info(step, n).items():
                if key in final_keys:
                    last = info_sums.get(key, torch.zeros(n, device=device))
                    info_sums[key] = torch.where(alive, value, last)
                    info_counts[key] = torch.ones(n, device=device)
                    continue
                counted = alive & torch.isfinite(value)
                info_sums[key] = info_sums.get(key, torch.zeros(n, device=device)) + torch.where(counted, value, 0.0)
                info_counts[key] = info_counts.get(key, torch.zeros(n, device=device)) + counted.float()
            done = step["done"].reshape(n)
            terminated |= alive & step["terminated"].reshape(n)
            alive &= ~done
            if not bool(alive.any()):
                break
            td = next_td
    return total, length, terminated, {key: (info_sums[key], info_counts[key]) for key in info_sums}


def evaluate(policy, env: EnvBase, horizon: int | None = None, max_step_reward: float | None = None,
             start: TensorDictBase | None = None) -> dict:
    """Run one deterministic episode per env (Gaussian mean actions) and average over envs; ``start`` is what the
    env's reset gets (MimicEnv: ``clip_id`` [N], the clip each env plays).

    Returns ``nr`` (mean normalised return), ``episode_length`` (mean steps until the first done, ``horizon`` if
    none), ``return`` (mean undiscounted return), ``terminated_fraction`` (episodes that ended terminated), and
    every number the env reports per step (``mimic.algos.step_info``: task metrics, ``reward_<term>``), averaged
    over each episode's steps where it is finite, then over the episodes that have such a step (NaN if none has);
    the env's ``final_metric_names`` are taken at each episode's last step instead (a hit flag's mean: the hit rate).
    """
    horizon = int(env.eval_horizon_steps if horizon is None else horizon)
    max_step_reward = float(env.max_step_reward if max_step_reward is None else max_step_reward)
    total, length, terminated, info_sums = _play_first_episodes(policy, env, horizon, ExplorationType.DETERMINISTIC,
                                                                start)
    metrics = {
        "nr": float(normalized_return(total, horizon, max_step_reward).mean()),
        "return": float(total.mean()),
        "episode_length": float(length.mean()),
        "terminated_fraction": float(terminated.float().mean()),
    }
    for key, (value, count) in info_sums.items():
        has = count > 0
        metrics[key] = float((value[has] / count[has]).mean()) if bool(has.any()) else float("nan")
    return metrics


def training_episode_length(policy, env: EnvBase, horizon: int) -> dict:
    """Mean length and reward per step of one *stochastic* episode per env of a training env (RSI starts as
    configured), each played to its own end. Unlike the per-iteration training log, whose episodes must end
    inside one rollout of T steps, this has no window that favours short episodes, so the lengths of an
    untrained and a trained policy compare fairly."""
    total, length, _, _ = _play_first_episodes(policy, env, horizon, ExplorationType.RANDOM)
    return {
        "episode_length": float(length.mean()),
        "reward_per_step": float((total / length.clamp_min(1)).mean()),
        "unfinished_fraction": float((length >= horizon).float().mean()),
    }
