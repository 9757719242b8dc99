"""Benchmark MotionLibrary.sample: time to sample a batch of (clip, time) pairs.

    python scripts/bench_motion.py [--batch 4096] [--device cpu] [--threads 1] [--repeats 200] [--warmup 20]

Prints mean, median and best over the repeats (after the warm-up calls); the mean is what the "under 5 ms for
4096 pairs" target is judged on, the best shows what the machine can do when nothing else runs on it.
"""

from __future__ import annotations

import argparse
import statistics
import time

import torch

from mimic.cli import run_program
from mimic.envs.character import load_character
from mimic.motion.clip import load_clip
from mimic.motion.library import MotionLibrary
from mimic.motion.skeleton import Skeleton


def _run(argv: list[str]) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--batch", type=int, nargs="+", default=[256, 1024, 4096, 16384])
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--repeats", type=int, default=200)
    ap.add_argument("--warmup", type=int, default=20)
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    character = load_character("humanoid")
    skeleton = Skeleton.from_mjcf(character.mjcf_path)
    names = sorted(set(character.skills.values()))
    clips = [load_clip(character.skill_clip_path(s)) for s in sorted(character.skills)]
    joint_map = {clip_joint: character.joint_names[j] for clip_joint, j in character.clip_joint_map.items()}
    t0 = time.perf_counter()
    lib = MotionLibrary(clips, skeleton, joint_map, device=args.device)
    print(f"library: {lib.num_clips} clips ({len(names)} distinct), built in {time.perf_counter() - t0:.3f} s "
          f"on {args.device}, torch threads: {torch.get_num_threads()}")
    sync = torch.cuda.synchronize if args.device.startswith("cuda") else (lambda: None)
    gen = torch.Generator(device="cpu").manual_seed(0)
    for n in args.batch:
        ids = torch.randint(0, lib.num_clips, (n,), generator=gen).to(args.device)
        times = (torch.rand(n, generator=gen, dtype=torch.float64) * 10.0).to(args.device)
        for _ in range(args.warmup):
            lib.sample(ids, times)
        sync()
        dts = []
        for _ in range(args.repeats):
            t = time.perf_counter()
            lib.sample(ids, times)
            sync()
            dts.append(time.perf_counter() - t)
        mean, median, best = sum(dts) / len(dts), statistics.median(dts), min(dts)
        print(f"sample batch={n:6d}: mean {1e3 * mean:7.3f} ms  median {1e3 * median:7.3f} ms  "
              f"best {1e3 * best:7.3f} ms  ({n / mean / 1e6:.2f} M samples/s, {args.repeats} repeats)")


def main(argv: list[str] | None = None) -> int:
    return run_program(_run, argv)
