"""Open-loop baselines: how long, and how well, a character lasts on fixed policies without any learning.

    python scripts/bench_open_loop.py                          # humanoid walk, std 0 / 0.03 / 0.05 / 0.1
    python scripts/bench_open_loop.py character=trex skill=walk --std 0 0.03 --steps 300

Policies: ``zero`` (every action 0, i.e. an untrained policy's mean) and ``reference`` (PD targets = the
reference pose one policy step ahead, i.e. perfect open-loop tracking with no balance feedback), each with
Gaussian action noise of the given std, as the training env applies it (RSI and ET as configured). Prints the mean
length and reward per step of the episodes that ended within ``--steps`` steps of every env (episodes longer
than the window are not counted, so keep it several times the printed lengths).
"""

from __future__ import annotations

import argparse
import statistics

import torch

from mimic.cli import run_program
from mimic.config import compose_config
from mimic.envs.factory import make_env


def run(env, policy: str, std: float, steps: int, seed: int) -> tuple[int, float, float]:
    gen = torch.Generator(device=env.device).manual_seed(seed)
    env.set_seed(seed)
    n = env.batch_size[0]
    td = env.reset()
    length = torch.zeros(n, device=env.device)
    reward_sum = torch.zeros(n, device=env.device)
    lengths, rewards = [], []
    for _ in range(steps):
        action = (env.reference_action(env.motion_time + env.policy_dt) if policy == "reference"
                  else env.action_spec.zero())
        td["action"] = action + std * torch.randn(action.shape, generator=gen, device=env.device)
        td, td_next = env.step_and_maybe_reset(td)
        step = td["next"]
        length += 1
        reward_sum += step["reward"].view(-1)
        done = step["done"].view(-1)
        lengths += length[done].tolist()
        rewards += (reward_sum[done] / length[done]).tolist()
        length[done] = 0
        reward_sum[done] = 0
        td = td_next
    if not lengths:
        return 0, float("nan"), float("nan")
    return len(lengths), statistics.mean(lengths), statistics.mean(rewards)


def _run(argv: list[str]) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--std", type=float, nargs="+", default=[0.0, 0.03, 0.05, 0.1])
    parser.add_argument("--steps", type=int, default=200, help="policy steps per env")
    parser.add_argument("--num-envs", type=int, default=64)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("overrides", nargs="*", help="Hydra overrides, e.g. character=trex skill=walk")
    args = parser.parse_args(argv)
    # The policies below are absolute actions (PD targets), so the residual action is off.
    cfg = compose_config(*args.overrides, "env.residual_action=false")
    env = make_env(cfg, num_envs=args.num_envs)
    print(f"{cfg.character.name} {cfg.skill.name}: {args.num_envs} envs x {args.steps} steps, "
          f"RSI {cfg.env.rsi}, ET {cfg.env.et}")
    for policy in ("zero", "reference"):
        for std in args.std:
            episodes, length, reward = run(env, policy, std, args.steps, args.seed)
            print(f"{policy:9s} std {std:4.2f}: {episodes:5d} episodes, mean length {length:6.1f} steps, "
                  f"reward/step {reward:.3f}", flush=True)
    env.close()


def main(argv: list[str] | None = None) -> int:
    return run_program(_run, argv)
