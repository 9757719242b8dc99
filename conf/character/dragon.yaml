# A dragon-like winged quadruped for DeepMimic's Table 1 (32 bodies, 72.5 kg, 1.83 m, 79 DoF): a three-joint neck,
# a six-joint tail, four legs (front: shoulder, elbow, wrist; hind: hip, knee, ankle) and two wings spread sideways
# (shoulder ball; elbow and wrist folding about the vertical; tip flexing down). See assets/characters/dragon.xml
# and scripts/make_creature_mjcf.py, which prints the gains below (`--gains`; its docstring gives their rule).
name: dragon
mjcf: assets/characters/dragon.xml  # relative to the project root
clip_layout: dragon  # z-up keyframed clips, one block per actuated joint in MJCF order (mimic.motion.clip)

# clip joint -> MJCF joint (the clip layout is the MJCF's own joint list)
clip_joints:
  chest: chest
  neck0: neck0
  neck1: neck1
  neck2: neck2
  head: head
  right_shoulder: right_shoulder
  right_elbow: right_elbow
  right_wrist: right_wrist
  left_shoulder: left_shoulder
  left_elbow: left_elbow
  left_wrist: left_wrist
  right_wing_shoulder: right_wing_shoulder
  right_wing_elbow: right_wing_elbow
  right_wing_wrist: right_wing_wrist
  right_wing_tip: right_wing_tip
  left_wing_shoulder: left_wing_shoulder
  left_wing_elbow: left_wing_elbow
  left_wing_wrist: left_wing_wrist
  left_wing_tip: left_wing_tip
  tail0: tail0
  tail1: tail1
  tail2: tail2
  tail3: tail3
  tail4: tail4
  tail5: tail5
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
  chest:               {kp: 1760, kd: 176, torque_limit: 264, limits: [-0.5, 0.5]}
  neck0:               {kp: 1000, kd: 100, torque_limit: 150, limits: [-0.6, 0.6]}
  neck1:               {kp: 584, kd: 58.4, torque_limit: 87.6, limits: [-0.6, 0.6]}
  neck2:               {kp: 284, kd: 28.4, torque_limit: 42.6, limits: [-0.6, 0.6]}
  head:                {kp: 119, kd: 11.9, torque_limit: 17.8, limits: [-0.8, 0.8]}
  right_shoulder:      {kp: 1550, kd: 155, torque_limit: 233, limits: [-1.5, 1.5]}
  right_elbow:         {kp: 2260, kd: 226, torque_limit: 338, limits: [-1.5, 1]}
  right_wrist:         {kp: 314, kd: 31.4, torque_limit: 47, limits: [-1, 1]}
  left_shoulder:       {kp: 1550, kd: 155, torque_limit: 233, limits: [-1.5, 1.5]}
  left_elbow:          {kp: 2260, kd: 226, torque_limit: 338, limits: [-1.5, 1]}
  left_wrist:          {kp: 314, kd: 31.4, torque_limit: 47, limits: [-1, 1]}
  right_wing_shoulder: {kp: 359, kd: 35.9, torque_limit: 53.8, limits: [-1.57, 1.57]}
  right_wing_elbow:    {kp: 161, kd: 16.1, torque_limit: 24.1, limits: [-1.5, 1.5]}
  right_wing_wrist:    {kp: 53.8, kd: 5.38, torque_limit: 8.07, limits: [-1.5, 1.5]}
  right_wing_tip:      {kp: 10, kd: 1, torque_limit: 1.5, limits: [-1, 1]}
  left_wing_shoulder:  {kp: 359, kd: 35.9, torque_limit: 53.8, limits: [-1.57, 1.57]}
  left_wing_elbow:     {kp: 161, kd: 16.1, torque_limit: 24.1, limits: [-1.5, 1.5]}
  left_wing_wrist:     {kp: 53.8, kd: 5.38, torque_limit: 8.07, limits: [-1.5, 1.5]}
  left_wing_tip:       {kp: 10, kd: 1, torque_limit: 1.5, limits: [-1, 1]}
  tail0:               {kp: 1180, kd: 118, torque_limit: 178, limits: [-0.5, 0.5]}
  tail1:               {kp: 697, kd: 69.7, torque_limit: 105, limits: [-0.5, 0.5]}
  tail2:               {kp: 376, kd: 37.6, torque_limit: 56.4, limits: [-0.5, 0.5]}
  tail3:               {kp: 178, kd: 17.8, torque_limit: 26.7, limits: [-0.5, 0.5]}
  tail4:               {kp: 67.1, kd: 6.71, torque_limit: 10.1, limits: [-0.5, 0.5]}
  tail5:               {kp: 15.3, kd: 1.53, torque_limit: 2.3, limits: [-0.5, 0.5]}
  right_hip:           {kp: 1030, kd: 103, torque_limit: 154, limits: [-1.5, 1.5]}
  right_knee:          {kp: 1750, kd: 175, torque_limit: 262, limits: [-1.2, 1.2]}
  right_ankle:         {kp: 531, kd: 53.1, torque_limit: 79.7, limits: [-1, 1]}
  left_hip:            {kp: 1030, kd: 103, torque_limit: 154, limits: [-1.5, 1.5]}
  left_knee:           {kp: 1750, kd: 175, torque_limit: 262, limits: [-1.2, 1.2]}
  left_ankle:          {kp: 531, kd: 53.1, torque_limit: 79.7, limits: [-1, 1]}

# bodies of the end-effector reward term: the feet (front paws are the wrist bodies), the head and the wing tips
end_effectors: [right_wrist, left_wrist, right_ankle, left_ankle, head, right_wing_tip, left_wing_tip]

# bodies whose ground contact ends an episode (everything but the four feet; a skill may override it)
fall_contact_bodies: [root, chest, neck0, neck1, neck2, head, right_shoulder, right_elbow, left_shoulder, left_elbow,
                      right_wing_shoulder, right_wing_elbow, right_wing_wrist, right_wing_tip, left_wing_shoulder,
                      left_wing_elbow, left_wing_wrist, left_wing_tip, tail0, tail1, tail2, tail3, tail4, tail5,
                      right_hip, right_knee, left_hip, left_knee]

# reward_joint_weights (the released reward's per-joint weights, conf/character/humanoid.yaml) are not given: that
# reward weighs the root and every joint alike, as DeepMimic's release had no such character to copy them from

# skill -> clip: keyframed clips written by scripts/author_creature_clips.py from assets/motions/keys/
skills:
  walk: dragon_walk
  glide: dragon_glide
