# DeepMimic's robustness test (sec. 10): how scripts/bench_robustness.py perturbs a trained policy. Schema and the
# meaning of each key: RobustnessCfg in mimic/config.py. Override on the command line: push.trials=32 max_envs=2048.
push:
  duration_s: 0.2  # the paper's push length
  force_step: 50.0  # N between levels
  max_force: 1500.0  # N: the last level tried (the paper's Table 3 reaches 720 N)
  directions: [forward, backward, left, right]  # heading frame at the push's start: +x forward, +y left
  trials: 16  # per level and direction
  survive_fraction: 0.9  # a level is survived when at least this share of its trials does not fall
  watch_s: 2.0  # a fall within this long after the push ends counts (cut short by a non-looping clip's end)
  settle_s: 1.0  # looping clips: the push starts at a uniform time in [settle_s, settle_s + one cycle)
  phase_range: [0.2, 0.6]  # non-looping clips (backflip, spinkick): the push starts at a uniform phase in here
max_envs: 64  # CPU; on a GPU thousands (more levels per round)
seed: 0
