# The character's cartwheel clip (conf/character/<name>.yaml, skills:), with DeepMimic's settings from
# pybullet_data/args/train_humanoid3d_cartwheel_args.txt: no wrists or ankles among the fall bodies.
name: cartwheel  # the character's skill of this name
# bodies whose ground contact ends an episode ([]: none; null: the character's); DeepMimic: 0-4 6 7 9 10 12 13
fall_contact_bodies: [root, chest, neck, right_hip, right_knee, right_shoulder, right_elbow, left_hip, left_knee,
                      left_shoulder, left_elbow]
