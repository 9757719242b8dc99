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

from __future__ import annotations

import argparse
from dataclasses import dataclass, field
from pathlib import Path

from mimic import ASSETS_DIR
from mimic.authoring.mjcf_builder import (
    Body,
    bone,
    box,
    build_mjcf,
    capsule,
    capsule_between,
    standing_root_height,
    static_joint_torques,
    subtree_pitch_inertias,
    write_mjcf,
)
from mimic.cli import run_program

DEFAULT_OUT_DIR = ASSETS_DIR / "characters"
PITCH = (0.0, -1.0, 0.0)  # the humanoid's hinge axis: a positive angle swings the child forward (+x)
# rad: the PD error at which kp produces the static torque. At 0.1 rad the T-Rex's horizontal neck and tail
# chains sag by 0.1 rad per joint, which moves its centre of mass over its toes and tips it over (measured).
GAIN_ERROR = 0.05
TORQUE_FACTOR = 3.0  # torque limit = this x the static torque
KD_RATIO = 0.1  # kd = kp x this [s]
# Cap on sqrt(kp / I) [rad/s], I the subtree's pitch inertia about the joint: the humanoid's ankle (kp 400 on a
# 0.0054 kg m^2 foot, 272 rad/s) stands still at 240 Hz, while an Atlas ankle at 560 rad/s rocks the robot on
# its soles in a growing 5 Hz oscillation (measured; stable again at 480 Hz).
MAX_JOINT_RATE = 280.0


@dataclass(frozen=True)
class Creature:
    name: str
    description: str
    bodies: list[Body]
    feet: list[str]  # bodies whose sole boxes stand on the ground
    ball_limits: dict[str, tuple[float, float]] = field(default_factory=dict)  # action-scaling limits [rad]
    gain_scale: float = 1.0  # kp and kd = this x the rule's; torque limits stay the rule's


def mirror(v, side: float):
    """A position of the left (side +1) or right (side -1) copy of a limb authored on the left."""
    x, y, z = v
    return (x, side * y, z)


def mirror_axis(axis, side: float):
    """A rotation axis is a pseudovector: mirroring y -> -y flips its x and z, so the same angle moves both sides
    symmetrically."""
    x, y, z = axis
    return axis if side > 0 else (-x, y, -z)


def sides():
    return (("right", -1.0), ("left", 1.0))


# ----------------------------------------------------------------------------------------------- Atlas


def atlas() -> Creature:
    """A heavy, boxy humanoid robot with the humanoid's joint names and rest pose (arms down, legs straight),
    so humanoid clips retarget joint by joint (it has no neck)."""
    bodies = [
        Body("root", None, "free", (0, 0, 0), (box((0.20, 0.30, 0.14), 19.8, (0, 0, 0.02)),)),
        Body("chest", "root", "ball", (0, 0, 0.12), (
            box((0.30, 0.44, 0.42), 55.0, (0, 0, 0.27), name="torso"),
            box((0.20, 0.18, 0.20), 6.0, (0.03, 0, 0.62), name="head"),
            box((0.16, 0.34, 0.36), 14.0, (-0.23, 0, 0.28), name="backpack"),
        )),
    ]
    for side, s in sides():
        bodies += [
            Body(f"{side}_shoulder", "chest", "ball", mirror((0, 0.30, 0.40), s),
                 (capsule(0.06, 0.20, 7.0, (0, 0, -0.16)),)),
            Body(f"{side}_elbow", f"{side}_shoulder", "hinge", (0, 0, -0.32),
                 (capsule(0.055, 0.17, 4.5, (0, 0, -0.14)),), hinge_axis=PITCH, joint_range=(0.0, 2.36)),
            Body(f"{side}_wrist", f"{side}_elbow", "fixed", (0, 0, -0.30),
                 (box((0.08, 0.10, 0.14), 2.5, (0, 0, -0.05)),)),
        ]
    for side, s in sides():
        bodies += [
            Body(f"{side}_hip", "root", "ball", mirror((0, 0.11, -0.05), s),
                 (capsule(0.08, 0.26, 13.5, (0, 0, -0.21)),)),
            Body(f"{side}_knee", f"{side}_hip", "hinge", (0, 0, -0.42),
                 (capsule(0.065, 0.29, 7.5, (0, 0, -0.21)),), hinge_axis=PITCH, joint_range=(-2.36, 0.0)),
            Body(f"{side}_ankle", f"{side}_knee", "ball", (0, 0, -0.42),
                 (box((0.26, 0.14, 0.08), 2.5, (0.04, 0, -0.05)),)),
        ]
    # Atlas-like ranges: back +-0.66, shoulders +-1.57, hips +-1.6, ankles +-0.8.
    limits = {"chest": (-0.66, 0.66), "right_shoulder": (-1.57, 1.57), "left_shoulder": (-1.57, 1.57),
              "right_hip": (-1.6, 1.6), "left_hip": (-1.6, 1.6), "right_ankle": (-0.8, 0.8),
              "left_ankle": (-0.8, 0.8)}
    # Half the rule's stiffness (as stiff per kg as the humanoid's hips and knees), the same strength. Humanoid-walk
    # Atlas with the heading task on the CPU, per sample (benchmarks/CPU.md): training episode length / reward per
    # step after 205k samples at gain_scale 1 / 0.5 / 0.35 / 0.25: 33.7 / 0.581, 46.8 / 0.639, 47.9 / 0.641,
    # 48.2 / 0.594. The stiff PD makes the heavy robot fall sooner under the policy's corrections.
    return Creature("atlas", "Atlas-like humanoid robot", bodies, ["right_ankle", "left_ankle"], limits,
                    gain_scale=0.5)


# ----------------------------------------------------------------------------------------------- T-Rex


def _chain(prefix: str, parent: str, start, segments, joint_limit: float, limits: dict) -> list[Body]:
    """Ball-jointed capsule chain: segment k of ``(vector to the next joint, radius, mass)`` starts where the
    previous one ends; the first joint sits at ``start`` in ``parent``'s frame."""
    bodies, pos = [], start
    for k, (vec, r, mass) in enumerate(segments):
        name = f"{prefix}{k}"
        bodies.append(Body(name, parent, "ball", pos, (bone((0, 0, 0), vec, r, mass),)))
        limits[name] = (-joint_limit, joint_limit)
        parent, pos = name, vec
    return bodies


def trex() -> Creature:
    """A biped with a heavy head on a two-segment neck, a five-segment tail as counterweight, small arms and
    zig-zag legs (thigh forward, shin back) ending in long foot boxes."""
    limits: dict[str, tuple[float, float]] = {"chest": (-0.5, 0.5), "head": (-0.8, 0.8)}
    bodies = [
        Body("root", None, "free", (0, 0, 0), (capsule_between((0.12, 0, 0), (-0.12, 0, 0), 0.11, 10.0),)),
        Body("chest", "root", "ball", (0.22, 0, 0.03), (capsule_between((0.02, 0, 0), (0.30, 0, 0.02), 0.13, 10.7),)),
    ]
    bodies += _chain("neck", "chest", (0.38, 0, 0.08),
                     [((0.08, 0, 0.20), 0.065, 1.6), ((0.08, 0, 0.19), 0.055, 1.4)], 0.6, limits)
    bodies.append(Body("head", "neck1", "ball", (0.08, 0, 0.19), (box((0.40, 0.20, 0.22), 5.5, (0.15, 0, 0.05)),)))
    for side, s in sides():
        bodies += [
            Body(f"{side}_shoulder", "chest", "ball", mirror((0.30, 0.12, -0.10), s),
                 (bone((0, 0, 0), (0.05, 0, -0.10), 0.03, 0.3),)),
            Body(f"{side}_elbow", f"{side}_shoulder", "hinge", (0.05, 0, -0.10),
                 (bone((0, 0, 0), (0.08, 0, -0.02), 0.025, 0.2),), hinge_axis=PITCH,
                 joint_range=(-0.5, 1.8)),
        ]
        limits[f"{side}_shoulder"] = (-1.2, 1.2)
    bodies += _chain("tail", "root", (-0.18, 0, 0.02),
                     [((-0.24, 0, 0.02), 0.09, 4.0), ((-0.24, 0, 0.02), 0.075, 2.8), ((-0.24, 0, 0.02), 0.06, 1.8),
                      ((-0.24, 0, 0.02), 0.045, 1.0), ((-0.26, 0, 0.02), 0.03, 0.5)], 0.5, limits)
    for side, s in sides():
        bodies += [
            Body(f"{side}_hip", "root", "ball", mirror((0.12, 0.14, -0.05), s),
                 (bone((0, 0, 0), (0.10, 0, -0.45), 0.075, 4.0),)),
            Body(f"{side}_knee", f"{side}_hip", "hinge", (0.10, 0, -0.45),
                 (bone((0, 0, 0), (-0.12, 0, -0.44), 0.055, 2.2),), hinge_axis=PITCH,
                 joint_range=(-1.2, 0.8)),
            Body(f"{side}_ankle", f"{side}_knee", "ball", (-0.12, 0, -0.44),
                 (box((0.40, 0.16, 0.06), 0.9, (0.06, 0, -0.03)),)),
        ]
        limits[f"{side}_hip"] = (-1.5, 1.5)
        limits[f"{side}_ankle"] = (-1.0, 1.0)
    return Creature("trex", "T-Rex-like biped", bodies, ["right_ankle", "left_ankle"], limits)


# ----------------------------------------------------------------------------------------------- Dragon


def dragon() -> Creature:
    """A quadruped with a three-segment neck, a six-segment tail and two four-segment wings spread sideways
    (thin membrane boxes: shoulder ball, then elbow and wrist folding about the vertical, tip flexing down)."""
    limits: dict[str, tuple[float, float]] = {"chest": (-0.5, 0.5), "head": (-0.8, 0.8)}
    bodies = [
        Body("root", None, "free", (0, 0, 0), (capsule_between((0.15, 0, 0), (-0.15, 0, 0), 0.14, 11.0),)),
        Body("chest", "root", "ball", (0.40, 0, 0.02), (capsule_between((0, 0, 0), (0.30, 0, 0.03), 0.16, 12.5),)),
    ]
    bodies += _chain("neck", "chest", (0.36, 0, 0.08),
                     [((0.08, 0, 0.26), 0.08, 2.0), ((0.07, 0, 0.25), 0.07, 1.6), ((0.06, 0, 0.23), 0.06, 1.3)],
                     0.6, limits)
    bodies.append(Body("head", "neck2", "ball", (0.06, 0, 0.23), (box((0.36, 0.18, 0.16), 4.0, (0.15, 0, 0.02)),)))
    for side, s in sides():  # front legs
        bodies += [
            Body(f"{side}_shoulder", "chest", "ball", mirror((0.20, 0.17, -0.12), s),
                 (bone((0, 0, 0), (0.02, 0, -0.38), 0.065, 2.5),)),
            Body(f"{side}_elbow", f"{side}_shoulder", "hinge", (0.02, 0, -0.38),
                 (bone((0, 0, 0), (-0.02, 0, -0.36), 0.05, 1.5),), hinge_axis=PITCH,
                 joint_range=(-1.5, 1.0)),
            Body(f"{side}_wrist", f"{side}_elbow", "ball", (-0.02, 0, -0.36),
                 (box((0.20, 0.12, 0.05), 0.6, (0.05, 0, -0.025)),)),
        ]
        limits[f"{side}_shoulder"] = (-1.5, 1.5)
        limits[f"{side}_wrist"] = (-1.0, 1.0)
    for side, s in sides():  # wings, spread along +-y
        w = f"{side}_wing"
        bodies += [
            Body(f"{w}_shoulder", "chest", "ball", mirror((0.05, 0.16, 0.16), s),
                 (box((0.30, 0.42, 0.03), 1.2, mirror((-0.08, 0.21, 0), s)),)),
            Body(f"{w}_elbow", f"{w}_shoulder", "hinge", mirror((0, 0.42, 0), s),
                 (box((0.36, 0.40, 0.025), 0.9, mirror((-0.10, 0.20, 0), s)),),
                 hinge_axis=mirror_axis((0, 0, 1), s), joint_range=(-1.5, 1.5)),
            Body(f"{w}_wrist", f"{w}_elbow", "hinge", mirror((0, 0.40, 0), s),
                 (box((0.32, 0.36, 0.02), 0.6, mirror((-0.10, 0.18, 0), s)),),
                 hinge_axis=mirror_axis((0, 0, 1), s), joint_range=(-1.5, 1.5)),
            Body(f"{w}_tip", f"{w}_wrist", "hinge", mirror((0, 0.36, 0), s),
                 (box((0.22, 0.30, 0.015), 0.3, mirror((-0.08, 0.15, 0), s)),),
                 hinge_axis=mirror_axis((1, 0, 0), s), joint_range=(-1.0, 1.0)),
        ]
        limits[f"{w}_shoulder"] = (-1.57, 1.57)
    bodies += _chain("tail", "root", (-0.20, 0, 0.02),
                     [((-0.24, 0, 0.02), 0.11, 4.0), ((-0.24, 0, 0.02), 0.09, 3.0), ((-0.24, 0, 0.01), 0.075, 2.2),
                      ((-0.24, 0, 0.01), 0.06, 1.5), ((-0.24, 0, 0.0), 0.045, 1.0), ((-0.26, 0, 0.0), 0.03, 0.6)],
                     0.5, limits)
    for side, s in sides():  # hind legs
        bodies += [
            Body(f"{side}_hip", "root", "ball", mirror((-0.02, 0.17, -0.06), s),
                 (bone((0, 0, 0), (0.08, 0, -0.40), 0.075, 3.5),)),
            Body(f"{side}_knee", f"{side}_hip", "hinge", (0.08, 0, -0.40),
                 (bone((0, 0, 0), (-0.08, 0, -0.38), 0.06, 2.0),), hinge_axis=PITCH,
                 joint_range=(-1.2, 1.2)),
            Body(f"{side}_ankle", f"{side}_knee", "ball", (-0.08, 0, -0.38),
                 (box((0.22, 0.13, 0.05), 0.8, (0.06, 0, -0.025)),)),
        ]
        limits[f"{side}_hip"] = (-1.5, 1.5)
        limits[f"{side}_ankle"] = (-1.0, 1.0)
    feet = ["right_wrist", "left_wrist", "right_ankle", "left_ankle"]
    return Creature("dragon", "Dragon-like winged quadruped", bodies, feet, limits)


CREATURES = {"atlas": atlas, "trex": trex, "dragon": dragon}


# ----------------------------------------------------------------------------------------------- output


def pd_gains(creature: Creature) -> dict[str, dict[str, float]]:
    """kp, kd, torque limit and action-scaling limits per actuated joint (see the module docstring)."""

    def round3(x: float) -> float:
        return float(f"{x:.3g}")

    out = {}
    inertias = subtree_pitch_inertias(creature.bodies)
    for name, tau in static_joint_torques(creature.bodies, creature.feet).items():
        body = next(b for b in creature.bodies if b.name == name)
        kp = min(tau / GAIN_ERROR, inertias[name] * MAX_JOINT_RATE**2)
        # A capped joint's limit follows its kp: 3 tau on a light foot would let random targets spin it up by
        # ~400 rad/s per substep (measured: Atlas diverged under random actions).
        limit = TORQUE_FACTOR * kp * GAIN_ERROR
        kp *= creature.gain_scale
        out[name] = {"kp": round3(kp), "kd": round3(kp * KD_RATIO), "torque_limit": round3(limit),
                     "limits": list(body.joint_range if body.joint == "hinge" else creature.ball_limits[name])}
    return out


def gains_yaml(creature: Creature) -> str:
    width = max(len(n) for n in pd_gains(creature)) + 1
    lines = ["joints:"]
    for name, g in pd_gains(creature).items():
        lo, hi = g["limits"]
        lines.append(f"  {name + ':':<{width}} {{kp: {g['kp']:g}, kd: {g['kd']:g}, "
                     f"torque_limit: {g['torque_limit']:g}, limits: [{lo:g}, {hi:g}]}}")
    return "\n".join(lines)


def write(creature: Creature, out_dir: Path) -> Path:
    root_pos = (0.0, 0.0, standing_root_height(creature.bodies))
    header = (f"{creature.description} ({creature.name}) for DeepMimic's Table 1, z-up. Generated by "
              f"scripts/make_creature_mjcf.py from the tables of mimic/commands/make_creature_mjcf.py; edit those, not "
              "this file.")
    path = out_dir / f"{creature.name}.xml"
    write_mjcf(path, build_mjcf(creature.name, creature.bodies, root_pos), header)
    mass = sum(b.mass for b in creature.bodies)
    print(f"wrote {path} ({len(creature.bodies)} bodies, {mass:g} kg, root at {root_pos[2]:.4g} m)")
    return path


def _run(argv: list[str]) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", metavar="NAME", help=f"characters to write, of {list(CREATURES)} "
                        "(default: all)")
    parser.add_argument("--out-dir", type=Path, default=DEFAULT_OUT_DIR)
    parser.add_argument("--gains", action="store_true", help="print each character's YAML joints: block too")
    args = parser.parse_args(argv)
    unknown = sorted(set(args.names) - set(CREATURES))
    if unknown:
        parser.error(f"unknown characters {unknown}; known: {list(CREATURES)}")
    for name in args.names or list(CREATURES):
        creature = CREATURES[name]()
        write(creature, args.out_dir)
        if args.gains:
            print(gains_yaml(creature))


def main(argv: list[str] | None = None) -> int:
    return run_program(_run, argv)
