# The character's run clip (conf/character/<name>.yaml, skills:), with DeepMimic's settings from
# pybullet_data/args/train_humanoid3d_run_args.txt.
name: run  # the character's skill of this name
# bodies whose ground contact ends an episode ([]: none; null: the character's); DeepMimic: 0-4 6-10 12-14 (its own)
fall_contact_bodies: null
