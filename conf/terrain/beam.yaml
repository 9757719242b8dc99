# Winding balance beam (DeepMimic sec. 9): after a flat run-up, a narrow beam over a pit whose centre line swings
# sideways; task=traverse makes d* follow it.
#   python scripts/train.py skill=walk task=traverse terrain=beam
name: beam
cell: 0.05  # [m] heightfield grid spacing (the beam's edges are one-cell ramps)
strips: 32  # distinct strips, 3 m apart (env i on strip i mod 32)
strip_length: 60.0  # [m]; past its end lies the pit
strip_width: 3.0  # [m] (at least 2 x beam_amplitude + beam_width)
start_length: 5.0  # [m] flat run-up where the envs start (a clip's root travels up to ~3 m within a cycle)
spawn_x: 1.0  # [m] env origin from the strip's start
pit_depth: 2.0  # [m] below the beam
beam_width: 0.4  # [m]
beam_amplitude: [0.3, 1.0]  # [m] sideways swing of the centre line, one draw per strip
beam_wavelength: [8.0, 16.0]  # [m] length of one swing, one draw per strip
