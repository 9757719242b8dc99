# A T-Rex-like biped for DeepMimic's Table 1 (20 bodies, 54.5 kg, 1.66 m, 55 DoF): a heavy head on a two-joint
# neck, a five-joint tail, small arms. See assets/characters/trex.xml and scripts/make_creature_mjcf.py, which
# prints the gains below (`--gains`; its docstring gives their rule).
name: trex
mjcf: assets/characters/trex.xml  # relative to the project root
clip_layout: trex  # z-up keyframed clips, one block per actuated joint in MJCF order (mimic.motion.clip)

# clip joint -> MJCF joint (the clip layout is the MJCF's own joint list)
clip_joints:
  chest: chest
  neck0: neck0
  neck1: neck1
  head: head
  right_shoulder: right_shoulder
  right_elbow: right_elbow
  left_shoulder: left_shoulder
  left_elbow: left_elbow
  tail0: tail0
  tail1: tail1
  tail2: tail2
  tail3: tail3
  tail4: tail4
  right_hip: right_hip
  right_knee: right_knee
  right_ankle: right_ankle
  left_hip: left_hip
  left_knee: left_knee
  left_ankle: left_ankle

# rotor-like inertia [kg m^2] added to every actuated DoF, which keeps light distal links stable under random targets
armature: 0.01

# every actuated MJCF joint: kp [N m/rad], kd [N m s/rad], torque_limit [N m], limits [rad] (they scale actions)
joints:
  chest:          {kp: 1590, kd: 159, torque_limit: 238, limits: [-0.5, 0.5]}
  neck0:          {kp: 699, kd: 69.9, torque_limit: 105, limits: [-0.6, 0.6]}
  neck1:          {kp: 385, kd: 38.5, torque_limit: 57.8, limits: [-0.6, 0.6]}
  head:           {kp: 171, kd: 17.1, torque_limit: 25.6, limits: [-0.8, 0.8]}
  right_shoulder: {kp: 8.82, kd: 0.882, torque_limit: 1.32, limits: [-1.2, 1.2]}
  right_elbow:    {kp: 1.62, kd: 0.162, torque_limit: 0.243, limits: [-0.5, 1.8]}
  left_shoulder:  {kp: 8.82, kd: 0.882, torque_limit: 1.32, limits: [-1.2, 1.2]}
  left_elbow:     {kp: 1.62, kd: 0.162, torque_limit: 0.243, limits: [-0.5, 1.8]}
  tail0:          {kp: 778, kd: 77.8, torque_limit: 117, limits: [-0.5, 0.5]}
  tail1:          {kp: 396, kd: 39.6, torque_limit: 59.3, limits: [-0.5, 0.5]}
  tail2:          {kp: 173, kd: 17.3, torque_limit: 26, limits: [-0.5, 0.5]}
  tail3:          {kp: 60, kd: 6, torque_limit: 9.01, limits: [-0.5, 0.5]}
  tail4:          {kp: 12.8, kd: 1.28, torque_limit: 1.92, limits: [-0.5, 0.5]}
  right_hip:      {kp: 837, kd: 83.7, torque_limit: 126, limits: [-1.5, 1.5]}
  right_knee:     {kp: 2660, kd: 266, torque_limit: 399, limits: [-1.2, 0.8]}
  right_ankle:    {kp: 1280, kd: 128, torque_limit: 192, limits: [-1, 1]}
  left_hip:       {kp: 837, kd: 83.7, torque_limit: 126, limits: [-1.5, 1.5]}
  left_knee:      {kp: 2660, kd: 266, torque_limit: 399, limits: [-1.2, 0.8]}
  left_ankle:     {kp: 1280, kd: 128, torque_limit: 192, limits: [-1, 1]}

end_effectors: [right_ankle, left_ankle, head]  # bodies of the end-effector reward term

# bodies whose ground contact ends an episode (everything but the feet; a skill may override it)
fall_contact_bodies: [root, chest, neck0, neck1, head, right_shoulder, right_elbow, left_shoulder, left_elbow,
                      tail0, tail1, tail2, tail3, tail4, right_hip, right_knee, left_hip, left_knee]

# reward_joint_weights (the released reward's per-joint weights, conf/character/humanoid.yaml) are not given: that
# reward weighs the root and every joint alike, as DeepMimic's release had no such character to copy them from

# skill -> clip: keyframed clips written by scripts/author_creature_clips.py from assets/motions/keys/
skills:
  walk: trex_walk
