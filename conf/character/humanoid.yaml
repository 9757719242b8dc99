# DeepMimic's humanoid3d (pybullet port scale), see assets/characters/humanoid.xml and
# scripts/make_humanoid_mjcf.py. Numbers: pybullet_data's humanoid/humanoid.urdf (x 0.25) and DeepMimic's
# humanoid3d_ctrl.txt, whose gains and torque limits the port repeats in
# pybullet_envs/deep_mimic/env/humanoid_stable_pd.py.
name: humanoid
mjcf: assets/characters/humanoid.xml  # relative to the project root
clip_layout: humanoid3d  # DeepMimic 44-column clips (mimic.envs.character.CLIP_LAYOUTS)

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

# Rotor-like inertia [kg m^2] added to every actuated DoF (a joint may override it with its own `armature:`).
# The feet weigh 1 kg with ~0.001 kg m^2 about the ankle against a 90 N m torque limit: with none, random PD
# targets spun them up to ~500 rad/s at 240 Hz and blew up MuJoCo; 0.01 keeps |w| < 75 rad/s (measured with
# random actions, 16 envs x 150 steps). pybullet's stable PD gets the same effect from its implicit gains.
armature: 0.01

# Every actuated MJCF joint. kp [N m/rad], kd [N m s/rad] and torque_limit [N m, per component] as in
# humanoid3d_ctrl.txt. `limits` [rad] are DeepMimic's joint limits, which only set the action scaling
# (theta scale 0.5 / (hi - lo), bounds mid +- 2 (hi - lo)); they are chosen so that the port's action
# scales and bounds come out exactly, e.g. hip bounds [-7.78, 8.78] are centred at +0.5, hence
# [-1.57, 2.57], and the left shoulder's [-8.46, 10.1] give [-1.5, 3.14] (the port's shoulders differ).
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

end_effectors: [right_ankle, left_ankle, right_wrist, left_wrist]

# Ground contact of any of these ends an episode (early termination): everything but the feet. A skill's own
# `fall_contact_bodies` (conf/skill/*.yaml) overrides it. DeepMimic's args files give humanoid3d body ids: 0 root,
# 1 chest, 2 neck, 3-5 right hip/knee/ankle, 6-8 right shoulder/elbow/wrist, 9-11 left hip/knee/ankle, 12-14 left
# shoulder/elbow/wrist (link order of pybullet_data/humanoid/humanoid.urdf); this list is their 0-4 6-10 12-14.
fall_contact_bodies: [root, chest, neck, right_shoulder, right_elbow, right_wrist, left_shoulder, left_elbow,
                      left_wrist, right_hip, right_knee, left_hip, left_knee]

# skill -> clip: a clip name (looked up as assets/motions/<name>.txt, then pybullet_data's
# data/motions/<clip_layout>_<name>.txt and data/motions/<name>.txt) or a path to a clip file.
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
  walk: walk
  walk_forward: walker/0walk_forward
  turn_left0: walker/turn_left0
  turn_left1: walker/turn_left1
  turn_right0: walker/turn_right0
  turn_right1: walker/turn_right1
