# @package _global_
# Target heading (DeepMimic sec. 9): follow a ground direction d* at speed v* while imitating the clip.
# r = (w_I r_I + w_G r_G) / (w_I + w_G), r_G = exp(-reward_scale * max(0, v* - v_xy . d*)^2).
# The skill picks the clips, e.g. the walker's straight and turning gaits:
#   python scripts/train.py task=heading skill=walk
#   python scripts/train.py task=heading '+skill.clips=[walk_forward,turn_left0,turn_left1,turn_right0,turn_right1]'
# The paper's imitation reward compares end effectors and the COM in the world frame, i.e. with the clip's own
# straight path: a character that imitates the walk perfectly but along d* rotated by 45 or 90 deg from it keeps
# only the pose and velocity terms, r_I ~ 0.75 of 1, from 0.5 s after the turn (humanoid walk; a probe that
# rotates the clip's own states), a loss of 0.175 per step after the 0.7 weight, while ignoring d* costs
# 0.3 (1 - r_G): less than that for turns below ~66 deg at v* = 1 m/s. With the paper's frames the policy has
# little reason to turn, so this task compares both terms in each character's heading frame (`reward:` at the
# end; a departure from the paper, whose frames are one override away:
# reward.terms.end_effector.frame=world reward.terms.com.frame=world). T-Rex heading on the CPU, per sample
# (benchmarks/CPU.md): training episode length 168 against 133 after 512k samples.
task:
  name: heading
  imitation_weight: 0.7  # w_I (paper)
  task_weight: 0.3  # w_G (paper)
  reward_scale: 2.5  # paper
  # r_G's form: vector = exp(-reward_scale |v - v* d*|^2) (default; turning the last degrees pays), paper =
  # exp(-reward_scale max(0, v* - v . d*)^2). velocity: com (the paper's) or root.
  reward_form: vector
  velocity: com
  # v* is drawn uniformly in [speed_min, speed_max] at reset and at every direction change; speed_reference: clip
  # makes them fractions of the skill's clips' mean ground speed (humanoid walk 0.98 m/s, T-Rex 0.70, dragon
  # 0.60), absolute makes them m/s.
  speed_reference: clip
  speed_min: 0.9
  speed_max: 1.1
  # d* holds for a uniform time in [min, max] s per env, then turns by a uniform angle in +-max_turn_deg
  # (180: the new direction is uniform on the circle).
  change_interval_min_s: 2.0
  change_interval_max_s: 8.0
  max_turn_deg: 90.0
  # At reset d* = reference root heading + uniform(+-reset_heading_range_deg): the clip and the goal agree at first.
  reset_heading_range_deg: 15.0
  # Evaluation metrics use the COM's mean velocity over metric_window_s, from metric_settle_s after each change.
  metric_window_s: 1.0
  metric_settle_s: 1.0

# After reward/ in conf/config.yaml's defaults, so these win over the reward config's frames.
reward:
  terms:
    end_effector: {frame: heading}
    com: {frame: heading}
