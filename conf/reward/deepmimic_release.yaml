# Imitation reward of DeepMimic's released code (2018 commit 3ca04d3, humanoid3d), which its pybullet port
# follows (pybullet_envs/deep_mimic/env/humanoid_stable_pd.py). Weights are divided by their sum (here 1.0).
# The 2019+ code's end-effector term (scale 10 on a sum over its 4 end effectors) is the same as the one below.
# Differences from that code, on purpose: the root rotation difference is the shortest arc (the port treats
# q and -q as 2 pi apart), and the reference velocities are the motion's (the port's read back as 0).
terms:
  # err = w_root theta_root^2 + sum_j w_j theta_j^2 (the character's weights, joint_weights_from below).
  pose: {weight: 0.5, scale: 2.0}
  # err = w_root |dw_root|^2 + sum_j w_j |dqd_j|^2.
  velocity: {weight: 0.05, scale: 0.1}
  # err = mean over end effectors of |dp|^2, p = offset from the root (heading frame) and height above the ground
  end_effector: {weight: 0.15, scale: 40.0, frame: heading, reduce: mean}
  # err = |dp|^2 + 0.1 theta^2 + 0.01 |dv|^2 + 0.001 |dw|^2 of the root, world frame
  root:
    weight: 0.2
    scale: 5.0
    position_weight: 1.0
    rotation_weight: 0.1
    lin_vel_weight: 0.01
    ang_vel_weight: 0.001
  # err = 0.1 |dv_com|^2 (the port switches this term off: set weight 0 to match it, total then /0.9).
  com: {weight: 0.1, scale: 10.0, position_weight: 0.0, velocity_weight: 0.1, frame: world}
include_root_rotation: true  # the pose and velocity terms include the root's rotation (weight: the character's root)
# Per joint, as the release weighs them: each character's DiffWeights divided by their sum, root included
# (reward_joint_weights in conf/character/<name>.yaml; a character without them weighs all alike).
joint_weights_from: character
