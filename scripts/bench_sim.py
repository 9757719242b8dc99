"""Raw throughput of mimic.envs.sim.Simulator (random PD targets, 8 substeps of 1/240 s per policy step) next to
bare ``mujoco.mj_step`` on the very MuJoCo models the simulator compiled, in the same run.

    python scripts/bench_sim.py                       # N = 1 16 64 256, one_world (CPU)
    python scripts/bench_sim.py --n 64 --threads 2    # shards stepped from two threads (mj_step drops the GIL)
    python scripts/bench_sim.py --layout worlds       # MuJoCo-Warp worlds on CPU, Warp graph
    python scripts/bench_sim.py --device cuda --n 1024 4096   # worlds layout, CUDA graph

"raw" steps copies of the shards' MjData with the same ctrl, so it is the floor our wrapper can reach; the
breakdown splits a simulator step into its parts (one_world only).
"""

from mimic.commands.bench_sim import main

if __name__ == "__main__":
    raise SystemExit(main())
