# T-Rex walk: one gait cycle, keyed on the left side; the right side replays it half a cycle later, mirrored.
# Units: degrees for rotations (ball joints: rotation vector [x, y, z] relative to the rest pose; y > 0 swings a
# leg back / pitches a forward-pointing segment nose-down, x > 0 rolls toward the right, z > 0 yaws left; pitch
# hinges: > 0 swings the child forward), metres for root height/sway offsets. Phases in [0, 1) of the cycle.
# Phase 0 is the left foot's touchdown. `python scripts/author_creature_clips.py trex_walk` writes
# assets/motions/trex_walk.txt; the contact clean-up then plants each stance foot exactly (see
# mimic/authoring/keyframes.py), so the leg keys below only need to be roughly right in stance.
character: trex
cycle_s: 1.0
speed: 0.7  # m/s, along +x
fps: 30

mirror:
  - {joints: [hip, knee, ankle, shoulder, elbow], shift: 0.5}

feet:
  - {body: left_ankle, stance: [0.0, 0.6], lift: 0.09}

keys:
  # Left leg: reach forward at touchdown, sweep back through stance, fold the knee and raise the toe in swing.
  - phase: 0.0
    joints: {left_hip: [0, -17, 0], left_knee: -6, left_ankle: [0, 0, 0], left_shoulder: [0, 8, 0], left_elbow: 30}
  - phase: 0.3
    joints: {left_hip: [0, 0, 0], left_knee: -10, left_ankle: [0, 0, 0]}
  - phase: 0.6
    joints: {left_hip: [0, 17, 0], left_knee: -14, left_ankle: [0, 10, 0], left_shoulder: [0, -8, 0], left_elbow: 40}
  - phase: 0.8
    joints: {left_hip: [0, -12, 0], left_knee: -50, left_ankle: [0, -25, 0]}

  # Body: the pelvis bobs twice a cycle and leans/sways over the stance foot; the neck counter-pitches so the
  # head stays level; the tail wags once a cycle as a wave running back, each segment 0.1 cycle behind the last.
  - phase: 0.05
    root: {height: -0.015, roll: 0, sway: 0, yaw: 0}
    joints: {chest: [0, 0, 0], neck0: [0, 2, 0], tail0: [0, 0, 0]}
  - phase: 0.3
    root: {height: 0.015, roll: -3, sway: 0.025, yaw: -3}
    joints: {chest: [-1.5, 0, 3], neck0: [0, -2, 0], neck1: [0, 0, -2], tail0: [0, 0, 6]}
  - phase: 0.55
    root: {height: -0.015, roll: 0, sway: 0, yaw: 0}
    joints: {chest: [0, 0, 0], neck0: [0, 2, 0], tail0: [0, 0, 0]}
  - phase: 0.8
    root: {height: 0.015, roll: 3, sway: -0.025, yaw: 3}
    joints: {chest: [1.5, 0, -3], neck0: [0, -2, 0], neck1: [0, 0, 2], tail0: [0, 0, -6]}
  - phase: 0.15
    joints: {tail1: [0, 0, 0]}
  - phase: 0.4
    joints: {tail1: [0, 0, 6]}
  - phase: 0.65
    joints: {tail1: [0, 0, 0]}
  - phase: 0.9
    joints: {tail1: [0, 0, -6]}
  - phase: 0.25
    joints: {tail2: [0, 0, 0]}
  - phase: 0.5
    joints: {tail2: [0, 0, 7]}
  - phase: 0.75
    joints: {tail2: [0, 0, 0]}
  - phase: 0.0
    joints: {tail2: [0, 0, -7]}
  - phase: 0.35
    joints: {tail3: [0, 0, 0]}
  - phase: 0.6
    joints: {tail3: [0, 0, 8]}
  - phase: 0.85
    joints: {tail3: [0, 0, 0]}
  - phase: 0.1
    joints: {tail3: [0, 0, -8]}
  - phase: 0.45
    joints: {tail4: [0, 0, 0]}
  - phase: 0.7
    joints: {tail4: [0, 0, 8]}
  - phase: 0.95
    joints: {tail4: [0, 0, 0]}
  - phase: 0.2
    joints: {tail4: [0, 0, -8]}
