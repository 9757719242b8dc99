# The humanoid's overarm throw, toward +x: written by scripts/design_throw_keys.py from hand and ankle
# targets (edit the poses in mimic/commands/design_throw_keys.py, not these numbers).
# `python scripts/author_creature_clips.py humanoid_throw` writes assets/motions/humanoid_throw.txt.
# Units as in mimic/authoring/keyframes.py:
# degrees, rotation vectors relative to the rest pose; root offsets in metres.
character: humanoid
loop: false
duration_s: 2.5
fps: 60
feet:
  - {body: right_ankle, stance: [[0.0, 1.0]], lift: 0.0}  # planted throughout
  - {body: left_ankle, stance: [[0.0, 0.24], [0.45, 1.0]], lift: 0.12}  # lifts at 0.6 s, strides at 1.125 s
keys:
  - phase: 0.0000  # t = 0.000 s
    root: {height: 0, sway: 0, forward: 0, pitch: 0, roll: 0, yaw: 0}
    joints: {chest: [0.0, 0.0, 0.0],
              neck: [0.0, 0.0, 0.0],
              right_shoulder: [-5.5, 8.9, 16.3],
              right_elbow: 24.4,
              left_shoulder: [5.5, 8.9, -16.3],
              left_elbow: 24.4,
              right_hip: [-0.3, -2.5, -11.3],
              right_knee: -5.1,
              right_ankle: [-0.2, -2.6, 11.3],
              left_hip: [0.0, -2.5, 0.0],
              left_knee: -5.1,
              left_ankle: [-0.0, -2.6, -0.0]}
  - phase: 0.1400  # t = 0.350 s
    root: {height: -0.03, sway: 0, forward: 0, pitch: 0, roll: 0, yaw: 0}
    joints: {chest: [0.0, 5.0, 0.0],
              neck: [0.0, -5.0, 0.0],
              right_shoulder: [-30.5, -22.4, 54.1],
              right_elbow: 96.1,
              left_shoulder: [31.9, -25.5, -52.8],
              left_elbow: 97.1,
              right_hip: [-1.5, -15.2, -11.2],
              right_knee: -30.9,
              right_ankle: [-1.5, -15.6, 11.2],
              left_hip: [0.0, -15.2, 0.0],
              left_knee: -30.9,
              left_ankle: [-0.0, -15.7, -0.0]}
  - phase: 0.2480  # t = 0.620 s
    root: {height: -0.02, sway: -0.04, forward: -0.02, pitch: 0, roll: 0, yaw: -45}
    joints: {chest: [0.0, 0.0, -20.0],
              neck: [0.0, 0.0, 50.0],
              right_shoulder: [-38.8, -28.7, 46.4],
              right_elbow: 99.6,
              left_shoulder: [42.8, -28.9, -42.8],
              left_elbow: 103.2,
              right_hip: [6.1, -15.0, 20.4],
              right_knee: -22.5,
              right_ankle: [-4.6, -5.9, 23.7],
              left_hip: [1.8, -61.4, -0.3],
              left_knee: -108.3,
              left_ankle: [-19.5, -43.9, 41.2]}
  - phase: 0.3080  # t = 0.770 s
    root: {height: -0.04, sway: -0.03, forward: 0.04, pitch: 0, roll: 0, yaw: -50}
    joints: {chest: [-3.0, -3.0, -20.0],
              neck: [3.8, 2.2, 50.0],
              right_shoulder: [-12.8, 17.7, 9.3],
              right_elbow: 34.4,
              left_shoulder: [43.3, -1.0, 21.2],
              left_elbow: 78.9,
              right_hip: [4.1, -18.7, 19.2],
              right_knee: -35.5,
              right_ankle: [-5.2, -15.8, 30.1],
              left_hip: [21.8, -55.1, 29.1],
              left_knee: -96.5,
              left_ankle: [-9.7, -37.1, 13.2]}
  - phase: 0.3680  # t = 0.920 s
    root: {height: -0.07, sway: -0.02, forward: 0.12, pitch: 0, roll: 0, yaw: -55}
    joints: {chest: [-5.0, -5.0, -20.0],
              neck: [6.3, 3.6, 50.0],
              right_shoulder: [-41.1, 28.6, -81.5],
              right_elbow: 45.4,
              left_shoulder: [53.0, -46.1, 53.8],
              left_elbow: 54.4,
              right_hip: [1.1, -20.8, 23.3],
              right_knee: -46.7,
              right_ankle: [-4.4, -26.4, 32.1],
              left_hip: [27.6, -43.1, 50.4],
              left_knee: -72.0,
              left_ankle: [-4.1, -22.7, -1.7]}
  - phase: 0.4500  # t = 1.125 s
    root: {height: -0.1, sway: 0, forward: 0.26, pitch: 0, roll: 0, yaw: -30}
    joints: {chest: [0.0, 0.0, -40.0],
              neck: [0.0, 0.0, 50.0],
              right_shoulder: [-77.5, -63.6, -77.5],
              right_elbow: 89.9,
              left_shoulder: [38.2, -60.6, 56.4],
              left_elbow: 57.6,
              right_hip: [-13.9, -10.3, -13.6],
              right_knee: -46.8,
              right_ankle: [-2.1, -37.7, 47.2],
              left_hip: [10.2, -39.2, 28.8],
              left_knee: -36.5,
              left_ankle: [0.2, 3.6, 0.1]}
  - phase: 0.4840  # t = 1.210 s
    root: {height: -0.11, sway: 0, forward: 0.32, pitch: 0, roll: 0, yaw: 0}
    joints: {chest: [0.0, 5.0, -35.0],
              neck: [0.4, -4.9, 25.0],
              right_shoulder: [-14.4, -110.0, -78.6],
              right_elbow: 95.7,
              left_shoulder: [54.4, 6.7, -24.8],
              left_elbow: 102.2,
              right_hip: [-7.2, 5.8, -18.7],
              right_knee: -36.7,
              right_ankle: [1.0, -42.1, 20.5],
              left_hip: [-1.1, -42.3, 0.1],
              left_knee: -42.8,
              left_ankle: [1.1, -0.5, 0.3]}
  - phase: 0.5080  # t = 1.270 s
    root: {height: -0.12, sway: 0, forward: 0.35, pitch: 3, roll: 0, yaw: 15}
    joints: {chest: [-15.0, 12.0, -5.0],
              neck: [16.4, -13.6, -5.3],
              right_shoulder: [-81.1, -64.5, -52.9],
              right_elbow: 81.7,
              left_shoulder: [34.6, 29.2, -7.0],
              left_elbow: 96.3,
              right_hip: [-7.2, 10.9, -40.0],
              right_knee: -30.2,
              right_ankle: [3.1, -42.1, 27.2],
              left_hip: [-6.4, -46.8, -14.4],
              left_knee: -47.3,
              left_ankle: [0.9, -3.1, 0.3]}
  - phase: 0.5280  # t = 1.320 s
    root: {height: -0.12, sway: 0, forward: 0.37, pitch: 6, roll: 0, yaw: 22}
    joints: {chest: [-20.0, 22.0, 0.0],
              neck: [22.9, -25.7, -12.7],
              right_shoulder: [-90.8, -28.6, -9.3],
              right_elbow: 79.5,
              left_shoulder: [27.1, 33.6, -9.1],
              left_elbow: 79.1,
              right_hip: [-3.7, 14.8, -47.4],
              right_knee: -21.3,
              right_ankle: [4.9, -39.4, 27.4],
              left_hip: [-8.1, -49.3, -21.4],
              left_knee: -48.5,
              left_ankle: [0.6, -4.4, 0.2]}
  - phase: 0.5640  # t = 1.410 s
    root: {height: -0.13, sway: 0, forward: 0.38, pitch: 10, roll: 0, yaw: 30}
    joints: {chest: [0.0, 35.0, 10.0],
              neck: [7.1, -35.2, -23.5],
              right_shoulder: [-80.0, -71.7, -4.1],
              right_elbow: 32.6,
              left_shoulder: [18.5, 30.1, -12.1],
              left_elbow: 58.5,
              right_hip: [-0.1, 14.2, -55.4],
              right_knee: -19.9,
              right_ankle: [6.0, -40.1, 27.8],
              left_hip: [-9.9, -54.5, -29.7],
              left_knee: -51.5,
              left_ankle: [0.3, -5.6, 0.1]}
  - phase: 0.6600  # t = 1.650 s
    root: {height: -0.14, sway: 0, forward: 0.38, pitch: 10, roll: 0, yaw: 30}
    joints: {chest: [5.0, 38.0, 15.0],
              neck: [3.6, -34.1, -28.1],
              right_shoulder: [-21.8, -45.6, 104.1],
              right_elbow: 9.8,
              left_shoulder: [15.8, 28.1, -13.1],
              left_elbow: 42.6,
              right_hip: [-1.5, 11.9, -55.4],
              right_knee: -25.9,
              right_ankle: [5.4, -43.4, 28.1],
              left_hip: [-10.3, -56.1, -29.6],
              left_knee: -54.4,
              left_ankle: [0.3, -6.8, 0.1]}
  - phase: 0.8200  # t = 2.050 s
    root: {height: -0.08, sway: 0, forward: 0.33, pitch: 3, roll: 0, yaw: 10}
    joints: {chest: [0.0, 10.0, 5.0],
              neck: [1.0, -13.0, -15.0],
              right_shoulder: [-5.8, 13.4, 10.7],
              right_elbow: 38.8,
              left_shoulder: [5.8, 13.4, -10.7],
              left_elbow: 38.8,
              right_hip: [-1.2, 15.9, -22.0],
              right_knee: -12.2,
              right_ankle: [2.1, -30.7, 12.4],
              left_hip: [-3.8, -38.2, -9.8],
              left_knee: -29.7,
              left_ankle: [0.9, 5.7, 0.2]}
  - phase: 1.0000  # t = 2.500 s
    root: {height: -0.07, sway: 0, forward: 0.3, pitch: 0, roll: 0, yaw: 0}
    joints: {chest: [0.0, 0.0, 0.0],
              neck: [0.0, 0.0, 0.0],
              right_shoulder: [-4.3, 10.3, 16.4],
              right_elbow: 25.3,
              left_shoulder: [4.3, 10.3, -16.4],
              left_elbow: 25.3,
              right_hip: [-3.3, 11.4, -11.7],
              right_knee: -20.3,
              right_ankle: [1.2, -31.7, 12.2],
              left_hip: [-1.1, -31.5, 0.1],
              left_knee: -20.2,
              left_ankle: [1.1, 11.3, 0.1]}
