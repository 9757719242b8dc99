# The ground plane at z = 0: no heightfield, no heightmap observation (the default; everything as without terrain).
name: flat
