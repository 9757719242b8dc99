# Imitation reward of the paper (Peng et al. 2018, eq. 5-9): r_I = sum_i w_i exp(-scale_i err_i).
# Weights are divided by their sum in mimic.envs.rewards.ImitationReward, so a perfect imitation scores 1.
terms:
  # err = sum_j ||q_ref_j (-) q_j||^2, shortest-arc angle of every local joint rotation.
  pose: {weight: 0.65, scale: 2.0}
  # err = sum_j ||qd_ref_j - qd_j||^2 over the joint velocities.
  velocity: {weight: 0.1, scale: 0.1}
  # err = sum_e ||p_ref_e - p_e||^2, world positions of the end-effector bodies.
  end_effector: {weight: 0.15, scale: 40.0, frame: world, reduce: sum}
  # err = ||p_ref_com - p_com||^2, world frame (frame: heading compares offsets from the root, conf/task/heading.yaml)
  com: {weight: 0.1, scale: 10.0, position_weight: 1.0, velocity_weight: 0.0, frame: world}
joint_weights: null  # null: every joint weighs 1 (joint_weights_from: character for the character's own weights)
include_root_rotation: false  # the paper's pose and velocity terms cover the joints only
