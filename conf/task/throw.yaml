# @package _global_
defaults:
  - /schema/task/throw@task  # the schema of this task's keys (mimic.config.ThrowTaskCfg)
  - _self_

# Throw (DeepMimic sec. 9; study 004): throw a ball that lands on a target placed at random, e.g.
#   python scripts/train.py skill=throw task=throw
# r = (w_I r_I + w_G r_G) / (w_I + w_G); after the release r_G = exp(-distance_scale d^2), d the ball's closest
# approach to the target (mimic/envs/tasks/throw.py). The comparison of scripts/bench_throw.py:
#   task only, from scratch:  task.imitation_weight=0 env.residual_action=false env.reference_action_obs=false
#                             env.rsi=false env.et=false
#   study 004's reward:       the same with task.reward_form=forward
task:
  name: throw
  imitation_weight: 0.7  # w_I (paper)
  task_weight: 0.3  # w_G (paper)
  reward_form: target  # target: exp(-distance_scale d^2); forward: 1 - exp(-distance thrown forward / forward_scale)
  distance_scale: 0.25  # [1/m^2]: 0.5 m off scores 0.94, 1 m 0.78, 2 m 0.37, 3 m 0.11
  forward_scale: 10.0  # [m]: a 10 m throw scores 0.63, 20 m 0.86
  target_distance_min: 8.0  # [m] from the clip's release point (its own throw lands 11 m away) ...
  target_distance_max: 12.0  # [m]
  target_angle_deg: 10.0  # ... within +- this of its throw direction
  hit_radius: 0.5  # [m] a landing this close to the target is a hit
  ball_radius: 0.037  # [m] a baseball
  ball_mass: 0.145  # [kg]
