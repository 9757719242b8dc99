"""Learning curves of runs as a PNG: one run, a sweep (e.g. the RSI / ET ablation) or any set of runs, one line each.

    python scripts/plot.py outputs/2026-01-01/12-00-00                 # one run
    python scripts/plot.py multirun/2026-01-01/12-00-00 --x wall       # a sweep: one line per job
    python scripts/plot.py runs/h100 --out ablation.png                # runs as bench_skills.py unpacks them
    python scripts/plot.py runs/h100/walk runs/h100/walk_release runs/cpu/walk --out walk.png   # chosen runs

Each path is a run (a folder with metrics.csv) or a folder with runs below it. Panels: evaluation NR and
evaluation episode length (deterministic, from the clip start), mean episode length of the training episodes that
ended in each iteration, mean reward per step. Labels come from Hydra's ``.hydra/overrides.yaml`` of each run
(else its folder, relative to the folder the paths share).
"""

from mimic.commands.plot import main

if __name__ == "__main__":
    raise SystemExit(main())
