"""Write the MJCFs of the other characters of DeepMimic's Table 1: Atlas, T-Rex and Dragon.

Each character is a table of bodies below (z-up, metres, kg; forward +x, the character's right is -y), built
from capsules, spheres and boxes by ``mimic.authoring.mjcf_builder`` with the humanoid's conventions: identity body
frames (the all-zero pose is the rest pose the table describes), joints at the body origins, explicit inertials of
the solid shapes, characters colliding with the ground only. The root is placed so that the lowest point of the
rest pose, the soles of the foot boxes, is at z = 0.

Table 1 of the paper gives, per character: links, total mass, height, DoF, state and action sizes:

=========  =====  =========  ======  ===  =====  ======
character  links  mass [kg]  height  DoF  state  action
=========  =====  =========  ======  ===  =====  ======
Atlas      12     169.8      1.82    31   184    32
T-Rex      20     54.5       1.66    55   262    64
Dragon     32     72.5       1.83    79   418    94
=========  =====  =========  ======  ===  =====  ======

(state = 2 + 13 x bodies, DoF = 6 + 3 x balls + hinges, action = 4 x balls + hinges.) Atlas has 14 bodies: its
12 articulated links plus the two hands welded to the forearms, as the humanoid's wrists; its head is part of the
torso (the real robot has no neck joint), so it has 7 balls and 4 hinges. The T-Rex and the Dragon have no welded
parts.

PD gains follow one rule for all characters (``mjcf_builder.static_joint_torques``): with tau the largest
gravity torque a joint holds in the rest pose, kp = tau / 0.05 rad, kd = kp / 10 and the torque limit 3 tau;
kp is capped at I x (280 rad/s)^2, I the pitch inertia of what the joint swings, so light feet under heavy bodies
stay resolvable at 240 Hz physics (see MAX_JOINT_RATE), and a capped joint's torque limit is 3 kp x 0.05 rad.
A creature's ``gain_scale`` then multiplies kp and kd, not the torque limit (Atlas: 0.5, see ``atlas``).
``--gains`` prints the ``joints:`` block of conf/character/<name>.yaml from it.

Usage: python scripts/make_creature_mjcf.py [atlas|trex|dragon ...] [--out-dir assets/characters] [--gains]
"""

from mimic.commands.make_creature_mjcf import main

if __name__ == "__main__":
    raise SystemExit(main())
