"""CPU backend: MuJoCo C shards of one world each, stepped with ``mj_step``, optionally from threads.

The characters are articulations of *one* MuJoCo world per shard, spaced ``env_spacing`` apart on a grid, and
the batch is cut into shards of at most ``shard_size`` characters, because solver start-up grows faster than
linearly with the world's size. Shards of one size are the same model: the first is built through Newton, the
others share its Newton model, solver maps and MjModel and get a copy of its MjData (Newton's conversion of 32
dragons takes ~1 min, most of it adding parent-child excludes).

Newton builds the MuJoCo model and converts coordinates, but a policy step runs MuJoCo directly: targets ->
``ctrl`` once (Newton's conversion, redone in torch from Newton's actuator maps), ``mujoco.mj_step(nstep=
substeps)``, then MuJoCo -> Newton state once (Newton's converter and FK). Stepping through
``SolverMuJoCo.step`` instead costs ~1 ms of Python per *substep* and shard, and rounds the state to float32
every substep. The PD actuators, torque limits and contacts are those Newton compiled, so the physics is the
same. ``mj_step`` releases the GIL, so ``threads > 1`` steps shards concurrently. MuJoCo's auto-reset is off,
so a character that blows up keeps its non-finite rows and is reset alone.
"""

from __future__ import annotations

import copy
from concurrent.futures import ThreadPoolExecutor

import mujoco
import numpy as np
import torch
import warp as wp

import newton

from mimic.envs.sim import newton_adapter as nwa
from mimic.envs.sim.backend import BackendState, GroundField
from mimic.envs.sim.ball import CopyLayout, ball_coordinates, copy_views
from mimic.envs.sim.scene import grid, local_body_of_mj_body, scene
from mimic.motion.joint_layout import ROOT_COORDS
from mimic.motion.rotations import quat_normalize, quat_rotate, quat_to_rotvec


class CtrlMap:
    """Targets -> MuJoCo ``ctrl`` for a batch of characters, read off the maps Newton built for one character.

    Newton's own conversion (``SolverMuJoCo._apply_mjc_control``) costs ~1 ms of kernel launches and copies per
    call and shard on CPU; this is the same arithmetic as a few batched torch ops for all N. Hinge: ctrl = target
    angle. Ball: the rotation vector of the target quaternion rotated by the joint's child anchor, one component
    per actuator (3 actuators per ball). tests/test_sim.py compares it with Newton's conversion.
    """

    def __init__(self, solver, model, count: int, coords: int):
        maps = nwa.actuator_maps(solver, model)
        if (maps.ctrl_source != 0).any() or (maps.dof < 0).any() or (maps.dof_ref is not None and maps.dof_ref.any()):
            raise ValueError("only joint-target position actuators without dof_ref are supported")
        target = maps.target_q.astype(np.int64)
        axis = maps.axis.astype(np.int64)
        ball_joint = maps.ball_joint.astype(np.int64)
        per_char = len(target) // count
        # Actuators come character by character, each character's like the first one's.
        local = target[:per_char]
        expected = (np.arange(len(target)) // per_char) * coords + np.tile(local, count)
        if len(target) != per_char * count or not np.array_equal(target, expected):
            raise ValueError("MuJoCo actuators are not laid out character by character")
        local = torch.from_numpy(local - ROOT_COORDS)  # index into the targets without the root
        axis = torch.from_numpy(axis[:per_char])
        is_ball = axis >= 0
        self.hinge_act, self.hinge_src = torch.nonzero(~is_ball).flatten(), local[~is_ball]
        self.ball_act, self.ball_axis = torch.nonzero(is_ball).flatten(), axis[is_ball]
        self.ball_src = local[is_ball, None] + torch.arange(4)
        anchors = wp.to_torch(model.joint_X_c)[:, 3:7]
        self.ball_anchor = anchors[torch.from_numpy(ball_joint[:per_char])[is_ball]].clone()
        self.per_char = per_char

    def __call__(self, targets: torch.Tensor) -> torch.Tensor:
        """[n, coords - 7] targets -> [n, actuators per character] float64 ctrl."""
        ctrl = torch.empty(len(targets), self.per_char, dtype=torch.float64)
        ctrl[:, self.hinge_act] = targets[:, self.hinge_src].double()
        rotvec = quat_rotate(self.ball_anchor, quat_to_rotvec(quat_normalize(targets[:, self.ball_src])))
        ctrl[:, self.ball_act] = rotvec.gather(2, self.ball_axis[None, :, None].expand(len(targets), -1, 1))[
            ..., 0].double()
        return ctrl


class Shard:
    """Up to ``shard_size`` characters in one MuJoCo C world, built through Newton."""

    def __init__(self, character, count, spacing, friction, layout: CopyLayout,
                 template: Shard | None = None, solver_options: dict | None = None,
                 ground: GroundField | None = None, origins: np.ndarray | None = None):
        """``character``: the builder of one env's copy (the character, and the ball if ``layout.ball``);
        ``template``: a freshly built shard of the same ``count`` whose model is shared (never stepped yet);
        ``origins`` [count, 3]: the copies' env origins in the shard's world (default: a grid ``spacing``
        apart); ``ground``: a heightfield instead of the plane (a template's model already holds its own)."""
        coords, dofs, bodies = layout.coords, layout.dofs, layout.bodies
        self.count, self.coords, self.dofs, self.bodies = count, coords, dofs, bodies
        copy_q, copy_qd, copy_b = layout.copy_coords, layout.copy_dofs, layout.copy_bodies
        self.origins = grid(count, spacing) if origins is None else origins
        if template is None:
            self.model = scene(character, count, False, self.origins, friction, "cpu", ground)
            self.solver = newton.solvers.SolverMuJoCo(self.model, use_mujoco_cpu=True, separate_worlds=False,
                                                      **(solver_options or {}))
            self.mj_model, self.mj_data = nwa.mujoco_cpu_handles(self.solver)
            # By default MuJoCo answers a non-finite coordinate by resetting the whole MjData, i.e. every character
            # of the shard. Without the auto-reset the bad values stay in that character's rows (characters share
            # no constraints), the env sees just that one as non-finite and resets it alone.
            self.mj_model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)
        else:
            if template.count != count:
                raise ValueError(f"a template shard of {template.count} characters cannot serve {count}")
            # Only read from here on: Newton's model and the solver's index maps (coordinate conversion), and the
            # MjModel (physics). Every shard steps its own MjData and Newton state.
            self.model, self.solver, self.mj_model = template.model, template.solver, template.mj_model
            self.mj_data = copy.copy(template.mj_data)  # MjData's copy is a deep copy (mj_copyData)
        self.state, self.control = self.model.state(), self.model.control()
        newton.eval_fk(self.model, self.model.joint_q, self.model.joint_qd, self.state)
        # Zero-copy torch views of the Newton arrays (CPU: same memory): per copy, the character's part, then the
        # ball's.
        self.views = copy_views(self.state, count, layout)
        self.joint_q, self.joint_qd, self.body_q, self.body_qd = self.views[:4]
        self.ball_body_q, self.ball_body_qd = self.views.ball_body_q, self.views.ball_body_qd
        self.target_q = wp.to_torch(self.control.joint_target_q).view(count, copy_q)
        self.origins_t = torch.as_tensor(self.origins, dtype=torch.float32)
        # MuJoCo qpos/qvel addresses of each copy (Newton keeps its joint order, so they are contiguous): the
        # character's rows, then the ball's.
        q_start, qd_start = nwa.mujoco_coord_starts(self.solver)
        joints = self.model.joint_count // count
        qpos_rows = np.stack([np.arange(q_start[c * joints], q_start[c * joints] + copy_q) for c in range(count)])
        qvel_rows = np.stack([np.arange(qd_start[c * joints], qd_start[c * joints] + copy_qd) for c in range(count)])
        assert qpos_rows[-1, -1] == self.mj_model.nq - 1 and qvel_rows[-1, -1] == self.mj_model.nv - 1
        self.qpos_rows, self.qvel_rows = qpos_rows[:, :coords], qvel_rows[:, :dofs]
        self.ball_qpos_rows, self.ball_qvel_rows = qpos_rows[:, coords:], qvel_rows[:, dofs:]
        char, local = local_body_of_mj_body(self.solver, copy_b)
        self.geom_char = char[self.mj_model.geom_bodyid]
        self.geom_body = local[self.mj_model.geom_bodyid]
        # External wrenches go straight into MuJoCo's xfrc_applied (world frame, about the body's COM, as
        # Newton's body_f), kept across mj_step: the MuJoCo body of each character's bodies, and the buffer.
        mj_bodies = np.nonzero((char >= 0) & (local < bodies))[0]  # the characters' bodies, not the balls
        self.mj_body = torch.zeros(count, bodies, dtype=torch.long)
        self.mj_body[torch.from_numpy(char[mj_bodies]), torch.from_numpy(local[mj_bodies])] = \
            torch.from_numpy(mj_bodies)
        self.xfrc = torch.from_numpy(self.mj_data.xfrc_applied)  # [nbody, 6] float64, MuJoCo's own buffer
        self.copy_contact = torch.zeros(count, copy_b, dtype=torch.bool)  # the ball's column last
        self.contact = self.copy_contact[:, :bodies]
        self.ctrl_map = CtrlMap(self.solver, self.model, count, copy_q)
        self.articulations = self.model.articulation_count // count  # per copy: the character (and the ball)
        self.ctrl = torch.from_numpy(self.mj_data.ctrl).view(count, -1)  # MuJoCo's own buffer (float64)

    def set_targets(self, targets: torch.Tensor, ctrl: torch.Tensor) -> None:
        """targets [n, coords - 7]; ctrl [n, actuators per character], their MuJoCo form (see CtrlMap)."""
        self.target_q[:, ROOT_COORDS:self.coords] = targets
        self.ctrl.copy_(ctrl)

    def set_body_forces(self, wrench: torch.Tensor) -> None:
        """wrench [count, bodies, 6] (force, torque; world, about each body's COM)."""
        self.xfrc[self.mj_body] = wrench.to(torch.float64)

    def physics(self, substeps: int, dt: float) -> None:
        """The GIL-free part: MuJoCo's substeps (targets are constant over a policy step)."""
        self.mj_model.opt.timestep = dt
        mujoco.mj_step(self.mj_model, self.mj_data, nstep=substeps)

    def step(self, substeps: int, dt: float) -> None:
        self.physics(substeps, dt)
        self.pull_state()
        self.read_contacts()

    def pull_state(self) -> None:
        """MuJoCo's coordinates -> the Newton state (and its torch views)."""
        nwa.newton_state_from_mujoco(self.solver, self.model, self.state, self.mj_data)

    def read_contacts(self) -> None:
        # d.contact holds the contacts MuJoCo used for the last substep.
        self.copy_contact.zero_()
        n = self.mj_data.ncon
        if n == 0:
            return
        contact = self.mj_data.contact
        geom = contact.geom[:n]
        body0, body1 = self.geom_body[geom[:, 0]], self.geom_body[geom[:, 1]]
        # Exactly one side on the world body = a ground contact (characters never touch each other). MuJoCo
        # also reports candidates within Newton's contact gap; only those with dist < includemargin act.
        on_ground = ((body0 < 0) ^ (body1 < 0)) & (contact.dist[:n] < contact.includemargin[:n])
        g = np.where(body0 < 0, geom[:, 1], geom[:, 0])[on_ground]
        self.copy_contact[torch.from_numpy(self.geom_char[g]), torch.from_numpy(self.geom_body[g])] = True

    def reset(self, local: torch.Tensor, joint_q: torch.Tensor, joint_qd: torch.Tensor) -> None:
        q = joint_q.to(torch.float32).clone()
        q[:, :3] += self.origins_t[local]
        self.joint_q[local] = q
        self.joint_qd[local] = joint_qd.to(torch.float32)
        # Newton's converter fills scratch qpos/qvel; only the reset characters' rows go to MuJoCo, so the
        # others keep their double-precision state bit for bit.
        qpos, qvel = nwa.mujoco_coords_of(self.solver, self.model, self.state, self.mj_model.nq, self.mj_model.nv)
        rows_q, rows_v = self.qpos_rows[local.numpy()].ravel(), self.qvel_rows[local.numpy()].ravel()
        self.mj_data.qpos[rows_q] = qpos[rows_q]
        self.mj_data.qvel[rows_v] = qvel[rows_v]
        # Warm-start and accelerations are per DoF: clearing them only for these characters is exact.
        self.mj_data.qacc_warmstart[rows_v] = 0.0
        self.mj_data.qacc[rows_v] = 0.0
        self.xfrc[self.mj_body[local]] = 0.0
        mask = torch.zeros(self.count, self.articulations, dtype=torch.bool)
        mask[local] = True
        newton.eval_fk(self.model, self.state.joint_q, self.state.joint_qd, self.state,
                       mask=wp.from_torch(mask.view(-1)))
        self.contact[local] = False

    def write_ball(self, local: torch.Tensor, pos: torch.Tensor, vel: torch.Tensor) -> None:
        """Put the balls of characters ``local`` [k] at ``pos`` [k, 3] (shard-local) moving at ``vel`` [k, 3],
        not spinning, in MuJoCo and in the Newton state; their warm-start is cleared."""
        q, qd = ball_coordinates(pos.double() + self.origins_t[local].double(), vel, torch.float64)
        rows_q, rows_v = self.ball_qpos_rows[local.numpy()], self.ball_qvel_rows[local.numpy()]
        self.mj_data.qpos[rows_q.ravel()] = q[:, [0, 1, 2, 6, 3, 4, 5]].numpy().ravel()  # MuJoCo: wxyz
        self.mj_data.qvel[rows_v.ravel()] = qd.numpy().ravel()  # MuJoCo: linear (world), angular (local)
        self.mj_data.qacc_warmstart[rows_v.ravel()] = 0.0
        for view, value in self.views.ball_rows(q, qd):
            view[local] = value.to(view.dtype)


class MujocoCpuBackend:
    """N characters in shards of at most ``shard_size``; see the module docstring."""

    def __init__(self, character: newton.ModelBuilder, count: int, *, layout: CopyLayout, substeps: int, dt: float,
                 shard_size: int, spacing: float, friction: float, threads: int, solver_options: dict,
                 ground: GroundField | None = None, origins: np.ndarray | None = None):
        """``origins`` [count, 3]: every copy's env origin (default: each shard's own grid); shards of one
        size share one model, so every shard holds the same ``ground``."""
        self.substeps, self.dt = substeps, dt
        sizes = [min(shard_size, count - start) for start in range(0, count, shard_size)]
        starts = np.cumsum([0] + sizes)
        built: dict[int, Shard] = {}
        self.shards: list[Shard] = []
        for n, start in zip(sizes, starts):
            shard = Shard(character, n, spacing, friction, layout, template=built.get(n),
                          solver_options=solver_options, ground=ground,
                          origins=None if origins is None else origins[start : start + n])
            built.setdefault(n, shard)
            self.shards.append(shard)
        self.shard_start = starts
        self.pool = ThreadPoolExecutor(threads) if threads > 1 and len(sizes) > 1 else None
        self.origins = torch.cat([s.origins_t for s in self.shards])

    def set_targets(self, joint_target_q: torch.Tensor) -> None:
        targets = joint_target_q.to(torch.float32)
        ctrl = self.shards[0].ctrl_map(targets)  # every shard's characters are alike
        for shard, start in zip(self.shards, self.shard_start):
            shard.set_targets(targets[start : start + shard.count], ctrl[start : start + shard.count])

    def step(self) -> None:
        if self.pool is None:
            for shard in self.shards:
                shard.step(self.substeps, self.dt)
        else:
            list(self.pool.map(lambda s: s.step(self.substeps, self.dt), self.shards))

    def _batched(self, name: str) -> torch.Tensor:
        parts = [getattr(s, name) for s in self.shards]
        return parts[0] if len(parts) == 1 else torch.cat(parts)

    def read_state(self) -> BackendState:
        joint_q, body_q = self._batched("joint_q"), self._batched("body_q")
        return BackendState(
            joint_q=torch.cat([joint_q[:, :3] - self.origins, joint_q[:, 3:]], dim=1),
            joint_qd=self._batched("joint_qd"),
            body_pos=body_q[..., :3] - self.origins[:, None, :],
            body_rot=body_q[..., 3:],
            body_qd=self._batched("body_qd"),
        )

    def set_body_forces(self, wrench: torch.Tensor) -> None:
        wrench = wrench.cpu()
        for shard, start in zip(self.shards, self.shard_start):
            shard.set_body_forces(wrench[start : start + shard.count])

    def write_state(self, env_ids: torch.Tensor, joint_q: torch.Tensor, joint_qd: torch.Tensor) -> None:
        env_ids = env_ids.cpu()
        for shard, start in zip(self.shards, self.shard_start):
            sel = (env_ids >= start) & (env_ids < start + shard.count)
            if sel.any():
                shard.reset(env_ids[sel] - int(start), joint_q[sel], joint_qd[sel])

    def ground_contacts(self) -> torch.Tensor:
        return self._batched("contact")

    def gravity(self) -> np.ndarray:
        return self.shards[0].model.gravity.numpy()[0]

    # ---------------------------------------------------------------- the ball (ball.py), when there is one
    def read_ball(self) -> tuple[torch.Tensor, torch.Tensor]:
        """([N, 3] env-local position, [N, 3] linear velocity) of every env's ball."""
        body_q, body_qd = self._batched("ball_body_q"), self._batched("ball_body_qd")
        return body_q[:, :3] - self.origins, body_qd[:, :3]

    def write_ball(self, mask: torch.Tensor, pos: torch.Tensor, vel: torch.Tensor) -> None:
        """Balls of the envs where ``mask`` [N] is set to ``pos`` [N, 3] (env-local), ``vel`` [N, 3]; see
        :meth:`Shard.write_ball`."""
        mask = mask.cpu()
        for shard, start in zip(self.shards, self.shard_start):
            rows = slice(int(start), int(start) + shard.count)
            local = mask[rows].nonzero().squeeze(-1)
            if local.numel():
                shard.write_ball(local, pos[rows][local].cpu(), vel[rows][local].cpu())

    def ball_ground_contacts(self) -> torch.Tensor:
        """[N] bool: the ball touched the ground in the last substep."""
        return torch.cat([s.copy_contact[:, s.bodies] for s in self.shards])
