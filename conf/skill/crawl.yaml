name: crawl
# Bodies whose ground contact ends an episode (ET): the character's body names; [] = no contact termination;
# null = the character's fall_contact_bodies. DeepMimic (pybullet_data/args/train_humanoid3d_crawl_args.txt):
# --fall_contact_bodies 0 1 2.
fall_contact_bodies: [root, chest, neck]
