name: getup_faceup
# Bodies whose ground contact ends an episode (ET): the character's body names; [] = no contact termination;
# null = the character's fall_contact_bodies. DeepMimic (pybullet_data/args/train_humanoid3d_getup_faceup_args.txt):
# no --fall_contact_bodies.
fall_contact_bodies: []
