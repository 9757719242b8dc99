# The humanoid's own skeleton as mimic.authoring.bvh.clip_to_bvh writes it (a BVH joint per body, named after it, in
# DeepMimic's y-up frame, facing +x): the map of a round trip through BVH, and a template for new maps.
# Read by scripts/import_bvh.py --map humanoid (mimic.authoring.bvh_retarget.BvhMapCfg).
up_axis: "+y"  # the file's up direction
forward_axis: "+x"  # the direction its rest pose faces

# character body -> the BVH joint whose world rotation it follows; a body a character does not have (Atlas's neck)
# is skipped for it. Welded bodies (the wrists) only mark the far end of the bone before them.
bodies:
  root: root
  chest: chest
  neck: neck
  right_hip: right_hip
  right_knee: right_knee
  right_ankle: right_ankle
  right_shoulder: right_shoulder
  right_elbow: right_elbow
  right_wrist: right_wrist
  left_hip: left_hip
  left_knee: left_knee
  left_ankle: left_ankle
  left_shoulder: left_shoulder
  left_elbow: left_elbow
  left_wrist: left_wrist

feet: [right_ankle, left_ankle]  # foot bodies: their BVH joints carry the soles that touch the floor
hips: [right_hip, left_hip]  # hip bodies: the height of their midpoint scales the motion
contact_height: 0.02  # [m] a sole this close to the lowest sole point of the clip ...
contact_speed: 1.0  # [m/s] ... and slower than this touches the floor
smooth_time: 0.05  # [s] Gaussian smoothing of the root height correction
