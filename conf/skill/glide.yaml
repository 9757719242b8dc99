# The character's glide clip (conf/character/<name>.yaml, skills:).
name: glide  # the character's skill of this name
# bodies whose ground contact ends an episode ([]: none; null: the character's)
fall_contact_bodies: null
