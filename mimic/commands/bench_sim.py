"""Raw throughput of mimic.envs.sim.Simulator (random PD targets, 8 substeps of 1/240 s per policy step) next to
bare ``mujoco.mj_step`` on the very MuJoCo models the simulator compiled, in the same run.

    python scripts/bench_sim.py                       # N = 1 16 64 256, one_world (CPU)
    python scripts/bench_sim.py --n 64 --threads 2    # shards stepped from two threads (mj_step drops the GIL)
    python scripts/bench_sim.py --layout worlds       # MuJoCo-Warp worlds on CPU, Warp graph
    python scripts/bench_sim.py --device cuda --n 1024 4096   # worlds layout, CUDA graph

"raw" steps copies of the shards' MjData with the same ctrl, so it is the floor our wrapper can reach; the
breakdown splits a simulator step into its parts (one_world only).
"""

from __future__ import annotations

import argparse
import math
import time

import torch

from mimic.cli import run_program
from mimic.config import SIM_LAYOUTS, EnvCfg
from mimic.envs.character import load_character
from mimic.envs.sim import Simulator
from mimic.envs.sim.bare_stepping import raw_mj_step_seconds
from mimic.motion.rotations import quat_from_rotvec


def random_targets(sim: Simulator, rest: torch.Tensor, joint_types, coord_starts, gen) -> torch.Tensor:
    """Rest pose plus small random rotations (0.2 rad) on every joint: a character that moves and stays up."""
    t = rest[:, 7:].clone()
    n = len(t)
    for kind, start in zip(joint_types, coord_starts):
        c = start - 7
        if kind == "ball":
            t[:, c : c + 4] = quat_from_rotvec(0.2 * torch.randn(n, 3, generator=gen)).to(t)
        else:
            t[:, c] = t[:, c] + 0.2 * torch.randn(n, generator=gen).to(t)
    return t


def time_simulator(sim: Simulator, ch, steps: int) -> tuple[float, torch.Tensor]:
    gen = torch.Generator().manual_seed(0)
    rest = sim.get_state().joint_q.clone()
    targets = [random_targets(sim, rest.cpu(), ch.joint_types, ch.layout.coord_start, gen).to(sim.device)
               for _ in range(8)]
    sim.set_targets(targets[0])
    sim.step()  # warm-up
    sync = torch.cuda.synchronize if sim.device.type == "cuda" else (lambda: None)
    sync()
    t0 = time.perf_counter()
    for k in range(steps):
        sim.set_targets(targets[k % len(targets)])
        sim.step()
        sim.get_state()
        sim.ground_contacts()
    sync()
    return (time.perf_counter() - t0) / steps, sim.get_state().root_pos[:, 2]


def breakdown(sim: Simulator, steps: int) -> dict[str, float]:
    """Mean ms per policy step of each part of a one_world step, summed over shards."""
    parts = dict.fromkeys(["set_targets", "mj_step", "mujoco->newton", "contacts", "get_state"], 0.0)
    targets = sim.get_state().joint_q[:, 7:].clone()
    for _ in range(steps):
        t0 = time.perf_counter()
        sim.set_targets(targets)
        parts["set_targets"] += time.perf_counter() - t0
        for shard in sim.backend.shards:
            t1 = time.perf_counter()
            shard.physics(sim.substeps, sim.sim_dt)
            t2 = time.perf_counter()
            shard.pull_state()
            t3 = time.perf_counter()
            shard.read_contacts()
            t4 = time.perf_counter()
            for name, dt in zip(list(parts)[1:4], (t2 - t1, t3 - t2, t4 - t3)):
                parts[name] += dt
        t0 = time.perf_counter()
        sim.get_state()
        parts["get_state"] += time.perf_counter() - t0
    return {k: 1e3 * v / steps for k, v in parts.items()}


def _run(argv: list[str]) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, nargs="+", default=[1, 16, 64, 256])
    ap.add_argument("--steps", type=int, default=0, help="policy steps to time (default: ~1.5 s worth)")
    ap.add_argument("--shard-size", type=int, default=EnvCfg.shard_size)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--layout", default="auto", choices=SIM_LAYOUTS)
    ap.add_argument("--character", default="humanoid")
    args = ap.parse_args(argv)
    ch = load_character(args.character)
    torch.set_num_threads(1)
    print(f"{'N':>6} {'init s':>7} {'ms/step':>8} {'steps/s':>9} {'raw ms':>7} {'raw steps/s':>11} {'ratio':>6}  "
          f"root z min")
    for n in args.n:
        t0 = time.perf_counter()
        env_cfg = EnvCfg(num_envs=n, device=args.device, layout=args.layout, shard_size=args.shard_size,
                         sim_threads=args.threads)
        sim = Simulator(ch, env_cfg)
        init = time.perf_counter() - t0
        steps = args.steps or max(10, math.ceil(1.5 / max(1e-4, 1.2e-4 * n + 4e-4)))
        per_step, root_z = time_simulator(sim, ch, steps)
        line = f"{n:>6} {init:>7.1f} {1e3 * per_step:>8.2f} {n / per_step:>9.0f}"
        if sim.layout == "one_world":
            raw = raw_mj_step_seconds(sim, steps)
            line += f" {1e3 * raw:>7.2f} {n / raw:>11.0f} {raw / per_step:>6.2f}"
        print(line + f"  {root_z.min().item():.2f}", flush=True)
        if sim.layout == "one_world":
            parts = breakdown(sim, max(5, steps // 4))
            print("       breakdown ms/step: " + ", ".join(f"{k} {v:.2f}" for k, v in parts.items()), flush=True)


def main(argv: list[str] | None = None) -> int:
    return run_program(_run, argv)
