# The character's own walk clip (conf/character/<name>.yaml, `skills:`).
name: walk
# Bodies whose ground contact ends an episode (ET): the character's body names; [] = no contact termination;
# null = the character's fall_contact_bodies. DeepMimic (pybullet_data/args/train_humanoid3d_walk_args.txt):
# --fall_contact_bodies 0-4 6-10 12-14, the humanoid's own list, and other characters use this skill too.
fall_contact_bodies: null
