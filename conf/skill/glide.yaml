name: glide
# Bodies whose ground contact ends an episode (ET): the character's body names; [] = no contact termination;
# null = the character's fall_contact_bodies.
fall_contact_bodies: null
