"""The throw comparison (DeepMimic sec. 9 and study 004): the same throw task trained three ways, three seeds
each, then the table of throw distance and target error (mean +- std over the seeds).

    # train all 9 runs (each scripts/train.py in its own process, via scripts/bench_skills.py; a run whose directory
    # holds checkpoints is resumed):
    python scripts/bench_throw.py train --root /tmp/throw --device cuda --num-envs 4096 --seconds 1200
    # evaluate each run's newest checkpoint and write the table (and, with --videos, one MP4 per variant):
    python scripts/bench_throw.py report --root /tmp/throw --out benchmarks/THROW.md --card "NVIDIA H100" \\
        --videos benchmarks/videos

The variants (``VARIANTS``; overrides after ``--`` apply to all):
- ``imitation_task``: r = 0.7 r_I + 0.3 r_G on the keyframed throw clip (skill=throw task=throw);
- ``task_only``: from scratch, r = r_G alone: no imitation reward, no reference in the action (no residual) or
  the observation, every episode from the clip's first frame (no RSI) to the clip's end (no early termination);
- ``task_only_forward``: as task_only with study 004's reward, the ball's distance thrown forward.
Every run evaluates on targets drawn as in training (conf/task/throw.yaml).
"""

from mimic.commands.bench_throw import main

if __name__ == "__main__":
    raise SystemExit(main())
