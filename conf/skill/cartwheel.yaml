name: cartwheel
# Bodies whose ground contact ends an episode (ET): the character's body names; [] = no contact termination;
# null = the character's fall_contact_bodies. DeepMimic (pybullet_data/args/train_humanoid3d_cartwheel_args.txt):
# --fall_contact_bodies 0 1 2 3 4 6 7 9 10 12 13 (no wrists, no ankles).
fall_contact_bodies: [root, chest, neck, right_hip, right_knee, right_shoulder, right_elbow, left_hip, left_knee,
                      left_shoulder, left_elbow]
