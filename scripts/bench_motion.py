"""Benchmark MotionLibrary.sample: time to sample a batch of (clip, time) pairs.

    python scripts/bench_motion.py [--batch 4096] [--device cpu] [--threads 1] [--repeats 200] [--warmup 20]

Prints mean, median and best over the repeats (after the warm-up calls); the mean is what the "under 5 ms for
4096 pairs" target is judged on, the best shows what the machine can do when nothing else runs on it.
"""

from mimic.commands.bench_motion import main

if __name__ == "__main__":
    raise SystemExit(main())
