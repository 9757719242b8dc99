"""Env throughput: policy steps/s of MimicEnv with random actions, next to bare simulator stepping of the same
model in the same run (the ratio is mimic's overhead: PD targets, observations, rewards, resets, TensorDicts).

    python scripts/bench_env.py                      # CPU: N in 1 16 64 256, baseline = raw mujoco.mj_step
    python scripts/bench_env.py --device cuda --num-envs 1024 4096 16384   # GPU: baseline = Newton + MuJoCo-Warp
    python scripts/bench_env.py --workers 2          # also: two processes (TorchRL ParallelEnv), one per core
"""

from mimic.commands.bench_env import main

if __name__ == "__main__":
    raise SystemExit(main())
