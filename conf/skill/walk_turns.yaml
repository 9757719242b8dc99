# The walker's straight and turning gaits (pybullet_data/data/motions/walker/, one 1.233 s cycle each) as one skill
# rewarded by the best of them at the same phase (DeepMimic sec. 8), so a heading task turns with whichever fits:
#   python scripts/train.py skill=walk_turns task=heading
name: walk_turns  # a label: the clips below are what it trains on
clips: [walk_forward, turn_left0, turn_left1, turn_right0, turn_right1]  # skills of the humanoid (its skills: table)
# bodies whose ground contact ends an episode ([]: none; null: the character's); DeepMimic's walk: its own
fall_contact_bodies: null
clip_reward: max  # r_I = max over the clips at one phase (sampled: one clip drawn per episode)
