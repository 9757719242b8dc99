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

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path
from xml.etree import ElementTree as ET

from mimic import ASSETS_DIR
from mimic.authoring.mjcf_builder import Body, Geom, box, build_mjcf, capsule, sphere, write_mjcf
from mimic.cli import run_program

DEFAULT_OUT = ASSETS_DIR / "characters" / "humanoid.xml"

HINGE_AXIS_YUP = (0.0, 0.0, 1.0)  # DeepMimic's revolute joints turn about local z


@dataclass(frozen=True)
class Link:
    """One DeepMimic link, all vectors y-up, metres / kg."""

    name: str
    parent: str | None
    joint: str  # "free" | "ball" | "hinge" | "fixed"
    offset: tuple[float, float, float]  # joint position in the parent's joint frame
    mass: float
    shape: str  # "sphere" | "capsule" | "box"
    dims: tuple[float, ...]  # sphere (r,), capsule (r, cylinder length along y), box full sizes (x, y, z)
    com: tuple[float, float, float]  # centre of mass (= shape centre) in the joint frame
    joint_range: tuple[float, float] | None = None


def _side(sign: float) -> list[Link]:
    """Right (sign +1: +z in y-up) or left (sign -1) hip and shoulder chains, in the required XML order."""
    side = "right" if sign > 0 else "left"
    arm = [
        Link(f"{side}_shoulder", "chest", "ball", (-0.02405, 0.2435, sign * 0.18311),
             1.5, "capsule", (0.045, 0.18), (0.0, -0.14, 0.0)),
        Link(f"{side}_elbow", f"{side}_shoulder", "hinge", (0.0, -0.274788, 0.0),
             1.0, "capsule", (0.04, 0.135), (0.0, -0.12, 0.0), joint_range=(0.0, 3.14)),
        Link(f"{side}_wrist", f"{side}_elbow", "fixed", (0.0, -0.258947, 0.0),
             0.5, "sphere", (0.04,), (0.0, 0.0, 0.0)),
    ]
    leg = [
        Link(f"{side}_hip", "root", "ball", (0.0, 0.0, sign * 0.084887),
             4.5, "capsule", (0.055, 0.30), (0.0, -0.21, 0.0)),
        Link(f"{side}_knee", f"{side}_hip", "hinge", (0.0, -0.421546, 0.0),
             3.0, "capsule", (0.05, 0.31), (0.0, -0.20, 0.0), joint_range=(-3.14, 0.0)),
        Link(f"{side}_ankle", f"{side}_knee", "ball", (0.0, -0.40987, 0.0),
             1.0, "box", (0.177, 0.055, 0.09), (0.045, -0.0225, 0.0)),
    ]
    return arm + leg


_R_ARM_LEG, _L_ARM_LEG = _side(+1.0), _side(-1.0)
# Depth-first XML order: root > chest > neck, right arm, left arm; root > right leg, left leg.
LINKS: list[Link] = [
    Link("root", None, "free", (0.0, 0.0, 0.0), 6.0, "sphere", (0.09,), (0.0, 0.07, 0.0)),
    Link("chest", "root", "ball", (0.0, 0.236151, 0.0), 14.0, "sphere", (0.11,), (0.0, 0.12, 0.0)),
    Link("neck", "chest", "ball", (0.0, 0.223894, 0.0), 2.0, "sphere", (0.1025,), (0.0, 0.175, 0.0)),
    *_R_ARM_LEG[:3],
    *_L_ARM_LEG[:3],
    *_R_ARM_LEG[3:],
    *_L_ARM_LEG[3:],
]


def yup_to_zup(v: tuple[float, float, float]) -> tuple[float, float, float]:
    x, y, z = v
    return (x, -z, y)


def zup_geom(link: Link) -> Geom:
    """The link's collision shape as a z-up geom carrying the link's mass."""
    com = yup_to_zup(link.com)
    if link.shape == "sphere":
        (r,) = link.dims
        return sphere(r, link.mass, com)
    if link.shape == "capsule":
        # The bone runs along y-up y, which is z-up z: MuJoCo's default capsule axis, so no geom rotation.
        r, length = link.dims
        return capsule(r, length, link.mass, com)
    if link.shape == "box":
        sx, sy, sz = link.dims  # y-up full sizes -> z-up full sizes (x, z, y)
        return box((sx, sz, sy), link.mass, com)
    raise ValueError(f"unknown shape {link.shape!r} for link {link.name!r}")


def foot_sole_depth() -> float:
    """Depth of the ankle box bottom below the root origin in the T-pose (z-up), to stand the model on z=0."""
    by_name = {link.name: link for link in LINKS}
    link, z = by_name["right_ankle"], 0.0
    z += yup_to_zup(link.com)[2] - zup_geom(link).size[2]
    while link.parent is not None:
        z += yup_to_zup(link.offset)[2]
        link = by_name[link.parent]
    return -z


def zup_bodies() -> list[Body]:
    return [
        Body(link.name, link.parent, link.joint, yup_to_zup(link.offset), (zup_geom(link),),
             hinge_axis=yup_to_zup(HINGE_AXIS_YUP) if link.joint == "hinge" else None,
             joint_range=link.joint_range)
        for link in LINKS
    ]


def build_xml() -> ET.Element:
    return build_mjcf("humanoid", zup_bodies(), (0.0, 0.0, foot_sole_depth()))


def _run(argv: list[str]) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = parser.parse_args(argv)
    header = ("DeepMimic humanoid3d (pybullet scale 0.25), z-up. Generated by scripts/make_humanoid_mjcf.py "
              "from DeepMimic's humanoid3d numbers in mimic/commands/make_humanoid_mjcf.py; edit those, not this file.")
    write_mjcf(args.out, build_xml(), header)
    print(f"wrote {args.out} ({len(LINKS)} bodies, {sum(link.mass for link in LINKS):g} kg)")


def main(argv: list[str] | None = None) -> int:
    return run_program(_run, argv)
