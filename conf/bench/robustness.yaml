# DeepMimic's robustness test (sec. 10): how scripts/bench_robustness.py perturbs a trained policy. Schema and the
# meaning of each key: RobustnessCfg in mimic/config/schema.py. Override on the command line: push.trials=32
# max_envs=2048.
tests: [push, projectile]
timing:  # when a trial is perturbed, how long it is watched (the same for pushes and balls)
  watch_s: 2.0  # a fall this long after the push ends (the ball is thrown) counts; cut by a non-looping clip's end
  settle_s: 1.0  # looping clips: perturbed at a uniform time in [settle_s, settle_s + one cycle)
  phase_range: [0.2, 0.6]  # non-looping clips (backflip, spinkick): perturbed at a uniform phase in here
push:
  duration_s: 0.2  # the paper's push length
  force_step: 50.0  # N between levels
  max_force: 1500.0  # N: the last level tried (the paper's Table 3 reaches 720 N)
  directions: [forward, backward, left, right]  # heading frame at the push's start: +x forward, +y left
  trials: 16  # per level and direction
  survive_fraction: 0.9  # a level is survived when at least this share of its trials does not fall
projectile:  # needs separate worlds (env.layout=worlds; MuJoCo-Warp, also on the CPU, slower there)
  radius: 0.1  # m
  mass: 2.0  # kg
  speeds: [5.0, 10.0, 15.0]  # m/s, horizontal; one row each
  distance: 2.5  # m from the aimed body at the throw
  aim_body: chest  # the torso
  azimuth_range_deg: [0.0, 360.0]  # from any side (0: the front, 90: the left)
  trials: 16  # per speed; only the balls that hit count
max_envs: 64  # CPU; on a GPU thousands (more jobs per round)
seed: 0
