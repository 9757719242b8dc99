# @package _global_
defaults:
  - /schema/task/strike@task  # the schema of this task's keys (mimic.config.StrikeTaskCfg)
  - _self_

# Strike (DeepMimic sec. 9): hit a target placed at random near the clip's own strike, e.g.
#   python scripts/train.py skill=spinkick task=strike     python scripts/train.py skill=punch task=strike task.effector=right_wrist
# r = (w_I r_I + w_G r_G) / (w_I + w_G); r_G = 1 once hit, else exp(-distance_scale |p_target - p_effector|^2).
task:
  name: strike
  imitation_weight: 0.7  # w_I (paper)
  task_weight: 0.3  # w_G (paper)
  effector: right_ankle  # body of the character that strikes
  strike_time_s: null  # clip time of the strike (null: when the effector moves fastest)
  target_spread: 0.4  # m, radius of the ball around the clip's strike point the target is drawn from
  min_height: 0.3  # m, lowest target
  hit_radius: 0.2  # m, effector-to-target distance that counts as a hit
  distance_scale: 4.0  # paper
