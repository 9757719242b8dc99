# Stairs (DeepMimic sec. 9): on every strip, after a flat run-up, flights of steps up, a landing, as many down, ...
#   python scripts/train.py skill=run task=traverse terrain=stairs
name: stairs
cell: 0.05  # [m] heightfield grid spacing (a riser is a one-cell ramp)
strips: 32  # distinct strips, 3 m apart (env i on strip i mod 32)
strip_length: 60.0  # [m]; past its end lies the pit
strip_width: 3.0  # [m]
start_length: 5.0  # [m] flat run-up where the envs start (a clip's root travels up to ~3 m within a cycle)
spawn_x: 1.0  # [m] env origin from the strip's start
pit_depth: 2.0  # [m] the floor around the strips
step_height: [0.05, 0.15]  # [m] riser, one draw per flight
step_length: [0.3, 0.45]  # [m] tread, one draw per flight
steps_per_flight: [3, 6]
landing_length: [2.0, 4.0]  # [m]
