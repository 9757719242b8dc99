# The humanoid's overarm throw (assets/motions/humanoid_throw.txt, keyframed: scripts/design_throw_keys.py), for
# the throw task (conf/task/throw.yaml): which hand holds the ball and when the clip lets go.
name: throw  # the character's skill of this name
# bodies whose ground contact ends an episode ([]: none; null: the character's)
fall_contact_bodies: null
throw:
  hand: right_wrist  # the throwing hand
  hold_offset: [0.0, 0.0, -0.07]  # [m] the ball's centre in the hand's frame: just past the wrist, along the forearm
  # [s] the hand's fastest moment (12 m/s, 16 deg up, toward +x): released at the policy step ending at 37/30 s
  release_time_s: 1.233
