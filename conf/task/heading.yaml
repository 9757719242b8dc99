# @package _global_
defaults:
  - /schema/task/heading@task  # the schema of this task's keys (mimic.config.HeadingTaskCfg)
  # the paper's reward: the released one compares the root's world position and heading, which this task moves
  # off the clip's own path (its end effectors and COM in the heading frame: reward: below)
  - override /reward: paper
  - _self_

# Target heading (DeepMimic sec. 9): follow a ground direction d* at speed v* while imitating the clip.
# r = (w_I r_I + w_G r_G) / (w_I + w_G), r_G = exp(-reward_scale * |v_xy - v* d*|^2) (reward_form: vector; the
# paper's exp(-reward_scale * max(0, v* - v_xy . d*)^2) is reward_form: paper, why: benchmarks/CPU.md).
# The skill picks the clips, e.g. the walker's straight and turning gaits:
#   python scripts/train.py task=heading skill=walk
#   python scripts/train.py task=heading skill=walk_turns   (rewarded by the best of them: conf/skill/walk_turns.yaml)
# A departure from the paper: the end-effector and COM terms compare positions in each character's heading frame
# (`reward:` below), so that walking the clip along d* is not penalised for leaving the clip's own path (why, with
# its measurements: benchmarks/CPU.md, "Config choices and their measurements"). The paper's frames are one override
# away: reward.terms.end_effector.frame=world reward.terms.com.frame=world.
task:
  name: heading
  imitation_weight: 0.7  # w_I (paper)
  task_weight: 0.3  # w_G (paper)
  reward_scale: 2.5  # in r_G (paper)
  reward_form: vector  # r_G on the whole velocity error (paper: on the shortfall along d* only)
  velocity: com  # v is the centre of mass's planar velocity (paper)
  speed_reference: clip  # speed_min / speed_max are fractions of the skill's clips' mean ground speed (absolute: m/s)
  speed_min: 0.9  # v* is drawn uniformly in [speed_min, speed_max] at reset and at each direction change
  speed_max: 1.1
  change_interval_min_s: 2.0  # [s] d* holds for a uniform time in [min, max] per env ...
  change_interval_max_s: 8.0  # [s]
  max_turn_deg: 90.0  # ... then turns by a uniform angle in +- this (180: a new direction uniform on the circle)
  reset_heading_range_deg: 15.0  # at reset d* = reference root heading + uniform(+- this): clip and goal agree at first
  metric_window_s: 1.0  # [s] evaluation metrics use the COM's mean velocity over this window ...
  metric_settle_s: 1.0  # [s] ... from this long after each reset or direction change

# After reward/ in conf/config.yaml's defaults, so these win over the reward config's frames.
reward:
  terms:
    end_effector: {frame: heading}
    com: {frame: heading}
