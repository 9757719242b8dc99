# CMU Graphics Lab motion capture in its common BVH conversion (bones Hips, LHipJoint, LeftUpLeg, LeftLeg, LeftFoot,
# LeftToeBase, LowerBack, Spine, Spine1, Neck, Neck1, Head, LeftShoulder, LeftArm, LeftForeArm, LeftHand, ...; y up,
# T-pose facing +z). Read by scripts/import_bvh.py --map cmu (mimic.authoring.bvh_retarget.BvhMapCfg).
up_axis: "+y"  # the file's up direction
forward_axis: "+z"  # the direction its rest pose faces

# character body -> the BVH joint whose world rotation it follows; a body a character does not have (Atlas's neck)
# is skipped for it. Joints left out (LHipJoint, LowerBack, Spine, Neck, Neck1, fingers) only add to the rotations
# of the joints below them.
bodies:
  root: Hips
  chest: Spine1
  neck: Head
  right_hip: RightUpLeg
  right_knee: RightLeg
  right_ankle: RightFoot
  right_shoulder: RightArm
  right_elbow: RightForeArm
  right_wrist: RightHand
  left_hip: LeftUpLeg
  left_knee: LeftLeg
  left_ankle: LeftFoot
  left_shoulder: LeftArm
  left_elbow: LeftForeArm
  left_wrist: LeftHand

feet: [right_ankle, left_ankle]  # foot bodies: their BVH joints carry the soles that touch the floor
hips: [right_hip, left_hip]  # hip bodies: the height of their midpoint scales the motion
contact_height: 0.02  # [m] a sole this close to the lowest sole point of the clip ...
contact_speed: 1.0  # [m/s] ... and slower than this touches the floor
smooth_time: 0.05  # [s] Gaussian smoothing of the root height correction
