"""Writing character MJCFs from tables of primitive shapes: solid inertias, composite bodies, the XML.

Used by ``scripts/make_humanoid_mjcf.py`` and ``scripts/make_creature_mjcf.py``, so every character asset follows
the same conventions:

* z-up; every body frame has identity orientation, so the all-zero joint pose is the pose the table describes
  (the rest pose) and a clip's local rotations apply unchanged. Joints sit at the body origin.
* Each body carries an explicit ``<inertial>``: the mass of its shapes, and the inertia of the solid shapes
  (uniform density per shape) about their common centre of mass. MuJoCo and Newton both take it as is instead
  of deriving mass from the geoms.
* Collision bits: character geoms contype=2 / conaffinity=1, the ground (added by the simulator) 1 / 2, so
  characters touch the ground only: never each other, never themselves.

Shapes are axis-aligned except capsules, which may point anywhere (written with ``fromto`` unless they lie
along z); a capsule's inertia only depends on its axis, so no orientation has to be carried around.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from xml.dom import minidom
from xml.etree import ElementTree as ET

import numpy as np

__all__ = [
    "FRICTION",
    "CONTYPE",
    "CONAFFINITY",
    "Geom",
    "Body",
    "sphere",
    "box",
    "capsule",
    "capsule_between",
    "bone",
    "sphere_inertia",
    "capsule_inertia",
    "box_inertia",
    "body_inertial",
    "rest_positions",
    "geom_z_range",
    "standing_root_height",
    "static_joint_torques",
    "subtree_pitch_inertias",
    "build_mjcf",
    "write_mjcf",
]

FRICTION = (0.9, 0.005, 0.0001)  # sliding 0.9 as the pybullet port; MuJoCo's default torsional/rolling terms
CONTYPE, CONAFFINITY = 2, 1
_Z = (0.0, 0.0, 1.0)


@dataclass(frozen=True)
class Geom:
    """One solid primitive of a body, in the body frame (metres, kg).

    ``size`` is MJCF's: sphere ``(r,)``, capsule ``(r, half cylinder length)``, box half sizes ``(hx, hy, hz)``.
    ``axis`` (unit) is a capsule's direction; boxes are axis-aligned.
    """

    kind: str  # "sphere" | "capsule" | "box"
    mass: float
    size: tuple[float, ...]
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
    axis: tuple[float, float, float] = _Z
    name: str = ""  # "" names the geom "<body>_geom", otherwise "<body>_<name>_geom"

    def __post_init__(self):
        expected = {"sphere": 1, "capsule": 2, "box": 3}
        if self.kind not in expected or len(self.size) != expected[self.kind]:
            raise ValueError(f"geom {self.name!r}: {self.kind!r} with size {self.size} (sphere r / capsule r, half "
                             f"length / box half sizes)")
        if self.mass <= 0.0 or min(self.size) <= 0.0:
            raise ValueError(f"geom {self.name!r}: mass and sizes must be > 0")
        if abs(math.dist(self.axis, (0.0, 0.0, 0.0)) - 1.0) > 1e-9:
            raise ValueError(f"geom {self.name!r}: axis {self.axis} is not a unit vector")


@dataclass(frozen=True)
class Body:
    """One body of the tree: its joint (at the body origin) and its shapes. Listed parents before children, in
    the depth-first order the XML should have."""

    name: str
    parent: str | None
    joint: str  # "free" | "ball" | "hinge" | "fixed"
    pos: tuple[float, float, float]  # origin in the parent's frame (root: in the world)
    geoms: tuple[Geom, ...]
    hinge_axis: tuple[float, float, float] | None = None
    joint_range: tuple[float, float] | None = None  # hinge limits [rad]

    @property
    def mass(self) -> float:
        return sum(g.mass for g in self.geoms)


def sphere(r: float, mass: float, pos=(0.0, 0.0, 0.0), name: str = "") -> Geom:
    return Geom("sphere", mass, (r,), tuple(pos), name=name)


def box(full_size, mass: float, pos=(0.0, 0.0, 0.0), name: str = "") -> Geom:
    """An axis-aligned box of full side lengths ``full_size`` centred at ``pos``."""
    return Geom("box", mass, tuple(0.5 * s for s in full_size), tuple(pos), name=name)


def capsule(r: float, length: float, mass: float, pos=(0.0, 0.0, 0.0), name: str = "") -> Geom:
    """A capsule along z with a cylinder of ``length`` centred at ``pos``."""
    return Geom("capsule", mass, (r, 0.5 * length), tuple(pos), name=name)


def capsule_between(a, b, r: float, mass: float, name: str = "") -> Geom:
    """A capsule whose cylinder runs from point ``a`` to point ``b`` (the caps reach r beyond them)."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    length = float(np.linalg.norm(b - a))
    if length <= 0.0:
        raise ValueError(f"capsule {name!r}: the end points coincide")
    return Geom("capsule", mass, (r, 0.5 * length), tuple(float(v) for v in 0.5 * (a + b)),
                tuple(float(v) for v in (b - a) / length), name=name)


def bone(a, b, r: float, mass: float, name: str = "") -> Geom:
    """A capsule reaching from point ``a`` to point ``b``, caps included (so it ends at the joints it joins)."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    length = float(np.linalg.norm(b - a))
    if length <= 2.0 * r:
        raise ValueError(f"bone {name!r}: {length:g} m is too short for radius {r:g} m")
    d = (b - a) / length
    return capsule_between(a + r * d, b - r * d, r, mass, name=name)


# ----------------------------------------------------------------------------------------------- inertias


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


def _geom_inertia(geom: Geom) -> np.ndarray:
    """[3, 3] inertia of one geom about its own centre, in the body frame."""
    if geom.kind == "sphere":
        return np.diag(sphere_inertia(geom.mass, geom.size[0]))
    if geom.kind == "box":
        return np.diag(box_inertia(geom.mass, *(2.0 * h for h in geom.size)))
    r, half = geom.size
    transverse, _, axial = capsule_inertia(geom.mass, r, 2.0 * half)
    if geom.axis == _Z:
        return np.diag((transverse, transverse, axial))
    d = np.asarray(geom.axis)
    along = np.outer(d, d)  # axially symmetric: transverse across the axis, axial along it
    return transverse * (np.eye(3) - along) + axial * along


def body_inertial(body: Body) -> tuple[float, tuple[float, float, float], np.ndarray]:
    """(mass, centre of mass, [3, 3] inertia about the centre of mass), all in the body frame."""
    mass = body.mass
    if len(body.geoms) == 1:  # the shape's own centre, without the rounding of a weighted mean
        (geom,) = body.geoms
        return mass, geom.pos, _geom_inertia(geom)
    com = sum(g.mass * np.asarray(g.pos) for g in body.geoms) / mass
    inertia = np.zeros((3, 3))
    for g in body.geoms:
        r = np.asarray(g.pos) - com
        inertia += _geom_inertia(g) + g.mass * (r @ r * np.eye(3) - np.outer(r, r))
    return mass, tuple(float(c) for c in com), inertia


# ----------------------------------------------------------------------------------------------- rest pose


def rest_positions(bodies: list[Body], root_pos=(0.0, 0.0, 0.0)) -> dict[str, np.ndarray]:
    """World position of every body origin in the all-zero pose (identity frames: offsets simply add up)."""
    world: dict[str, np.ndarray] = {}
    for b in bodies:
        base = np.asarray(root_pos, dtype=np.float64) if b.parent is None else world[b.parent]
        world[b.name] = base + (0.0 if b.parent is None else np.asarray(b.pos, dtype=np.float64))
    return world


def geom_z_range(geom: Geom, origin_z: float) -> tuple[float, float]:
    """(lowest, highest) z of a geom of a body whose origin is at height ``origin_z`` (identity rotation)."""
    z = origin_z + geom.pos[2]
    if geom.kind == "sphere":
        reach = geom.size[0]
    elif geom.kind == "box":
        reach = geom.size[2]
    else:
        r, half = geom.size
        reach = abs(geom.axis[2]) * half + r
    return z - reach, z + reach


def standing_root_height(bodies: list[Body]) -> float:
    """Root height that puts the lowest point of the rest pose on z = 0."""
    world = rest_positions(bodies)
    return -min(geom_z_range(g, world[b.name][2])[0] for b in bodies for g in b.geoms)


def _subtrees(bodies: list[Body]) -> dict[str, list[str]]:
    """Each body's name -> the names of the bodies at and below it."""
    below = {b.name: [b.name] for b in bodies}
    for b in reversed(bodies):  # children come after their parents
        if b.parent is not None:
            below[b.parent] += below[b.name]
    return below


def static_joint_torques(bodies: list[Body], feet: list[str], gravity: float = 9.81) -> dict[str, float]:
    """The largest gravity torque each actuated joint holds in the rest pose, by one rule for every character.

    A joint carries the bodies below it (its subtree: mass M, centre of mass at distance L from the joint,
    torque M g L when that lever is horizontal, the worst orientation). A joint on the way to a foot also carries
    its foot's share of the rest of the body (complement mass / number of feet, at the complement's centre of
    mass). The larger of the two is the joint's static torque.
    """
    world = rest_positions(bodies)
    mass = {b.name: b.mass for b in bodies}
    com = {b.name: world[b.name] + np.asarray(body_inertial(b)[1]) for b in bodies}
    total = sum(mass.values())
    whole_moment = sum(mass[n] * com[n] for n in mass)
    torques = {}
    for b, below in ((b, _subtrees(bodies)[b.name]) for b in bodies if b.joint in ("ball", "hinge")):
        m_sub = sum(mass[n] for n in below)
        moment_sub = sum(mass[n] * com[n] for n in below)
        torque = m_sub * gravity * float(np.linalg.norm(moment_sub / m_sub - world[b.name]))
        if any(f in below for f in feet):
            m_rest = total - m_sub
            lever = float(np.linalg.norm((whole_moment - moment_sub) / m_rest - world[b.name]))
            torque = max(torque, m_rest / len(feet) * gravity * lever)
        torques[b.name] = torque
    return torques


def subtree_pitch_inertias(bodies: list[Body]) -> dict[str, float]:
    """Inertia [kg m^2] of each jointed body's subtree about the lateral (y) axis through its joint, in the rest
    pose: what a pitching joint (legs, spine, neck, tail) swings."""
    world = rest_positions(bodies)
    inertial = {b.name: body_inertial(b) for b in bodies}
    out = {}
    for b, below in ((b, _subtrees(bodies)[b.name]) for b in bodies if b.joint in ("ball", "hinge")):
        total = 0.0
        for n in below:
            m, com, inertia = inertial[n]
            dx, _, dz = world[n] + np.asarray(com) - world[b.name]
            total += float(inertia[1, 1]) + m * (dx * dx + dz * dz)
        out[b.name] = total
    return out


# ----------------------------------------------------------------------------------------------- XML


def _fmt(values) -> str:
    return " ".join(f"{v:.9g}" if v != 0 else "0" for v in values)


def _geom_element(parent: ET.Element, body: Body, geom: Geom) -> None:
    name = f"{body.name}_{geom.name}_geom" if geom.name else f"{body.name}_geom"
    attrs = {"name": name, "type": geom.kind}
    if geom.kind == "capsule" and geom.axis != _Z:
        r, half = geom.size
        c, d = np.asarray(geom.pos), np.asarray(geom.axis)
        attrs["size"] = _fmt((r,))
        attrs["fromto"] = _fmt((*(c - half * d), *(c + half * d)))
    else:
        attrs["size"] = _fmt(geom.size)
        attrs["pos"] = _fmt(geom.pos)
    ET.SubElement(parent, "geom", **attrs, friction=_fmt(FRICTION), contype=str(CONTYPE),
                  conaffinity=str(CONAFFINITY))


def build_mjcf(model_name: str, bodies: list[Body], root_pos) -> ET.Element:
    """The ``<mujoco>`` element of a character: one ``<body>`` per table row, the root at ``root_pos``."""
    mujoco = ET.Element("mujoco", model=model_name)
    ET.SubElement(mujoco, "compiler", angle="radian", autolimits="true")
    world = ET.SubElement(mujoco, "worldbody")
    elements: dict[str, ET.Element] = {}
    for b in bodies:
        if (b.parent is None) != (b.joint == "free"):
            raise ValueError(f"body {b.name!r}: only the root (no parent) has the free joint")
        parent_el = world if b.parent is None else elements[b.parent]
        body = ET.SubElement(parent_el, "body", name=b.name, pos=_fmt(root_pos if b.parent is None else b.pos))
        elements[b.name] = body
        if b.joint == "free":
            ET.SubElement(body, "freejoint", name=b.name)
        elif b.joint == "ball":
            ET.SubElement(body, "joint", name=b.name, type="ball", pos="0 0 0")
        elif b.joint == "hinge":
            lo, hi = b.joint_range
            ET.SubElement(body, "joint", name=b.name, type="hinge", pos="0 0 0", axis=_fmt(b.hinge_axis),
                          range=_fmt((lo, hi)))
        elif b.joint != "fixed":
            raise ValueError(f"body {b.name!r}: unknown joint type {b.joint!r}")
        mass, com, inertia = body_inertial(b)
        off_diagonal = (inertia[0, 1], inertia[0, 2], inertia[1, 2])
        if any(off_diagonal):
            # MuJoCo's order: ixx iyy izz ixy ixz iyz
            ET.SubElement(body, "inertial", pos=_fmt(com), mass=_fmt((mass,)),
                          fullinertia=_fmt((*np.diag(inertia), *off_diagonal)))
        else:
            ET.SubElement(body, "inertial", pos=_fmt(com), mass=_fmt((mass,)), diaginertia=_fmt(np.diag(inertia)))
        for geom in b.geoms:
            _geom_element(body, b, geom)
    return mujoco


def write_mjcf(path: Path, mujoco: ET.Element, header: str) -> None:
    """Pretty-print ``mujoco`` to ``path`` with ``header`` as the first line's comment."""
    pretty = minidom.parseString(ET.tostring(mujoco)).toprettyxml(indent="  ")
    body = pretty.split("\n", 1)[1]  # drop minidom's <?xml?> line to put the comment first
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(f"<!-- {header} -->\n{body}")
