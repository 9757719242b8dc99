name: roll
# Bodies whose ground contact ends an episode (ET): the character's body names; [] = no contact termination;
# null = the character's fall_contact_bodies. DeepMimic (pybullet_data/args/train_humanoid3d_roll_args.txt):
# no --fall_contact_bodies.
fall_contact_bodies: []
