"""Terrain traversal measured: how far the heightmap policies get on terrain against the flat-ground policy, and
how fast the heightmap network trains against the flat one.

    # 1. learn: a flat-ground baseline and one run per terrain, all at once on one device (scripts/bench_skills.py):
    python scripts/bench_skills.py train --root /tmp/terrain --device cuda --num-envs 4096 \\
        --run "run_flat 900 skill=run task=traverse" \\
        --run "run_gaps 900 skill=run task=traverse terrain=gaps" \\
        --run "run_stairs 900 skill=run task=traverse terrain=stairs" -- train.eval_every=25
    # 2. report: every run's newest checkpoint, deterministic, E episodes from the run-up of strips training never
    #    saw: NR, distance along d* (progress_m) and its ratio to the --flat run's (bar: >= 0.8), one MP4 each:
    python scripts/bench_terrain.py report --root /tmp/terrain --flat run_flat --device cuda \\
        --card "NVIDIA H100" --out benchmarks/TERRAIN.md --videos benchmarks/videos
    # 3. speed, alone on the device: training samples/s of the flat network on flat ground and of the heightmap
    #    network on each terrain (bar: >= 0.5 of flat), with collection and update times per iteration:
    python scripts/bench_terrain.py speed --device cuda --num-envs 4096 --iterations 30 \\
        --card "NVIDIA H100" --out benchmarks/TERRAIN_SPEED.md

``speed`` runs ``scripts/train.py`` once per terrain (``--terrains``, ``flat`` first) for ``--iterations``
iterations without evaluation and reports the medians after the first ``--warmup`` (graph capture and kernel
compilation land there); overrides after the options go to every run (``terrain.cell=0.1``: a coarser field,
fewer heightfield prisms under each geom for MuJoCo's collision).
"""

from mimic.commands.bench_terrain import main

if __name__ == "__main__":
    raise SystemExit(main())
