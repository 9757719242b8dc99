# The character's getup_facedown clip (conf/character/<name>.yaml, skills:), with DeepMimic's settings from
# pybullet_data/args/train_humanoid3d_getup_facedown_args.txt.
name: getup_facedown  # the character's skill of this name
# bodies whose ground contact ends an episode ([]: none; null: the character's); DeepMimic: none
fall_contact_bodies: []
