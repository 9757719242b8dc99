# An Atlas-like humanoid robot for DeepMimic's Table 1 (12 links + 2 welded hands = 14 bodies, 169.8 kg,
# 1.82 m, 31 DoF), see assets/characters/atlas.xml and scripts/make_creature_mjcf.py. Its joints carry the
# humanoid's names and rest pose (arms down, legs straight, identity frames) so humanoid clips play through the
# joint map below; it has no neck (the head is part of the torso, as on the real robot), so the clips' neck is
# left unmapped.
name: atlas
mjcf: assets/characters/atlas.xml  # relative to the project root
clip_layout: humanoid3d  # DeepMimic 44-column clips (mimic.motion.clip.CLIP_LAYOUTS)

# clip joint -> MJCF joint
clip_joints:
  chest: chest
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

# Rotor-like inertia [kg m^2] added to every actuated DoF, as for the humanoid: without it random PD targets
# spin the light distal links (feet, arm and wing tips) up until MuJoCo diverges at 240 Hz; with 0.01 the
# joint rates stay below ~100 rad/s (measured: 8 envs x 150 steps of random targets within the limits).
armature: 0.01

# Every actuated MJCF joint, printed by `python scripts/make_creature_mjcf.py atlas --gains`: with tau the largest
# gravity torque the joint holds in the rest pose, kp = tau / 0.05 rad [N m/rad], capped at I (280 rad/s)^2 where
# the joint swings a light foot (I: its pitch inertia), kd = kp / 10 [N m s/rad], torque_limit = 3 kp 0.05 rad
# [N m, per component], i.e. 3 tau where kp is not capped; then kp and kd are halved (the script's gain_scale
# 0.5: as stiff per kg as the humanoid; per sample Atlas then learns ~1.4x longer episodes than at full
# stiffness, benchmarks/CPU.md), the torque limits kept. `limits` [rad] are robot-like ranges (hinges: the MJCF
# ranges) that set the action scaling as for the humanoid.
joints:
  chest:          {kp: 2370, kd: 237, torque_limit: 711, limits: [-0.66, 0.66]}
  right_shoulder: {kp: 477, kd: 47.7, torque_limit: 143, limits: [-1.57, 1.57]}
  right_elbow:    {kp: 148, kd: 14.8, torque_limit: 44.3, limits: [0, 2.36]}
  left_shoulder:  {kp: 477, kd: 47.7, torque_limit: 143, limits: [-1.57, 1.57]}
  left_elbow:     {kp: 148, kd: 14.8, torque_limit: 44.3, limits: [0, 2.36]}
  right_hip:      {kp: 1870, kd: 187, torque_limit: 561, limits: [-1.6, 1.6]}
  right_knee:     {kp: 4860, kd: 486, torque_limit: 1460, limits: [-2.36, 0]}
  right_ankle:    {kp: 1010, kd: 101, torque_limit: 302, limits: [-0.8, 0.8]}
  left_hip:       {kp: 1870, kd: 187, torque_limit: 561, limits: [-1.6, 1.6]}
  left_knee:      {kp: 4860, kd: 486, torque_limit: 1460, limits: [-2.36, 0]}
  left_ankle:     {kp: 1010, kd: 101, torque_limit: 302, limits: [-0.8, 0.8]}

end_effectors: [right_ankle, left_ankle, right_wrist, left_wrist]

# Ground contact of any of these ends an episode (early termination): everything but the feet; a skill's own
# `fall_contact_bodies` (conf/skill/*.yaml) overrides it.
fall_contact_bodies: [root, chest, right_shoulder, right_elbow, right_wrist, left_shoulder, left_elbow, left_wrist,
                      right_hip, right_knee, left_hip, left_knee]

# How scripts/retarget_clips.py makes Atlas's clips from the humanoid's (mimic.authoring.retarget): local joint
# rotations copied through clip_joints, root path scaled by the leg-length ratio (hip-to-sole 0.93 / 0.881 m, from
# the MJCFs), hinges clamped to the MJCF ranges, and the root height corrected so a sole touches z = 0 wherever the
# humanoid's foot is in contact (its lowest sole point below contact_height [m] and slower than contact_speed
# [m/s]), smoothed by a Gaussian of smooth_time [s] and never leaving a sole below the floor.
retarget:
  source: humanoid
  clips: {atlas_walk: walk, atlas_run: run, atlas_backflip: backflip}  # output clip -> the source's skill
  feet: [right_ankle, left_ankle]
  hips: [right_hip, left_hip]
  contact_height: 0.02
  contact_speed: 1.0
  smooth_time: 0.05

# skill -> clip (see conf/character/humanoid.yaml): the humanoid clips retargeted by scripts/retarget_clips.py,
# in the humanoid3d layout (neck column: identity).
skills:
  walk: atlas_walk
  run: atlas_run
  backflip: atlas_backflip
