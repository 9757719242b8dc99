"""The multi-skill bars, measured on trained runs: the multi-clip heading run, the skill selector, the composite
policy.

    # multi-clip heading (skill=walk_turns task=heading): heading error (bar <= 10 deg), NR (>= 0.7), and which
    # clips win: overall, on turns (the goal more than --turn-deg off the character's heading; the turning clips
    # should win there, a left-turning clip on left turns) and going straight (a run with one sampled clip per
    # episode, skill.clip_reward=sampled, gets the first two, for comparison)
    python scripts/bench_multiskill.py heading --run runs/multiskill/heading_walk_turns --device cuda
    # skill selector (task=skill_selector): NR of every skill alone (bar >= 0.7 each), from its clip's start with
    # no switches, then the transition test: --seconds (60) episodes switching every --switch-every (3) s, the
    # fraction of episodes that fall (bar <= 0.1); --videos writes a replay with the requested skill on screen
    python scripts/bench_multiskill.py selector --run runs/multiskill/selector --device cuda --videos benchmarks/videos
    # composite (conf/composite/<name>.yaml): walk --push-at s, get pushed at --push-speed m/s in a random ground
    # direction, then the share of trials upright and walking at the end (bar >= 0.7), of those that fell too
    python scripts/bench_multiskill.py composite walk_getup --root runs/multiskill --trials 64 --device cuda

Each prints a markdown table; ``--out FILE`` appends it to FILE (with a line naming ``--card``).
"""

from mimic.commands.bench_multiskill import main

if __name__ == "__main__":
    raise SystemExit(main())
