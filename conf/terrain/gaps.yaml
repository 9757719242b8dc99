# Dense gaps (DeepMimic sec. 9): on every strip, after a flat run-up, platforms separated by gaps down to the pit.
#   python scripts/train.py skill=run task=traverse terrain=gaps
name: gaps
cell: 0.05  # [m] heightfield grid spacing (a gap's wall is a one-cell ramp)
strips: 32  # distinct strips, 3 m apart (env i on strip i mod 32)
strip_length: 60.0  # [m]; past its end lies the pit
strip_width: 3.0  # [m]
start_length: 5.0  # [m] flat run-up where the envs start (a clip's root travels up to ~3 m within a cycle)
spawn_x: 1.0  # [m] env origin from the strip's start
pit_depth: 2.0  # [m] depth of the gaps
gap_length: [0.3, 0.8]  # [m] along the strip
platform_length: [1.0, 2.5]  # [m] between gaps
