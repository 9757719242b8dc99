name: jump
# Bodies whose ground contact ends an episode (ET): the character's body names; [] = no contact termination;
# null = the character's fall_contact_bodies. DeepMimic (pybullet_data/args/train_humanoid3d_jump_args.txt):
# --fall_contact_bodies 0-4 6-10 12-14, the humanoid's own list.
fall_contact_bodies: null
