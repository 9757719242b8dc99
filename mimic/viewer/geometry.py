"""The character's shapes for the viewer, from its MJCF: one triangle mesh per body in the body's frame, built from
the body's geoms (the primitives the MuJoCo backend of ``mimic.render`` draws), and every body's world pose for a
pose of the character and of its reference ghost (MuJoCo's forward kinematics of ``mimic.render.MujocoScene``)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mimic.render import GHOST_OFFSET, MujocoScene

COPIES = ("character", "ghost")  # the simulated character and its reference, as MujocoScene names them
_SPHERE_SUBDIVISIONS = 2  # an icosphere of 320 faces: round enough at a body's size on screen
_CAPSULE_SECTIONS = (16, 16)  # latitude and longitude sections of a capsule


@dataclass(frozen=True)
class BodyMesh:
    body: str  # the skeleton's body name
    vertices: np.ndarray  # [V, 3] float32, in the body's frame
    faces: np.ndarray  # [F, 3] int32


@dataclass(frozen=True)
class BodyPoses:
    position: np.ndarray  # [B, 3] world origins of the bodies, in skeleton order
    wxyz: np.ndarray  # [B, 4] their world orientations


def geom_mesh(mujoco, geom_type: int, size: np.ndarray, name: str):
    """A trimesh of one MuJoCo primitive in its own frame (MuJoCo's sizes: radii, half-lengths, half-extents)."""
    import trimesh

    kinds = mujoco.mjtGeom
    if geom_type == kinds.mjGEOM_SPHERE:
        return trimesh.creation.icosphere(subdivisions=_SPHERE_SUBDIVISIONS, radius=float(size[0]))
    if geom_type == kinds.mjGEOM_ELLIPSOID:
        mesh = trimesh.creation.icosphere(subdivisions=_SPHERE_SUBDIVISIONS, radius=1.0)
        mesh.vertices *= np.asarray(size[:3])
        return mesh
    if geom_type == kinds.mjGEOM_CAPSULE:  # trimesh's height is between the two hemispheres' centres, as MuJoCo's
        return trimesh.creation.capsule(height=2.0 * float(size[1]), radius=float(size[0]), count=_CAPSULE_SECTIONS)
    if geom_type == kinds.mjGEOM_CYLINDER:
        return trimesh.creation.cylinder(radius=float(size[0]), height=2.0 * float(size[1]))
    if geom_type == kinds.mjGEOM_BOX:
        box = trimesh.creation.box(extents=2.0 * np.asarray(size[:3]))
        box.unmerge_vertices()  # a vertex per face corner: smooth shading would round the box's edges off
        return box
    raise ValueError(f"geom '{name}': the viewer draws spheres, ellipsoids, capsules, cylinders and boxes, not "
                     f"{kinds(geom_type).name}")


def body_meshes(scene: MujocoScene, copy: str = "character") -> list[BodyMesh]:
    """One mesh per body of ``copy`` that has geoms (all its geoms, placed in the body's frame), skeleton order."""
    import mujoco
    import trimesh

    model = scene.model
    meshes = []
    for body, body_id in zip(scene.skeleton.body_names, scene.body_ids(copy + "/")):
        parts = []
        for g in np.flatnonzero(model.geom_bodyid == body_id):
            name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, int(g)) or f"#{g}"
            mesh = geom_mesh(mujoco, int(model.geom_type[g]), model.geom_size[g], name)
            placement = trimesh.transformations.quaternion_matrix(model.geom_quat[g])  # wxyz, as MuJoCo's
            placement[:3, 3] = model.geom_pos[g]
            parts.append(mesh.apply_transform(placement))
        if parts:
            mesh = trimesh.util.concatenate(parts)
            meshes.append(BodyMesh(body, np.asarray(mesh.vertices, np.float32), np.asarray(mesh.faces, np.int32)))
    return meshes


class CharacterPoser:
    """World poses of the character's and its ghost's bodies for their joint coordinates; the ghost is shifted
    ``ghost_offset`` metres, as in the videos, so that the two stay readable side by side."""

    def __init__(self, mjcf_path: str | Path, ghost_offset: tuple[float, float, float] = GHOST_OFFSET):
        self.scene = MujocoScene(mjcf_path, ghost=True)
        self.body_names = tuple(self.scene.skeleton.body_names)
        self.ghost_offset = np.asarray(ghost_offset, dtype=np.float64)

    def meshes(self) -> dict[str, list[BodyMesh]]:
        return {copy: body_meshes(self.scene, copy) for copy in COPIES}

    def pose(self, joint_q: np.ndarray, ghost_joint_q: np.ndarray) -> dict[str, BodyPoses]:
        """Body poses of both copies for one frame of joint coordinates each ([num_coords], xyzw quaternions)."""
        ghost = np.array(ghost_joint_q, dtype=np.float64)
        ghost[:3] += self.ghost_offset
        self.scene.set_pose(np.asarray(joint_q, dtype=np.float64), ghost)
        return {copy: BodyPoses(self.scene.body_xpos(copy + "/"), self.scene.body_xquat(copy + "/"))
                for copy in COPIES}
