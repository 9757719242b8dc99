"""Learning speed: train for a wall-clock budget and print NR vs time and samples/s.

    python scripts/bench_learning.py --seconds 300                      # humanoid walk on CPU
    python scripts/bench_learning.py --seconds 300 --device cuda:0 --num-envs 4096 --steps-per-env 32
    python scripts/bench_learning.py --seconds 30 --toy                  # the learner alone (mimic/envs/toy_env.py)
    python scripts/bench_learning.py --seconds 60 -- algo.actor_lr=3e-4  # extra Hydra overrides after --
    torchrun --nproc_per_node=2 scripts/bench_learning.py --seconds 30 --toy   # data-parallel, 2 processes

Uses the same Trainer as scripts/train.py, so the numbers are those of a real run. Under torchrun every rank runs
``--num-envs`` envs, samples and samples/s count all ranks, and rank 0 alone prints.
"""

from mimic.commands.bench_learning import main

if __name__ == "__main__":
    raise SystemExit(main())
