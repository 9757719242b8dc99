"""Write assets/characters/humanoid.xml: DeepMimic's humanoid3d as a z-up MJCF.

Every number below is the y-up value of /work/shared/notes/deepmimic_data.md section 2 (pybullet's
``humanoid.urdf`` at ``globalScaling=0.25``), so the XML can be audited against the notes line by line.
The script only converts axes, computes solid-body inertias and formats XML.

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
import math
from dataclasses import dataclass
from pathlib import Path
from xml.dom import minidom
from xml.etree import ElementTree as ET

PROJECT_ROOT = Path(__file__).resolve().parent.parent
DEFAULT_OUT = PROJECT_ROOT / "assets" / "characters" / "humanoid.xml"

FRICTION = (0.9, 0.005, 0.0001)  # sliding 0.9 as the pybullet port; MuJoCo's default torsional/rolling terms
CONTYPE, CONAFFINITY = 2, 1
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


def sphere_inertia(mass: float, r: float) -> tuple[float, float, float]:
    i = 0.4 * mass * r * r
    return (i, i, i)


def capsule_inertia(mass: float, r: float, length: float) -> tuple[float, float, float]:
    """Solid capsule along z: a cylinder of ``length`` plus two hemispheres of radius r, uniform density."""
    h = 0.5 * length
    v_cyl = math.pi * r * r * length
    v_sph = 4.0 / 3.0 * math.pi * r**3
    m_cyl = mass * v_cyl / (v_cyl + v_sph)
    m_sph = mass - m_cyl
    axial = 0.5 * m_cyl * r * r + 0.4 * m_sph * r * r
    # Hemisphere pair about the capsule centre: own inertia 83/320 m r^2 plus parallel axis at h + 3r/8,
    # which sums to m (0.4 r^2 + h^2 + 0.75 h r).
    transverse = m_cyl * (r * r / 4.0 + length * length / 12.0) + m_sph * (0.4 * r * r + h * h + 0.75 * h * r)
    return (transverse, transverse, axial)


def box_inertia(mass: float, sx: float, sy: float, sz: float) -> tuple[float, float, float]:
    """Solid box with full side lengths sx, sy, sz."""
    k = mass / 12.0
    return (k * (sy * sy + sz * sz), k * (sx * sx + sz * sz), k * (sx * sx + sy * sy))


def zup_shape(link: Link) -> tuple[str, tuple[float, ...], tuple[float, float, float]]:
    """(MJCF geom type, MJCF size, diagonal inertia about the COM in the z-up body frame)."""
    if link.shape == "sphere":
        (r,) = link.dims
        return "sphere", (r,), sphere_inertia(link.mass, r)
    if link.shape == "capsule":
        # The bone runs along y-up y, which is z-up z: MuJoCo's default capsule axis, so no geom rotation.
        r, length = link.dims
        return "capsule", (r, 0.5 * length), capsule_inertia(link.mass, r, length)
    if link.shape == "box":
        sx, sy, sz = link.dims  # y-up full sizes -> z-up full sizes (x, z, y); MJCF wants half sizes
        full = (sx, sz, sy)
        return "box", tuple(0.5 * s for s in full), box_inertia(link.mass, *full)
    raise ValueError(f"unknown shape {link.shape!r} for link {link.name!r}")


def _fmt(values) -> str:
    return " ".join(f"{v:.9g}" if v != 0 else "0" for v in values)


def foot_sole_depth() -> float:
    """Depth of the ankle box bottom below the root origin in the T-pose (z-up), to stand the model on z=0."""
    by_name = {link.name: link for link in LINKS}
    link, z = by_name["right_ankle"], 0.0
    _, half, _ = zup_shape(link)
    z += yup_to_zup(link.com)[2] - half[2]
    while link.parent is not None:
        z += yup_to_zup(link.offset)[2]
        link = by_name[link.parent]
    return -z


def build_xml() -> ET.Element:
    mujoco = ET.Element("mujoco", model="humanoid")
    ET.SubElement(mujoco, "compiler", angle="radian", autolimits="true")
    world = ET.SubElement(mujoco, "worldbody")
    elements: dict[str, ET.Element] = {}
    for link in LINKS:
        parent_el = world if link.parent is None else elements[link.parent]
        pos = (0.0, 0.0, foot_sole_depth()) if link.parent is None else yup_to_zup(link.offset)
        body = ET.SubElement(parent_el, "body", name=link.name, pos=_fmt(pos))
        elements[link.name] = body
        if link.joint == "free":
            ET.SubElement(body, "freejoint", name=link.name)
        elif link.joint == "ball":
            ET.SubElement(body, "joint", name=link.name, type="ball", pos="0 0 0")
        elif link.joint == "hinge":
            lo, hi = link.joint_range
            ET.SubElement(body, "joint", name=link.name, type="hinge", pos="0 0 0",
                          axis=_fmt(yup_to_zup(HINGE_AXIS_YUP)), range=_fmt((lo, hi)))
        geom_type, size, inertia = zup_shape(link)
        com = yup_to_zup(link.com)
        ET.SubElement(body, "inertial", pos=_fmt(com), mass=_fmt((link.mass,)), diaginertia=_fmt(inertia))
        ET.SubElement(body, "geom", name=f"{link.name}_geom", type=geom_type, size=_fmt(size), pos=_fmt(com),
                      friction=_fmt(FRICTION), contype=str(CONTYPE), conaffinity=str(CONAFFINITY))
    return mujoco


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = parser.parse_args()
    header = ("DeepMimic humanoid3d (pybullet scale 0.25), z-up. Generated by scripts/make_humanoid_mjcf.py "
              "from notes/deepmimic_data.md; edit the script, not this file.")
    pretty = minidom.parseString(ET.tostring(build_xml())).toprettyxml(indent="  ")
    body = pretty.split("\n", 1)[1]  # drop minidom's <?xml?> line to put the comment first
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(f"<!-- {header} -->\n{body}")
    print(f"wrote {args.out} ({len(LINKS)} bodies, {sum(l.mass for l in LINKS):g} kg)")


if __name__ == "__main__":
    main()
