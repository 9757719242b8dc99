"""GPU backend (also runs on CPU): MuJoCo-Warp over ``replicate``d separate worlds, one character each.

The substep loop is captured once in a Warp graph (a CUDA graph on GPU; Warp also replays graphs on CPU).
Partial resets write into the captured arrays in place, so the graph stays valid.
"""

from __future__ import annotations

import numpy as np
import torch
import warp as wp

import newton

from mimic.envs.sim import newton_adapter as nwa
from mimic.envs.sim.backend import BackendState, GroundField
from mimic.envs.sim.ball import CopyLayout, ball_coordinates, copy_views
from mimic.envs.sim.scene import local_body_of_mj_body, scene
from mimic.motion.joint_layout import ROOT_COORDS


@wp.kernel
def _ground_contact_kernel(
    nacon: wp.array(dtype=int),
    geom: wp.array(dtype=wp.vec2i),
    worldid: wp.array(dtype=int),
    dist: wp.array(dtype=float),
    includemargin: wp.array(dtype=float),
    geom_body: wp.array(dtype=int),
    flags: wp.array2d(dtype=wp.bool),
):
    c = wp.tid()
    if c >= nacon[0] or dist[c] >= includemargin[c]:  # same rule as the CPU backend
        return
    g = geom[c]
    b0 = geom_body[g[0]]
    b1 = geom_body[g[1]]
    if b0 < 0 and b1 >= 0:
        flags[worldid[c], b1] = True
    elif b1 < 0 and b0 >= 0:
        flags[worldid[c], b0] = True


class MujocoWarpBackend:
    """N separate MuJoCo-Warp worlds, one character (and its ball) each, the substep loop captured in a Warp
    graph."""

    def __init__(self, character: newton.ModelBuilder, count: int, *, layout: CopyLayout, substeps: int, dt: float,
                 device: str, graph: bool, njmax: int, nconmax: int, friction: float, solver_options: dict,
                 ground: GroundField | None = None, origins: np.ndarray | None = None):
        """``origins`` [count, 3]: where each world's character (and ball) lives (default: the world origin);
        ``ground``: a heightfield all worlds share instead of the plane."""
        coords, dofs, bodies = layout.coords, layout.dofs, layout.bodies
        self.count, self.coords, self.dofs, self.bodies = count, coords, dofs, bodies
        copy_b = layout.copy_bodies
        self.substeps, self.dt = substeps, dt
        self.model = scene(character, count, True, np.zeros((count, 3)) if origins is None else origins, friction,
                           device, ground)
        self.solver = newton.solvers.SolverMuJoCo(self.model, njmax=njmax, nconmax=nconmax, **solver_options)
        self.states = (self.model.state(), self.model.state())
        self.control = self.model.control()
        s0 = self.states[0]
        newton.eval_fk(self.model, self.model.joint_q, self.model.joint_qd, s0)
        # Per world: the character's part, then the ball's (ball.py).
        self.views = copy_views(s0, count, layout)
        self.joint_q, self.joint_qd, self.body_q, self.body_qd = self.views[:4]
        self.target_q = wp.to_torch(self.control.joint_target_q).view(count, layout.copy_coords)
        # External wrenches on the characters' bodies: every substep hands its input state's body_f to MuJoCo-Warp's
        # xfrc_applied, and the substeps alternate the two states, so both hold them.
        self.body_f = tuple(wp.to_torch(s.body_f).view(count, copy_b, 6)[:, :bodies] for s in self.states)
        self.copy_contact_wp = wp.zeros((count, copy_b), dtype=wp.bool, device=device)
        self.copy_contact = wp.to_torch(self.copy_contact_wp)
        self.contact = self.copy_contact[:, :bodies]
        _, local = local_body_of_mj_body(self.solver, copy_b)
        self.geom_body = wp.array(local[nwa.mujoco_model(self.solver).geom_bodyid], dtype=int, device=device)
        self.world_mask = torch.zeros(count + 1, dtype=torch.bool, device=self.joint_q.device)
        # Env origins away from the world origin (a terrain places each env on its strip); None: all at the origin.
        self.origins = None if origins is None or not np.any(origins) else \
            torch.as_tensor(origins, dtype=torch.float32, device=self.joint_q.device)
        # Newton's FK takes a mask of articulations: a world's character (and its ball).
        self.articulation_mask = torch.zeros(count, self.model.articulation_count // count, dtype=torch.bool,
                                             device=self.joint_q.device)
        self.graph = None
        if graph:
            # Warp 1.19 captures and replays graphs on CPU too (there ~15x faster than eager MuJoCo-Warp, and
            # bit-identical). One eager pass loads every kernel; then restore the initial state and capture.
            q0, qd0 = self.joint_q.clone(), self.joint_qd.clone()
            self._simulate()
            self.write_state(torch.arange(count, device=self.joint_q.device), q0, qd0)
            with wp.ScopedCapture(device=self.model.device) as capture:
                self._simulate()
            self.graph = capture.graph

    def physics(self) -> None:
        """The physics alone: Newton's ``SolverMuJoCo.step``, ``substeps`` times, alternating the two states."""
        s = self.states
        for k in range(self.substeps):
            self.solver.step(s[k % 2], s[(k + 1) % 2], self.control, None, self.dt)

    def _simulate(self) -> None:
        self.physics()
        s = self.states
        if self.substeps % 2:  # keep the result in states[0], whose arrays the torch views and the graph hold
            for name in ("joint_q", "joint_qd", "body_q", "body_qd"):
                wp.copy(getattr(s[0], name), getattr(s[1], name))
        self.copy_contact_wp.zero_()
        contacts = nwa.warp_contacts(self.solver)
        wp.launch(_ground_contact_kernel, dim=contacts.capacity,
                  inputs=[contacts.count, contacts.geom, contacts.world, contacts.dist, contacts.includemargin,
                          self.geom_body],
                  outputs=[self.copy_contact_wp], device=self.model.device)

    def set_targets(self, joint_target_q: torch.Tensor) -> None:
        self.target_q[:, ROOT_COORDS:self.coords] = joint_target_q

    def set_body_forces(self, wrench: torch.Tensor) -> None:
        for body_f in self.body_f:
            body_f.copy_(wrench)

    def step(self) -> None:
        if self.graph is not None:
            wp.capture_launch(self.graph)
        else:
            self._simulate()

    def read_state(self) -> BackendState:
        if self.origins is None:  # every env at its world's origin: world and env-local positions agree
            return BackendState(self.joint_q, self.joint_qd, self.body_q[..., :3], self.body_q[..., 3:],
                                self.body_qd)
        return BackendState(torch.cat([self.joint_q[:, :3] - self.origins, self.joint_q[:, 3:]], dim=1),
                            self.joint_qd, self.body_q[..., :3] - self.origins[:, None], self.body_q[..., 3:],
                            self.body_qd)

    def write_state(self, env_ids: torch.Tensor, joint_q: torch.Tensor, joint_qd: torch.Tensor) -> None:
        env_ids = env_ids.to(self.joint_q.device)
        s0 = self.states[0]
        if self.origins is not None:
            joint_q = joint_q.to(self.joint_q).clone()
            joint_q[:, :3] += self.origins[env_ids]
        self.joint_q[env_ids] = joint_q.to(self.joint_q)
        self.joint_qd[env_ids] = joint_qd.to(self.joint_qd)
        for body_f in self.body_f:
            body_f[env_ids] = 0.0
        self.world_mask.zero_()
        self.world_mask[env_ids] = True
        mask = wp.from_torch(self.world_mask)
        self.articulation_mask.copy_(self.world_mask[: self.count, None].expand_as(self.articulation_mask))
        newton.eval_fk(self.model, s0.joint_q, s0.joint_qd, s0, mask=wp.from_torch(self.articulation_mask.view(-1)))
        # Clears MuJoCo-Warp's warm-start, ctrl and applied forces of those worlds only; the next substep copies
        # joint_q/joint_qd into qpos/qvel.
        self.solver.reset(s0, world_mask=mask, flags=newton.StateFlags.NONE)
        self.contact[env_ids] = False

    def ground_contacts(self) -> torch.Tensor:
        return self.contact

    def gravity(self) -> np.ndarray:
        return self.model.gravity.numpy()[0]

    # ---------------------------------------------------------------- the ball (ball.py), when there is one
    def read_ball(self) -> tuple[torch.Tensor, torch.Tensor]:
        pos = self.views.ball_body_q[:, :3]
        return pos if self.origins is None else pos - self.origins, self.views.ball_body_qd[:, :3]

    def write_ball(self, mask: torch.Tensor, pos: torch.Tensor, vel: torch.Tensor) -> None:
        """Masked rows of the Newton state, without a host sync: every substep copies the Newton state into
        MuJoCo-Warp's (``SolverMuJoCo.step``), so the next one starts from them. The ball's solver warm-start is
        kept (it only seeds the solver)."""
        device = self.joint_q.device
        pos = pos.to(device) if self.origins is None else pos.to(device) + self.origins
        q, qd = ball_coordinates(pos, vel.to(device))
        mask = mask.to(device)[:, None]
        for view, value in self.views.ball_rows(q, qd):
            view.copy_(torch.where(mask, value, view))

    def ball_ground_contacts(self) -> torch.Tensor:
        return self.copy_contact[:, self.bodies]
