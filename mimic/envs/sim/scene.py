"""Newton models of N characters from one MJCF: the part both backends share (public Newton API only)."""

from __future__ import annotations

import math

import numpy as np
import torch
import warp as wp

import newton

from mimic.envs.sim.backend import GroundField
from mimic.envs.sim.newton_adapter import newton_body_of_mujoco_body
from mimic.motion.joint_layout import ROOT_DOFS
from mimic.motion.skeleton import Skeleton


def character_builder(mjcf_path: str, kp, kd, torque_limit, friction: float, armature=None) -> newton.ModelBuilder:
    """One character from its MJCF (floor dropped: the scene adds its own) with PD position drives."""
    builder = newton.ModelBuilder()
    newton.solvers.SolverMuJoCo.register_custom_attributes(builder)
    builder.add_mjcf(mjcf_path, ignore_names=["floor"], parse_sites=False)
    if builder.joint_type[0] != newton.JointType.FREE:
        raise ValueError(f"{mjcf_path}: the first joint must be the free root joint")
    n_act = builder.joint_dof_count - ROOT_DOFS
    if armature is None:
        armature = torch.zeros(n_act)
    gains = [torch.as_tensor(g, dtype=torch.float64).flatten().tolist() for g in (kp, kd, torque_limit, armature)]
    for name, g in zip(("kp", "kd", "torque_limit", "armature"), gains):
        if len(g) != n_act:
            raise ValueError(f"{name} has {len(g)} entries, the character has {n_act} actuated DoFs")
    for i, (p, d, limit, arm) in enumerate(zip(*gains)):
        dof = ROOT_DOFS + i
        builder.joint_armature[dof] = arm
        builder.joint_target_ke[dof] = p
        builder.joint_target_kd[dof] = d
        builder.joint_target_mode[dof] = int(newton.JointTargetMode.POSITION)
        builder.joint_effort_limit[dof] = limit
    # Pose the root at its origin: env origins and resets place it.
    builder.joint_q[:3] = [0.0, 0.0, builder.joint_q[2]]
    for s in range(builder.shape_count):
        builder.shape_material_mu[s] = friction
    return builder


def add_ground_field(builder: newton.ModelBuilder, field: GroundField, friction: float) -> None:
    """``field`` as a static heightfield shape of the current world, with the ground plane lowered to its floor.

    Its contact gap is 0: MuJoCo collides a geom with every prism of the field within the pair's gap, keeps at most
    50 contacts per pair (mjMAXCONPAIR) whichever they are, and with Newton's default gap (0.1 m per shape) a foot
    over 5 cm cells already has more, so the touching prisms were dropped and characters sank through."""
    rows, cols = field.heights.shape
    hx, hy = 0.5 * (cols - 1) * field.cell, 0.5 * (rows - 1) * field.cell
    low, high = float(field.heights.min()), float(field.heights.max())
    surface = newton.Heightfield(data=field.heights, nrow=rows, ncol=cols, hx=hx, hy=hy, min_z=low,
                                 max_z=max(high, low + 1e-3))
    centre = (field.origin[0] + hx, field.origin[1] + hy, 0.0)
    builder.add_ground_plane(height=field.floor, cfg=newton.ModelBuilder.ShapeConfig(mu=friction))
    builder.add_shape_heightfield(xform=wp.transform(centre, wp.quat_identity()), heightfield=surface,
                                  cfg=newton.ModelBuilder.ShapeConfig(mu=friction, gap=0.0), label="terrain")


def scene(character: newton.ModelBuilder, copies: int, separate_worlds: bool, origins: np.ndarray,
          friction: float, device: str, ground: GroundField | None = None) -> newton.Model:
    """The ground (a plane at z = 0, or ``ground``'s heightfield over a plane at its floor) and ``copies`` of
    ``character`` with their roots at ``origins`` [copies, 3]."""
    builder = newton.ModelBuilder()
    newton.solvers.SolverMuJoCo.register_custom_attributes(builder)
    if ground is None:
        builder.add_ground_plane(cfg=newton.ModelBuilder.ShapeConfig(mu=friction))
    else:
        add_ground_field(builder, ground, friction)
    xforms = [wp.transform(tuple(float(x) for x in o), wp.quat_identity()) for o in origins]
    builder.replicate(character, copies, separate_worlds=separate_worlds, xforms=xforms)
    return builder.finalize(device=device)


def grid(count: int, spacing: float) -> np.ndarray:
    """[count, 3] origins on a square grid centred on the world origin (keeps float32 coordinates small)."""
    side = max(1, math.ceil(math.sqrt(count)))
    idx = np.arange(count)
    xy = np.stack([idx % side, idx // side], axis=1).astype(np.float64) - 0.5 * (side - 1)
    return np.concatenate([xy * spacing, np.zeros((count, 1))], axis=1)


def local_body_of_mj_body(solver, bodies_per_char: int) -> tuple[np.ndarray, np.ndarray]:
    """For each MuJoCo body of world 0: (character index within the world, local body index), -1 for the world."""
    newton_body = newton_body_of_mujoco_body(solver)
    char = np.where(newton_body >= 0, newton_body // bodies_per_char, -1)
    local = np.where(newton_body >= 0, newton_body % bodies_per_char, -1)
    return char, local


def check_matches_skeleton(builder: newton.ModelBuilder, skeleton: Skeleton, mjcf_path: str) -> None:
    """Newton's reading of the MJCF must be the skeleton's (MuJoCo's): same bodies and joint layout, and the same
    masses and COMs, since the simulated COM is computed from the skeleton's masses like the reference's."""
    names = [label.rsplit("/", 1)[-1] for label in builder.body_label]
    if names != list(skeleton.body_names):
        raise ValueError(f"{mjcf_path}: Newton reads the bodies {names}, MuJoCo {list(skeleton.body_names)}")
    sizes = (builder.joint_coord_count, builder.joint_dof_count)
    if sizes != (skeleton.num_coords, skeleton.num_dofs):
        raise ValueError(f"{mjcf_path}: Newton lays out {sizes} joint coordinates / DoFs, the skeleton "
                         f"{(skeleton.num_coords, skeleton.num_dofs)}")
    mass = torch.tensor(builder.body_mass, dtype=torch.float64)
    com = torch.tensor(np.array(builder.body_com), dtype=torch.float64)
    mass_off = (mass - skeleton.body_mass.double()).abs() > 1e-6 * mass.abs().clamp_min(1.0)
    com_off = ((com - skeleton.body_com.double()).abs() > 1e-6).any(-1)
    differ = torch.nonzero(mass_off | com_off).flatten().tolist()
    if differ:
        b = differ[0]
        raise ValueError(f"{mjcf_path}: Newton and MuJoCo read body '{names[b]}' differently (mass {mass[b]:.6g} vs "
                         f"{skeleton.body_mass[b]:.6g} kg, COM {com[b].tolist()} vs {skeleton.body_com[b].tolist()}); "
                         f"give every body an explicit <inertial>")
