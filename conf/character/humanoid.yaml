# DeepMimic's humanoid3d (pybullet port scale), see assets/characters/humanoid.xml and
# scripts/make_humanoid_mjcf.py. Numbers: pybullet_data's humanoid/humanoid.urdf (x 0.25) and DeepMimic's
# humanoid3d_ctrl.txt, whose gains and torque limits the port repeats in
# pybullet_envs/deep_mimic/env/humanoid_stable_pd.py. The joint limits below reproduce the port's action bounds
# mid +- 2 (hi - lo): the hips' [-7.78, 8.78] are [-1.57, 2.57], the left shoulder's [-8.46, 10.1] [-1.5, 3.14].
# DeepMimic's body ids (its args files' --fall_contact_bodies, conf/skill/*.yaml): 0 root, 1 chest, 2 neck, 3-5 right
# hip/knee/ankle, 6-8 right shoulder/elbow/wrist, 9-11 left hip/knee/ankle, 12-14 left shoulder/elbow/wrist.
name: humanoid
mjcf: assets/characters/humanoid.xml  # relative to the project root
clip_layout: humanoid3d  # DeepMimic 44-column clips (mimic.motion.clip.CLIP_LAYOUTS)

# clip joint -> MJCF joint
clip_joints:
  chest: chest
  neck: neck
  right_hip: right_hip
  right_knee: right_knee
  right_ankle: right_ankle
  right_shoulder: right_shoulder
  right_elbow: right_elbow
  left_hip: left_hip
  left_knee: left_knee
  left_ankle: left_ankle
  left_shoulder: left_shoulder
  left_elbow: left_elbow

# rotor-like inertia [kg m^2] added to every actuated DoF, which keeps light feet stable under random PD targets
armature: 0.01

# every actuated MJCF joint: kp [N m/rad], kd [N m s/rad], torque_limit [N m], limits [rad] (they scale actions)
joints:
  chest:          {kp: 1000, kd: 100, torque_limit: 200, limits: [-1.2, 1.2]}
  neck:           {kp: 100,  kd: 10,  torque_limit: 50,  limits: [-1.0, 1.0]}
  right_shoulder: {kp: 400,  kd: 40,  torque_limit: 100, limits: [-3.14, 3.14]}
  right_elbow:    {kp: 300,  kd: 30,  torque_limit: 60,  limits: [0.0, 3.14]}
  left_shoulder:  {kp: 400,  kd: 40,  torque_limit: 100, limits: [-1.5, 3.14]}
  left_elbow:     {kp: 300,  kd: 30,  torque_limit: 60,  limits: [0.0, 3.14]}
  right_hip:      {kp: 500,  kd: 50,  torque_limit: 200, limits: [-1.57, 2.57]}
  right_knee:     {kp: 500,  kd: 50,  torque_limit: 150, limits: [-3.14, 0.0]}
  right_ankle:    {kp: 400,  kd: 40,  torque_limit: 90,  limits: [-1.57, 1.57]}
  left_hip:       {kp: 500,  kd: 50,  torque_limit: 200, limits: [-1.57, 2.57]}
  left_knee:      {kp: 500,  kd: 50,  torque_limit: 150, limits: [-3.14, 0.0]}
  left_ankle:     {kp: 400,  kd: 40,  torque_limit: 90,  limits: [-1.57, 1.57]}

end_effectors: [right_ankle, left_ankle, right_wrist, left_wrist]  # bodies of the end-effector reward term

# bodies whose ground contact ends an episode (all but the feet; a skill may override it): DeepMimic's 0-4 6-10 12-14
fall_contact_bodies: [root, chest, neck, right_shoulder, right_elbow, right_wrist, left_shoulder, left_elbow,
                      left_wrist, right_hip, right_knee, left_hip, left_knee]

# weight of the root and of each joint in the pose and velocity terms of reward=deepmimic_release: humanoid3d's
# DiffWeights (root 1, chest .5, neck .3, hip .5, knee .3, ankle .2, shoulder .3, elbow .2, wrist 0: welded here)
# divided by their sum 4.8
reward_joint_weights:
  root: 0.208333
  chest: 0.104167
  neck: 0.0625
  right_shoulder: 0.0625
  right_elbow: 0.041667
  left_shoulder: 0.0625
  left_elbow: 0.041667
  right_hip: 0.104167
  right_knee: 0.0625
  right_ankle: 0.041667
  left_hip: 0.104167
  left_knee: 0.0625
  left_ankle: 0.041667

# skill -> clip: a file, or a name (assets/motions/<name>.txt, else pybullet_data's motions/[<layout>_]<name>.txt)
skills:
  backflip: backflip
  cartwheel: cartwheel
  crawl: crawl
  dance_a: dance_a
  dance_b: dance_b
  getup_facedown: getup_facedown
  getup_faceup: getup_faceup
  jump: jump
  kick: kick
  punch: punch
  roll: roll
  run: run
  spin: spin
  spinkick: spinkick
  throw: humanoid_throw  # keyframed (assets/motions/keys/humanoid_throw.yaml): DeepMimic ships no throw
  walk: walk
  walk_forward: walker/0walk_forward
  turn_left0: walker/turn_left0
  turn_left1: walker/turn_left1
  turn_right0: walker/turn_right0
  turn_right1: walker/turn_right1
