"""The character's MJCF, a translucent ghost copy of it and a gridded floor (or a terrain) as one MuJoCo model,
posed from our joint coordinates. No OpenGL: the MuJoCo painter draws it, the browser viewer reads body poses off
it, and it can be probed with rays.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mimic.motion.skeleton import BALL, FREE, HINGE, Skeleton
from mimic.render.style import CHARACTER_RGBA, GHOST_RGBA


class MujocoScene:
    """The character MJCF (and a translucent ghost copy) on a floor, as one MuJoCo model; no OpenGL involved.

    Both copies are attached to one ``MjSpec`` under the prefixes ``character/`` and ``ghost/``; collisions are
    switched off because the scene is only ever posed (``mj_forward``), never simulated.
    """

    def __init__(self, mjcf_path: str | Path, ghost: bool = False, width: int = 640, height: int = 480,
                 ground=None):
        """``ground``: a terrain heightfield to draw (``mimic.envs.sim.backend.GroundField``: heights [rows, cols],
        cell, origin of vertex (0, 0), floor), the floor plane lowered to its ``floor``; None: the plane at 0."""
        import mujoco

        self.skeleton = Skeleton.from_mjcf(mjcf_path)
        spec = mujoco.MjSpec()
        spec.visual.global_.offwidth = width
        spec.visual.global_.offheight = height
        spec.visual.quality.shadowsize = 2048
        spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
        spec.visual.headlight.diffuse = [0.45, 0.45, 0.45]
        spec.add_texture(
            name="sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX, builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
            rgb1=[0.62, 0.74, 0.86], rgb2=[0.95, 0.96, 0.98], width=256, height=1536,
        )
        spec.add_texture(
            name="grid", type=mujoco.mjtTexture.mjTEXTURE_2D, builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
            rgb1=[0.6, 0.63, 0.66], rgb2=[0.52, 0.55, 0.58], mark=mujoco.mjtMark.mjMARK_EDGE,
            markrgb=[0.4, 0.42, 0.45], width=512, height=512,
        )
        textures = [""] * int(mujoco.mjtTextureRole.mjNTEXROLE)
        textures[int(mujoco.mjtTextureRole.mjTEXROLE_RGB)] = "grid"
        # texuniform with texrepeat 1 makes each checker square 1 m: a ruler for the character's travel.
        spec.add_material(name="grid", textures=textures, texuniform=True, texrepeat=[1.0, 1.0])
        spec.worldbody.add_geom(
            name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[200.0, 200.0, 0.1], material="grid",
            # Under a terrain: 1 cm below its floor, so that the two never fight over the same pixels.
            contype=0, conaffinity=0, pos=[0.0, 0.0, 0.0 if ground is None else float(ground.floor) - 0.01],
        )
        if ground is not None:
            self._add_ground(mujoco, spec, ground)

        character = self._copy(mujoco, mjcf_path, CHARACTER_RGBA)
        # A light that rides above the character keeps its shadow in the shadow map however far it walks.
        character.worldbody.first_body().add_light(
            name="key", type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL, mode=mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM,
            pos=[1.5, -1.5, 4.0],
            dir=[-0.35, 0.35, -1.0], castshadow=True, diffuse=[0.55, 0.55, 0.55],
        )
        spec.attach(character, prefix="character/", frame=spec.worldbody.add_frame())
        self.has_ghost = ghost
        if ghost:
            spec.attach(self._copy(mujoco, mjcf_path, GHOST_RGBA), prefix="ghost/", frame=spec.worldbody.add_frame())
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        self._mujoco = mujoco
        self._src, self._dst = self._qpos_map("character/")
        if ghost:
            self._ghost_src, self._ghost_dst = self._qpos_map("ghost/")

    @staticmethod
    def _add_ground(mujoco, spec, ground) -> None:
        """The heightfield as MuJoCo's: elevations ``low + data * (high - low)`` on vertices ``cell`` apart."""
        heights = np.asarray(ground.heights, dtype=np.float64)
        rows, cols = heights.shape
        low, high = float(heights.min()), float(heights.max())
        span = max(high - low, 1e-3)
        hx, hy = 0.5 * (cols - 1) * ground.cell, 0.5 * (rows - 1) * ground.cell
        spec.add_hfield(name="terrain", nrow=rows, ncol=cols, size=[hx, hy, span, 0.05],
                        userdata=((heights - low) / span).astype(np.float32).flatten().tolist())
        spec.worldbody.add_geom(
            name="terrain", type=mujoco.mjtGeom.mjGEOM_HFIELD, hfieldname="terrain", material="grid",
            pos=[ground.origin[0] + hx, ground.origin[1] + hy, low], contype=0, conaffinity=0,
        )

    @staticmethod
    def _copy(mujoco, mjcf_path, rgba):
        """The character's MjSpec (``mujoco``: the module, imported late), every geom coloured ``rgba``."""
        spec = mujoco.MjSpec.from_file(str(mjcf_path))
        for geom in spec.geoms:
            geom.rgba = list(rgba)
            geom.material = ""  # a material colour would override the rgba that tells the copies apart
            geom.contype = 0
            geom.conaffinity = 0
        return spec

    def _qpos_map(self, prefix: str) -> tuple[np.ndarray, np.ndarray]:
        """Index arrays with ``qpos[dst] = joint_q[src]`` for one copy: same coordinates, but MuJoCo's
        quaternions are wxyz where ours are xyzw."""
        mujoco, sk = self._mujoco, self.skeleton
        src, dst = [], []
        for b, (name, jtype) in enumerate(zip(sk.body_names, sk.joint_types)):
            if jtype not in (FREE, BALL, HINGE):
                continue
            body = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, prefix + name)
            adr = int(self.model.jnt_qposadr[self.model.body_jntadr[body]])
            s = sk.coord_start[b]
            if jtype == FREE:
                src += [s, s + 1, s + 2]
                dst += [adr, adr + 1, adr + 2]
                s, adr = s + 3, adr + 3
            if jtype in (FREE, BALL):
                src += [s + 3, s, s + 1, s + 2]  # w, x, y, z
                dst += [adr, adr + 1, adr + 2, adr + 3]
            else:
                src.append(s)
                dst.append(adr)
        return np.array(src), np.array(dst)

    def set_pose(self, joint_q: np.ndarray, ghost_joint_q: np.ndarray | None = None) -> None:
        """Pose the copies from one frame of joint coordinates each ([num_coords], xyzw) and run mj_forward."""
        self.data.qpos[self._dst] = joint_q[self._src]
        if self.has_ghost:
            if ghost_joint_q is None:
                raise ValueError("this scene has a ghost: pass ghost_joint_q")
            self.data.qpos[self._ghost_dst] = ghost_joint_q[self._ghost_src]
        self._mujoco.mj_forward(self.model, self.data)

    def body_ids(self, prefix: str = "character/") -> list[int]:
        """MuJoCo body ids of one copy's bodies, in skeleton order."""
        return [self._mujoco.mj_name2id(self.model, self._mujoco.mjtObj.mjOBJ_BODY, prefix + n)
                for n in self.skeleton.body_names]

    def body_xpos(self, prefix: str = "character/") -> np.ndarray:
        """[B, 3] world origins of one copy's bodies, in skeleton order."""
        return self.data.xpos[self.body_ids(prefix)].copy()

    def body_xquat(self, prefix: str = "character/") -> np.ndarray:
        """[B, 4] world orientations of one copy's bodies, in skeleton order, as MuJoCo's wxyz quaternions."""
        return self.data.xquat[self.body_ids(prefix)].copy()
