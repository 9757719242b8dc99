"""Write the humanoid's overarm throw keys, assets/motions/keys/humanoid_throw.yaml, from the poses below.

    python scripts/design_throw_keys.py && python scripts/author_creature_clips.py humanoid_throw

No throwing clip ships with DeepMimic's data, so the throw is keyframed. Joint rotations are hard to key by hand
for an arm that swings through 150 degrees, so each key pose here says where things are instead: the root's
offsets and angles, the chest's rotation, the head's heading, and for each hand and ankle a target point and a
pole (where the elbow or knee points). Two-segment IK (mimic.authoring.limb_ik) turns the targets into shoulder,
elbow, hip and knee angles; the ankles keep the feet flat and facing +x; the result is the keys file, which
mimic.authoring.keyframes turns into the clip (interpolation, and the feet planted exactly during their stances).

The throw is toward +x, right-handed, 2.5 s: set (hands together at the chest), wind-up with the left knee raised
and the hips and shoulders turned away from the target, a stride of 0.6 m onto the left foot, the arm cocked
(elbow at shoulder height, forearm up) and laid back while the hips open, the whip (trunk rotation and lean, the
elbow extending) with the hand fastest at about 1.23 s, and the follow-through across the body to a balanced
finish. The right foot stays planted throughout.
"""

from mimic.commands.design_throw_keys import main

if __name__ == "__main__":
    raise SystemExit(main())
