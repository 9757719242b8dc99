# @package _global_
defaults:
  - /schema/task/traverse@task  # the schema of this task's keys (mimic.config.TraverseTaskCfg)
  # the paper's reward: the released one compares the root's world position and heading, which this task moves
  # off the clip's own path (its end effectors and COM in the heading frame: reward: below)
  - override /reward: paper
  - _self_

# Terrain traversal (DeepMimic sec. 9): the target heading task with d* along the terrain's path (+x along the
# strips; along the winding beam it follows the beam), v* drawn per episode. Pair it with a terrain:
#   python scripts/train.py skill=run task=traverse terrain=gaps
# r = (w_I r_I + w_G r_G) / (w_I + w_G), r_G = exp(-reward_scale * |v_xy - v* d*|^2) (reward_form: vector).
task:
  name: traverse
  imitation_weight: 0.7  # w_I (paper)
  task_weight: 0.3  # w_G (paper)
  reward_scale: 2.5  # in r_G (paper)
  reward_form: vector  # r_G on the whole velocity error (paper: on the shortfall along d* only)
  velocity: com  # v is the centre of mass's planar velocity (paper)
  speed_reference: clip  # speed_min / speed_max are fractions of the skill's clips' mean ground speed (absolute: m/s)
  speed_min: 0.9  # v* is drawn uniformly in [speed_min, speed_max] at each reset
  speed_max: 1.1
  metric_window_s: 1.0  # [s] evaluation metrics use the COM's mean velocity over this window ...
  metric_settle_s: 1.0  # [s] ... from this long after each reset

# As under the heading task: the end-effector and COM terms compare heights above the ground in each character's
# heading frame (the released code's frame on terrain); the paper's world frames: reward.terms.end_effector.frame=world
reward:
  terms:
    end_effector: {frame: heading}
    com: {frame: heading}
