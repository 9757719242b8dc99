# Dragon walk: a four-beat lateral-sequence walk (left hind, left fore, right hind, right fore, a quarter cycle
# apart), keyed on the left side; the right side replays it half a cycle later, mirrored. The wings stay spread,
# slightly raised and swept back, in phase on both sides.
# Units: degrees for rotations (ball joints: rotation vector [x, y, z] relative to the rest pose; y > 0 swings a
# leg back / pitches a forward-pointing segment nose-down, x > 0 rolls toward the right (raises a left wing),
# z > 0 yaws left; pitch hinges: > 0 swings the child forward; wing elbow/wrist hinges: > 0 sweeps the outer part
# back), metres for root height/sway offsets. Phases in [0, 1) of the cycle; phase 0 is the left hind touchdown.
# `python scripts/author_creature_clips.py dragon_walk` writes assets/motions/dragon_walk.txt; the contact
# clean-up plants each stance foot exactly (mimic/authoring/keyframes.py), so leg keys need only be roughly right.
character: dragon
cycle_s: 1.2
speed: 0.6  # m/s, along +x
fps: 30

mirror:
  - {joints: [hip, knee, ankle, shoulder, elbow, wrist], shift: 0.5}
  - {joints: [wing_shoulder, wing_elbow, wing_wrist, wing_tip], shift: 0.0}

feet:
  - {body: left_ankle, stance: [0.0, 0.7], lift: 0.08}
  - {body: left_wrist, stance: [0.25, 0.95], lift: 0.08}

keys:
  # Left hind leg: reach at touchdown (0), sweep back through stance, fold the knee in swing.
  - phase: 0.0
    joints: {left_hip: [0, -16, 0], left_knee: -6, left_ankle: [0, 0, 0]}
  - phase: 0.35
    joints: {left_hip: [0, 0, 0], left_knee: -10, left_ankle: [0, 0, 0]}
  - phase: 0.7
    joints: {left_hip: [0, 16, 0], left_knee: -14, left_ankle: [0, 10, 0]}
  - phase: 0.85
    joints: {left_hip: [0, -8, 0], left_knee: -50, left_ankle: [0, -20, 0]}
  # Left fore leg: the same stroke a quarter cycle later (touchdown at 0.25), the paw folding back in swing.
  - phase: 0.25
    joints: {left_shoulder: [0, -16, 0], left_elbow: -4, left_wrist: [0, 0, 0]}
  - phase: 0.6
    joints: {left_shoulder: [0, 0, 0], left_elbow: -8, left_wrist: [0, 0, 0]}
  - phase: 0.95
    joints: {left_shoulder: [0, 16, 0], left_elbow: -12, left_wrist: [0, 10, 0]}
  - phase: 0.1
    joints: {left_shoulder: [0, -6, 0], left_elbow: -50, left_wrist: [0, -15, 0]}
  # Wings: held spread, raised a little and swept back.
  - phase: 0.0
    joints: {left_wing_shoulder: [12, 0, 0], left_wing_elbow: 25, left_wing_wrist: -30, left_wing_tip: 0}

  # Body: a small bob twice a cycle, the back rolling and the tail wagging once a cycle (each tail segment
  # 0.08 cycle behind the one before), the neck steady.
  - phase: 0.1
    root: {height: -0.01, roll: 0, yaw: 0}
    joints: {chest: [0, 0, 0], tail0: [0, 0, 0], neck0: [0, 2, 0]}
  - phase: 0.35
    root: {height: 0.01, roll: -2, yaw: -2}
    joints: {chest: [-1, 0, 2], tail0: [0, 0, 5], neck0: [0, -1, 0], neck1: [0, 0, -2]}
  - phase: 0.6
    root: {height: -0.01, roll: 0, yaw: 0}
    joints: {chest: [0, 0, 0], tail0: [0, 0, 0], neck0: [0, 2, 0]}
  - phase: 0.85
    root: {height: 0.01, roll: 2, yaw: 2}
    joints: {chest: [1, 0, -2], tail0: [0, 0, -5], neck0: [0, -1, 0], neck1: [0, 0, 2]}
  - {phase: 0.18, joints: {tail1: [0, 0, 0]}}
  - {phase: 0.43, joints: {tail1: [0, 0, 5]}}
  - {phase: 0.68, joints: {tail1: [0, 0, 0]}}
  - {phase: 0.93, joints: {tail1: [0, 0, -5]}}
  - {phase: 0.26, joints: {tail2: [0, 0, 0]}}
  - {phase: 0.51, joints: {tail2: [0, 0, 6]}}
  - {phase: 0.76, joints: {tail2: [0, 0, 0]}}
  - {phase: 0.01, joints: {tail2: [0, 0, -6]}}
  - {phase: 0.34, joints: {tail3: [0, 0, 0]}}
  - {phase: 0.59, joints: {tail3: [0, 0, 7]}}
  - {phase: 0.84, joints: {tail3: [0, 0, 0]}}
  - {phase: 0.09, joints: {tail3: [0, 0, -7]}}
  - {phase: 0.42, joints: {tail4: [0, 0, 0]}}
  - {phase: 0.67, joints: {tail4: [0, 0, 8]}}
  - {phase: 0.92, joints: {tail4: [0, 0, 0]}}
  - {phase: 0.17, joints: {tail4: [0, 0, -8]}}
  - {phase: 0.5, joints: {tail5: [0, 0, 0]}}
  - {phase: 0.75, joints: {tail5: [0, 0, 9]}}
  - {phase: 0.0, joints: {tail5: [0, 0, 0]}}
  - {phase: 0.25, joints: {tail5: [0, 0, -9]}}
