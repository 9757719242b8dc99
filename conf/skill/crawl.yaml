# The character's crawl clip (conf/character/<name>.yaml, skills:), with DeepMimic's settings from
# pybullet_data/args/train_humanoid3d_crawl_args.txt.
name: crawl  # the character's skill of this name
# bodies whose ground contact ends an episode ([]: none; null: the character's); DeepMimic: 0 1 2
fall_contact_bodies: [root, chest, neck]
