"""DeepMimic's robustness test (paper sec. 10) of a trained policy: pushes of 0.2 s on the pelvis, forward,
backward, left and right in the character's heading frame, the force raised in steps until the policy falls; and
balls thrown at its torso, the share of hits it survives.

    python scripts/bench_robustness.py run=DIR [checkpoint=FILE] [KEY=VALUE ...] [--device cuda] [--out FILE]
                                       [--video [FILE]] [--card NAME] [--debug]

``KEY=VALUE`` overrides conf/bench/robustness.yaml (its comments say what each key means), e.g. ``push.trials=32
push.force_step=25 max_envs=2048 push.directions=[forward,left] tests=[push]``. The push is a force on the root
body held over every physics substep of its window (``mimic.envs.push_force``), not a velocity jump; the balls
(``mimic.envs.projectile``) are simulated bodies that hit the character, in separate MuJoCo-Warp worlds (the
``worlds`` layout, also on the CPU, where it is slower). A trial falls when the env's early termination fires within
``timing.watch_s`` after the perturbation (``mimic.algos.robustness``). All trials of a round run batched in one env
of ``max_envs`` rows (on a GPU, raise it: more levels per round).

Prints a markdown table per test for the run's skill: per push direction the largest force survived by
``push.survive_fraction`` of the trials of every level up to it, and every level's survival; per ball speed the
hits and the share of them survived. Appends them to ``--out`` (default benchmarks/ROBUSTNESS.md) under a heading
naming the run and ``--card``. ``--video`` writes an MP4 of the survived push of the largest force in the first
direction (default ``<run>/robustness_push.mp4``; the reference as a ghost). A missing or damaged run or
checkpoint, or a bad key, is one line on stderr and exit status 1.
"""

from mimic.commands.bench_robustness import main

if __name__ == "__main__":
    raise SystemExit(main())
