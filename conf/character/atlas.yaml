# An Atlas-like humanoid robot for DeepMimic's Table 1 (12 links + 2 welded hands = 14 bodies, 169.8 kg,
# 1.82 m, 31 DoF), see assets/characters/atlas.xml and scripts/make_creature_mjcf.py. Its joints carry the
# humanoid's names and rest pose (arms down, legs straight, identity frames) so humanoid clips play through the
# joint map below; it has no neck (the head is part of the torso, as on the real robot), so the clips' neck is
# left unmapped. scripts/make_creature_mjcf.py prints the gains below (`--gains`; its docstring gives their rule,
# here at gain_scale 0.5: kp and kd halved, as stiff per kg as the humanoid); limits are robot-like ranges.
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

# rotor-like inertia [kg m^2] added to every actuated DoF, which keeps light distal links stable under random targets
armature: 0.01

# every actuated MJCF joint: kp [N m/rad], kd [N m s/rad], torque_limit [N m], limits [rad] (they scale actions)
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

end_effectors: [right_ankle, left_ankle, right_wrist, left_wrist]  # bodies of the end-effector reward term

# bodies whose ground contact ends an episode (everything but the feet; a skill may override it)
fall_contact_bodies: [root, chest, right_shoulder, right_elbow, right_wrist, left_shoulder, left_elbow, left_wrist,
                      right_hip, right_knee, left_hip, left_knee]

# How scripts/retarget_clips.py makes Atlas's clips from the humanoid's (mimic.authoring.retarget): local joint
# rotations copied through clip_joints, the root path scaled by the leg-length ratio, hinges clamped to the MJCF
# ranges, and the root height corrected so that a sole touches the floor wherever the humanoid's foot is in contact.
retarget:
  source: humanoid  # the character whose clips are retargeted
  clips: {atlas_walk: walk, atlas_run: run, atlas_backflip: backflip}  # output clip -> the source's skill
  feet: [right_ankle, left_ankle]  # foot bodies: contacts and sole heights
  hips: [right_hip, left_hip]  # hip bodies: hip-to-sole distances give the leg-length ratio
  contact_height: 0.02  # [m] a source sole lower than this ...
  contact_speed: 1.0  # [m/s] ... and slower than this is in contact
  smooth_time: 0.05  # [s] Gaussian smoothing of the root height correction

# reward_joint_weights (the released reward's per-joint weights, conf/character/humanoid.yaml) are not given: that
# reward weighs the root and every joint alike, as DeepMimic's release had no such character to copy them from

# skill -> clip: the humanoid's clips retargeted by scripts/retarget_clips.py (humanoid3d layout, neck: identity)
skills:
  walk: atlas_walk
  run: atlas_run
  backflip: atlas_backflip
