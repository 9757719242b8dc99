# Dragon glide: a slow four-beat walk (the gait of dragon_walk.yaml, stretched to a 2 s cycle at half the speed)
# under full wing beats, two per cycle, both wings together. The body bobs with the beats: up on the downstroke.
# Units: degrees for rotations (ball joints: rotation vector [x, y, z] relative to the rest pose; y > 0 swings a
# leg back, x > 0 raises a left wing (mirrored: the right one too), z > 0 yaws left; pitch hinges: > 0 swings the
# child forward; wing elbow/wrist hinges: > 0 sweeps the outer part back; wing tip hinge: > 0 flexes the tip up),
# metres for root height/sway offsets. Phases in [0, 1) of the cycle; phase 0 is the left hind touchdown.
# `python scripts/author_creature_clips.py dragon_glide` writes assets/motions/dragon_glide.txt.
character: dragon
cycle_s: 2.0
speed: 0.3  # m/s, along +x
fps: 30

mirror:
  - {joints: [hip, knee, ankle, shoulder, elbow, wrist], shift: 0.5}
  - {joints: [wing_shoulder, wing_elbow, wing_wrist, wing_tip], shift: 0.0}

feet:
  - {body: left_ankle, stance: [0.0, 0.75], lift: 0.07}
  - {body: left_wrist, stance: [0.25, 0.0], lift: 0.07}

keys:
  # Left hind leg (touchdown 0, lift-off 0.75) and fore leg (a quarter cycle later): shorter strokes than the walk.
  - phase: 0.0
    joints: {left_hip: [0, -13, 0], left_knee: -6, left_ankle: [0, 0, 0]}
  - phase: 0.375
    joints: {left_hip: [0, 0, 0], left_knee: -9, left_ankle: [0, 0, 0]}
  - phase: 0.75
    joints: {left_hip: [0, 13, 0], left_knee: -12, left_ankle: [0, 8, 0]}
  - phase: 0.875
    joints: {left_hip: [0, -6, 0], left_knee: -45, left_ankle: [0, -18, 0]}
  - phase: 0.25
    joints: {left_shoulder: [0, -13, 0], left_elbow: -4, left_wrist: [0, 0, 0]}
  - phase: 0.625
    joints: {left_shoulder: [0, 0, 0], left_elbow: -7, left_wrist: [0, 0, 0]}
  - phase: 0.0
    joints: {left_shoulder: [0, 13, 0], left_elbow: -10, left_wrist: [0, 8, 0]}
  - phase: 0.125
    joints: {left_shoulder: [0, -5, 0], left_elbow: -45, left_wrist: [0, -12, 0]}

  # Wing beats: up at 0 and 0.5, down at 0.25 and 0.75; on the upstroke the arm folds a little (elbow back,
  # wrist forward) and the tip trails down, on the downstroke the wing spreads flat and the tip trails up.
  - phase: 0.0
    root: {height: -0.01, pitch: 0}
    joints: {left_wing_shoulder: [40, 0, 0], left_wing_elbow: 20, left_wing_wrist: -25, left_wing_tip: 0, neck0: [0, 0, 0]}
  - phase: 0.125
    joints: {left_wing_tip: 25}
  - phase: 0.25
    root: {height: 0.015, pitch: -2}
    joints: {left_wing_shoulder: [-25, 0, 0], left_wing_elbow: 5, left_wing_wrist: -5, left_wing_tip: 0, neck0: [0, 3, 0]}
  - phase: 0.375
    joints: {left_wing_tip: -25}
  - phase: 0.5
    root: {height: -0.01, pitch: 0}
    joints: {left_wing_shoulder: [40, 0, 0], left_wing_elbow: 20, left_wing_wrist: -25, left_wing_tip: 0, neck0: [0, 0, 0]}
  - phase: 0.625
    joints: {left_wing_tip: 25}
  - phase: 0.75
    root: {height: 0.015, pitch: -2}
    joints: {left_wing_shoulder: [-25, 0, 0], left_wing_elbow: 5, left_wing_wrist: -5, left_wing_tip: 0, neck0: [0, 3, 0]}
  - phase: 0.875
    joints: {left_wing_tip: -25}

  # The tail swings slowly once a cycle as a wave running back.
  - {phase: 0.0, joints: {tail0: [0, 0, 0], tail2: [0, 0, -4], tail4: [0, 0, 0]}}
  - {phase: 0.25, joints: {tail0: [0, 0, 3], tail2: [0, 0, 0], tail4: [0, 0, -5]}}
  - {phase: 0.5, joints: {tail0: [0, 0, 0], tail2: [0, 0, 4], tail4: [0, 0, 0]}}
  - {phase: 0.75, joints: {tail0: [0, 0, -3], tail2: [0, 0, 0], tail4: [0, 0, 5]}}
