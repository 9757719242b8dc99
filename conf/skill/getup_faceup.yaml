# The character's getup_faceup clip (conf/character/<name>.yaml, skills:), with DeepMimic's settings from
# pybullet_data/args/train_humanoid3d_getup_faceup_args.txt.
name: getup_faceup  # the character's skill of this name
# bodies whose ground contact ends an episode ([]: none; null: the character's); DeepMimic: none
fall_contact_bodies: []
