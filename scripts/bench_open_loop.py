"""Open-loop baselines: how long, and how well, a character lasts on fixed policies without any learning.

    python scripts/bench_open_loop.py                          # humanoid walk, std 0 / 0.03 / 0.05 / 0.1
    python scripts/bench_open_loop.py character=trex skill=walk --std 0 0.03 --steps 300

Policies: ``zero`` (every action 0, i.e. an untrained policy's mean) and ``reference`` (PD targets = the
reference pose one policy step ahead, i.e. perfect open-loop tracking with no balance feedback), each with
Gaussian action noise of the given std, as the training env applies it (RSI and ET as configured). Prints the mean
length and reward per step of the episodes that ended within ``--steps`` steps of every env (episodes longer
than the window are not counted, so keep it several times the printed lengths).
"""

from mimic.commands.bench_open_loop import main

if __name__ == "__main__":
    raise SystemExit(main())
