"""Env throughput: policy steps/s of MimicEnv with random actions, next to bare simulator stepping of the same
model in the same run (the ratio is mimic's overhead: PD targets, observations, rewards, resets, TensorDicts).

    python scripts/bench_env.py                      # CPU: N in 1 16 64 256, baseline = raw mujoco.mj_step
    python scripts/bench_env.py --device cuda --num-envs 1024 4096 16384   # GPU: baseline = Newton + MuJoCo-Warp
    python scripts/bench_env.py --workers 2          # also: two processes (TorchRL ParallelEnv), one per core
"""

from __future__ import annotations

import argparse
import time

import torch

from mimic.cli import run_program
from mimic.envs.factory import make_env
from mimic.envs.sim.bare_stepping import bare_stepping_rate


def compose(device: str, extra: list[str]):
    from mimic.config import compose_config

    return compose_config(f"env.device={device}", *extra)


def env_rate(env, steps: int, sync) -> float:
    """Policy steps/s (summed over envs) with uniform random actions and auto-resets."""
    td = env.reset()
    gen = torch.Generator(device=env.device).manual_seed(0)
    shape = env.action_spec.shape
    for _ in range(5):
        td["action"] = torch.rand(shape, generator=gen, device=env.device) * 2 - 1
        _, td = env.step_and_maybe_reset(td)
    sync()
    t = time.perf_counter()
    for _ in range(steps):
        td["action"] = torch.rand(shape, generator=gen, device=env.device) * 2 - 1
        _, td = env.step_and_maybe_reset(td)
    sync()
    return steps * env.batch_size.numel() / (time.perf_counter() - t)


def parallel_rate(cfg, n: int, workers: int, steps: int) -> float:
    from torchrl.envs import ParallelEnv

    per = n // workers
    penv = ParallelEnv(workers, lambda: make_env(cfg, num_envs=per), mp_start_method="fork")
    try:
        return env_rate(penv, steps, lambda: None)
    finally:
        penv.close()


def _run(argv: list[str]) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--num-envs", type=int, nargs="+", default=None)
    ap.add_argument("--steps", type=int, default=None, help="policy steps per measurement")
    ap.add_argument("--workers", type=int, default=1, help=">1: also measure a ParallelEnv of that many processes")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("overrides", nargs="*", help="Hydra overrides, e.g. env.substeps=4")
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    torch.set_flush_denormal(True)
    cuda = args.device.startswith("cuda")
    sizes = args.num_envs or ([1024, 4096, 16384] if cuda else [1, 16, 64, 256])
    sync = torch.cuda.synchronize if cuda else (lambda: None)
    cfg = compose(args.device, args.overrides)
    print(f"device={args.device} substeps={cfg.env.substeps} policy_hz={cfg.env.policy_hz} "
          f"layout={cfg.env.layout} shard_size={cfg.env.shard_size} sim_threads={cfg.env.sim_threads} "
          f"torch_threads={args.threads}; the bare baseline steps the shards one after another")
    for n in sizes:
        steps = args.steps or (200 if cuda else max(20, min(300, 6000 // n)))
        t0 = time.perf_counter()
        env = make_env(cfg, num_envs=n)
        build = time.perf_counter() - t0
        ours = env_rate(env, steps, sync)
        bare, bare_name = bare_stepping_rate(env.sim, steps)
        line = (f"N={n:6d}  build {build:6.1f} s  mimic {ours:10,.0f} policy steps/s   {bare_name} {bare:10,.0f}"
                f"   ratio {ours / bare:5.2f}")
        if args.workers > 1 and not cuda and n >= args.workers:
            line += f"   x{args.workers} processes {parallel_rate(cfg, n, args.workers, steps):10,.0f}"
        print(line, flush=True)
        del env


def main(argv: list[str] | None = None) -> int:
    return run_program(_run, argv)
