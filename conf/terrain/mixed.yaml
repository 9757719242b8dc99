# Mixed obstacles (DeepMimic sec. 9): after a flat run-up, gaps, steps up, steps down and blocks to step over, in
# random order, each followed by a platform.
#   python scripts/train.py skill=run task=traverse terrain=mixed
name: mixed
cell: 0.05  # [m] heightfield grid spacing
strips: 32  # distinct strips, 3 m apart (env i on strip i mod 32)
strip_length: 60.0  # [m]; past its end lies the pit
strip_width: 3.0  # [m]
start_length: 5.0  # [m] flat run-up where the envs start (a clip's root travels up to ~3 m within a cycle)
spawn_x: 1.0  # [m] env origin from the strip's start
pit_depth: 2.0  # [m] depth of the gaps
step_height: [0.1, 0.25]  # [m] rise or drop of a step (the ground stays within [0, 3 x 0.25])
gap_length: [0.3, 0.6]  # [m]
platform_length: [1.5, 3.0]  # [m] after each obstacle
block_height: [0.1, 0.25]  # [m] above the ground around it
block_length: [0.3, 0.6]  # [m] along the strip
