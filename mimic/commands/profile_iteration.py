"""Where one training iteration's time goes: collection (policy, physics, reward, observation, the rest of the env
step, TorchRL's bookkeeping), the PPO update and an evaluation.

    python scripts/profile_iteration.py                                  # humanoid walk, CPU defaults
    python scripts/profile_iteration.py --device cuda --num-envs 4096    # GPU

Each timed part is wrapped so that the device is synchronised before and after it (on CUDA a part's time is then
its own, not the queue's); that adds a few syncs per step, so the total is a little above an unprofiled
iteration's, which is printed too. Collection time not inside a timed part is TorchRL's rollout bookkeeping
(TensorDict copies, step_mdp, the episode-counter transforms, stacking the batch).
"""

from __future__ import annotations

import argparse
import functools
import tempfile
import time
from collections import defaultdict

import torch

from mimic.algos.trainer import Trainer
from mimic.cli import run_program
from mimic.config import compose_config


class Timers:
    def __init__(self, device: torch.device):
        self.device = device
        self.total = defaultdict(float)
        self.calls = defaultdict(int)

    def sync(self) -> None:
        if self.device.type == "cuda":
            torch.cuda.synchronize(self.device)

    def wrap(self, owner, attr: str, name: str) -> None:
        fn = getattr(owner, attr)

        @functools.wraps(fn)
        def timed(*a, **k):
            self.sync()
            t0 = time.perf_counter()
            out = fn(*a, **k)
            self.sync()
            self.total[name] += time.perf_counter() - t0
            self.calls[name] += 1
            return out

        setattr(owner, attr, timed)

    def reset(self) -> None:
        self.total.clear()
        self.calls.clear()


def _run(argv: list[str]) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--num-envs", type=int, default=None)
    parser.add_argument("--steps-per-env", type=int, default=None)
    parser.add_argument("--warmup", type=int, default=3, help="untimed iterations first (compilation, caches)")
    parser.add_argument("--iterations", type=int, default=3)
    parser.add_argument("overrides", nargs="*", help="Hydra overrides, e.g. skill=backflip")
    args = parser.parse_args(argv)
    overrides = [f"env.device={args.device}", "train.eval_every=0", "train.checkpoint_every=0"]
    if args.num_envs is not None:
        overrides.append(f"env.num_envs={args.num_envs}")
    if args.steps_per_env is not None:
        overrides.append(f"train.steps_per_env={args.steps_per_env}")
    cfg = compose_config(*overrides, *args.overrides)
    from mimic.envs.factory import make_env

    t_build = time.perf_counter()
    trainer = Trainer(cfg, functools.partial(make_env, cfg), run_dir=tempfile.mkdtemp(prefix="profile_"),
                      progress=False)
    print(f"build {time.perf_counter() - t_build:.1f} s | {trainer.num_envs} envs x {trainer.steps_per_env} steps "
          f"on {trainer.device}", flush=True)
    trainer.warm_up_normalizer()
    for _ in range(args.warmup):
        trainer.train_iteration()
    t0 = time.perf_counter()
    for _ in range(args.iterations):
        trainer.train_iteration()
    plain = (time.perf_counter() - t0) / args.iterations

    timers = Timers(trainer.device)
    env = trainer.env
    timers.wrap(env, "_step", "env step (all)")
    timers.wrap(env.sim, "step", "  physics (sim.step)")
    timers.wrap(env.sim, "set_targets", "  PD targets (sim.set_targets)")
    timers.wrap(env.sim, "get_state", "  state read-back (sim.get_state)")
    timers.wrap(env.sim, "ground_contacts", "  contacts (sim.ground_contacts)")
    timers.wrap(env, "imitation_reward", "  imitation reward")
    timers.wrap(env.library, "sample", "  reference (library.sample)")
    timers.wrap(env, "_observe", "  observation")
    timers.wrap(env, "_reset_envs", "  resets (RSI)")
    timers.wrap(trainer.actor, "forward", "policy (actor forward)")
    timers.wrap(trainer.updater, "update", "PPO update")
    timers.wrap(trainer, "_episode_stats", "episode statistics")
    for _ in range(args.iterations):
        timers.sync()
        t_it = time.perf_counter()
        trainer.train_iteration()
        timers.sync()
        timers.total["wall"] += time.perf_counter() - t_it
    t_eval = time.perf_counter()
    trainer.evaluate()
    timers.sync()
    eval_s = time.perf_counter() - t_eval
    trainer.close()

    n = args.iterations
    samples = trainer.num_envs * trainer.steps_per_env
    wall = timers.total.pop("wall") / n
    print(f"unprofiled iteration {plain * 1e3:.1f} ms = {samples / plain:,.0f} samples/s | "
          f"profiled {wall * 1e3:.1f} ms")
    print(f"{'part':<36} {'ms / iteration':>14} {'share':>6} {'calls / it':>10}")
    collect_parts = ("env step (all)", "policy (actor forward)")
    accounted = sum(timers.total[k] for k in collect_parts) / n + timers.total["PPO update"] / n \
        + timers.total["episode statistics"] / n
    for name, total in timers.total.items():
        per = total / n
        print(f"{name:<36} {per * 1e3:14.2f} {per / wall:6.1%} {timers.calls[name] / n:10.1f}")
    rest = wall - accounted
    print(f"{'TorchRL bookkeeping + rest':<36} {rest * 1e3:14.2f} {rest / wall:6.1%}")
    print(f"evaluation ({trainer.cfg.train.eval_episodes} episodes, once) {eval_s:.2f} s = {eval_s / plain:.1f} "
          f"unprofiled iterations")


def main(argv: list[str] | None = None) -> int:
    return run_program(_run, argv)
