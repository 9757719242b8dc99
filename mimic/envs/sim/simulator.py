"""N copies of one MJCF character under PD control, on the backend the device calls for."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
import torch

from mimic.config import SIM_BACKENDS, SIM_LAYOUTS
from mimic.envs.sim.backend import GroundField, SimBackend
from mimic.envs.sim.ball import Ball, CopyLayout, add_ball
from mimic.envs.sim.mujoco_cpu import MujocoCpuBackend
from mimic.envs.sim.mujoco_warp import MujocoWarpBackend
from mimic.envs.sim.native_log import init_warp
from mimic.envs.sim.scene import character_builder, check_matches_skeleton
from mimic.motion.state import CharacterState

if TYPE_CHECKING:
    from mimic.config import EnvCfg
    from mimic.envs.character import Character


class Simulator:
    """N copies of one MJCF character under PD control, stepped in lock-step, state in and out as torch.

    Built from the character and the env's config whole, not from a list of their fields, so that every setting
    has one default, the schema's. ``env.layout`` picks the backend: ``"one_world"`` (:class:`MujocoCpuBackend`,
    device cpu), ``"worlds"`` (:class:`MujocoWarpBackend`), ``"auto"`` the first on CPU, the second on CUDA;
    :attr:`backend` holds it. Tensors returned by :meth:`get_state` and :meth:`ground_contacts` may be views of
    simulator memory: they hold until the next :meth:`step` or :meth:`reset_envs`; ``clone()`` them to keep them
    longer.

    The character's ``structure`` (its :class:`~mimic.motion.skeleton.Skeleton`, as the reference uses it) gives
    the simulator its sizes, and the state's COM is computed from its masses and COMs, so that simulated and
    reference COM of one pose agree; Newton's reading of the MJCF is checked against it at construction.

    ``ball``: every env also gets a ball (:mod:`mimic.envs.sim.ball`) that collides with the ground only (or, with
    ``hits_character``, also with its env's character, in the worlds layout); the ``ball_*`` methods read and
    write it. Without one they raise.
    """

    def __init__(self, character: Character, cfg: EnvCfg, *, contact_bodies: Sequence[int] | None = None,
                 ground: GroundField | None = None, env_origins: np.ndarray | None = None, ball: Ball | None = None,
                 env_spacing: float = 3.0, friction: float = 0.9, graph: bool = True):
        """``cfg.num_envs`` copies of ``character`` (its MJCF, PD gains, torque limits, armature and skeleton),
        simulated as ``cfg`` says: device, layout, ``cfg.substeps`` physics steps per policy step of
        ``1 / cfg.policy_hz``, shards and threads (one_world), solver caps, constraint and contact rows (worlds).

        ``contact_bodies``: the bodies :meth:`ground_contacts` reports (None: all); ``ground``: a heightfield to
        stand on instead of the plane at z = 0; ``env_origins`` [num_envs, 3]: where each env's origin lies in its
        world (positions cross this class env-local either way; default: a grid ``env_spacing`` apart in the
        one-world layout, the world origin in the worlds layout); ``ball``: see the class docstring; ``graph``:
        capture the worlds layout's substep loop in a CUDA graph."""
        init_warp()
        num_envs, substeps, sim_dt = cfg.num_envs, cfg.substeps, 1.0 / (cfg.policy_hz * cfg.substeps)
        mjcf_path, skeleton = str(character.mjcf_path), character.structure
        self.device = torch.device(cfg.device)
        layout = cfg.layout
        if layout == "auto":
            layout = "worlds" if self.device.type == "cuda" else "one_world"
        if layout not in SIM_BACKENDS:
            raise ValueError(f"layout must be {', '.join(map(repr, SIM_LAYOUTS[:-1]))} or {SIM_LAYOUTS[-1]!r}, "
                             f"got {layout!r}")
        if layout == "one_world" and self.device.type != "cpu":
            raise ValueError("layout 'one_world' runs MuJoCo C and needs device='cpu'")
        self.layout, self.num_envs, self.sim_dt, self.substeps = layout, num_envs, sim_dt, substeps
        builder = character_builder(mjcf_path, character.kp, character.kd, character.torque_limit, friction,
                                    character.armature)
        check_matches_skeleton(builder, skeleton, mjcf_path)
        self.ball = ball
        if ball is not None and ball.hits_character and layout != "worlds":
            raise ValueError("a ball that hits its character needs layout 'worlds': in one MuJoCo world of many "
                             "envs it would hit the other envs' characters too")
        if ball is not None:
            add_ball(builder, ball, friction)
        self.skeleton = skeleton.to(self.device)  # masses and COMs of the simulated COM: the reference's own
        self.num_bodies = skeleton.num_bodies
        self.num_coords = skeleton.num_coords
        self.num_dofs = skeleton.num_dofs
        self.body_names = list(skeleton.body_names)
        self._contact_mask = None
        if contact_bodies is not None:
            self._contact_mask = torch.zeros(self.num_bodies, dtype=torch.bool, device=self.device)
            self._contact_mask[list(contact_bodies)] = True
        # MuJoCo's constraint solver: at most `iterations` Newton steps, `ls_iterations` line-search steps each
        # (None: Newton's defaults, 100 / 50). MuJoCo C stops early at its tolerance; MuJoCo-Warp's batched solver
        # runs until every world has converged or the cap, so on the GPU the cap is a speed knob.
        solver_options = {k: v for k, v in (("iterations", cfg.solver_iterations),
                                            ("ls_iterations", cfg.solver_ls_iterations)) if v is not None}
        copy_layout = CopyLayout(self.num_coords, self.num_dofs, self.num_bodies, ball is not None)
        common = dict(layout=copy_layout, substeps=substeps, dt=sim_dt, friction=friction,
                      solver_options=solver_options, ground=ground,
                      origins=None if env_origins is None else np.asarray(env_origins, dtype=np.float64))
        if env_origins is not None and common["origins"].shape != (num_envs, 3):
            raise ValueError(f"env_origins has shape {common['origins'].shape}, expected ({num_envs}, 3)")
        self.backend: SimBackend
        if layout == "one_world":
            self.backend = MujocoCpuBackend(builder, num_envs, shard_size=cfg.shard_size, spacing=env_spacing,
                                            threads=cfg.sim_threads, **common)
        else:
            self.backend = MujocoWarpBackend(builder, num_envs, device=str(self.device), graph=graph,
                                             njmax=cfg.njmax, nconmax=cfg.nconmax, **common)
        # Read once: the model's gravity never changes, and on CUDA each read is a device-to-host copy.
        self._gravity = torch.as_tensor(self.backend.gravity(), dtype=torch.float32, device=self.device)

    # ---------------------------------------------------------------- control and stepping
    def set_targets(self, joint_target_q: torch.Tensor) -> None:
        """PD position targets [N, num_coords - 7] in joint_q layout without the root (ball: xyzw quaternion,
        hinge: angle)."""
        self.backend.set_targets(joint_target_q)

    def set_body_forces(self, wrench: torch.Tensor) -> None:
        """External wrenches [N, num_bodies, 6]: force (N) and torque (N m) in the world frame about each body's
        COM, acting over every substep from the next :meth:`step` on until set again (zeros: none, the default);
        :meth:`reset_envs` clears those of the envs it resets."""
        self.backend.set_body_forces(wrench)

    def step(self) -> None:
        """``substeps`` physics steps of ``sim_dt`` with the current targets (and external wrenches)."""
        self.backend.step()

    # ---------------------------------------------------------------- state io
    def get_state(self) -> CharacterState:
        """The physics state with env-local positions (env origin subtracted)."""
        joint_q, joint_qd, body_pos, body_rot, body_qd = self.backend.read_state()
        return CharacterState(
            root_pos=body_pos[:, 0], root_rot=body_rot[:, 0],
            root_lin_vel=body_qd[:, 0, :3], root_ang_vel=body_qd[:, 0, 3:],
            joint_q=joint_q, joint_qd=joint_qd,
            body_pos=body_pos, body_rot=body_rot, body_lin_vel=body_qd[..., :3], body_ang_vel=body_qd[..., 3:],
            com_pos=self.skeleton.center_of_mass(body_pos, body_rot),
            com_vel=self.skeleton.center_of_mass_velocity(body_qd[..., :3]),
        )

    def reset_envs(self, env_ids: torch.Tensor, joint_q: torch.Tensor, joint_qd: torch.Tensor) -> None:
        """Set envs ``env_ids`` [k] to ``joint_q`` [k, num_coords] (env-local root) and ``joint_qd`` [k, num_dofs];
        :meth:`get_state` reflects them at once, their solver warm-start is cleared, other envs are untouched."""
        self.backend.write_state(env_ids, joint_q, joint_qd)

    def ground_contacts(self) -> torch.Tensor:
        """[N, B] bool: the body touched the ground in the last substep of the last :meth:`step`."""
        contact = self.backend.ground_contacts()
        return contact if self._contact_mask is None else contact & self._contact_mask

    # ---------------------------------------------------------------- the ball
    def _need_ball(self) -> None:
        if self.ball is None:
            raise ValueError("this simulator has no ball (build it with ball=Ball(radius, mass))")

    @property
    def gravity(self) -> torch.Tensor:
        """[3] m/s^2, the simulation's gravity."""
        return self._gravity

    def ball_state(self) -> tuple[torch.Tensor, torch.Tensor]:
        """([N, 3] env-local position of every env's ball centre, [N, 3] its velocity), valid until the next
        :meth:`step`, :meth:`reset_envs` or :meth:`write_ball`."""
        self._need_ball()
        return self.backend.read_ball()

    def write_ball(self, mask: torch.Tensor, pos: torch.Tensor, vel: torch.Tensor) -> None:
        """Set the balls of the envs where ``mask`` [N] is true to ``pos`` [N, 3] (env-local) and ``vel`` [N, 3],
        not spinning; other envs' balls and every character are left as they are."""
        self._need_ball()
        self.backend.write_ball(mask, pos, vel)

    def ball_ground_contacts(self) -> torch.Tensor:
        """[N] bool: the ball touched the ground in the last substep of the last :meth:`step`."""
        self._need_ball()
        return self.backend.ball_ground_contacts()
