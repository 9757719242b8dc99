"""Write assets/characters/humanoid.xml: DeepMimic's humanoid3d as a z-up MJCF.

Every number below is the y-up value of pybullet_data's ``humanoid/humanoid.urdf`` at ``globalScaling=0.25``
(the pybullet port's scale), so the XML can be audited against that file line by line.
The script only converts axes; ``mimic.authoring.mjcf_builder`` computes the solid-body inertias and writes the XML.

Conventions of the output:
* y-up -> z-up by (x, y, z) -> (x, -z, y): forward +x, up +z, the character's right is -y.
* Every body frame has identity orientation, so the all-zero pose is the clips' T-pose and a clip's joint
  rotations (converted to z-up) apply unchanged. Joints sit at the body origin.
* Hinges turn about DeepMimic's local z, i.e. (0, -1, 0) after conversion, so a clip's hinge angle is used as is.
* Each body carries an explicit ``<inertial>`` (mass from the notes, inertia of the solid collision shape with
  uniform density), which both MuJoCo and Newton take instead of geom-derived mass.
* Collision bits: character geoms contype=2 / conaffinity=1, the ground (added by the simulator) 1 / 2, so
  characters touch the ground only: never each other, never themselves.

Usage: python scripts/make_humanoid_mjcf.py [--out assets/characters/humanoid.xml]
"""

from mimic.commands.make_humanoid_mjcf import main

if __name__ == "__main__":
    raise SystemExit(main())
