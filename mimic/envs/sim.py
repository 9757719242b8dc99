"""N simulated characters on Newton: the only module of mimic that imports newton / warp / mujoco.

Two layouts of the same MuJoCo physics (built through Newton's ``SolverMuJoCo`` from one MJCF):

* ``"one_world"`` (CPU): MuJoCo C. The characters are articulations of *one* MuJoCo world, spaced
  ``env_spacing`` apart on a grid, and the batch is cut into shards of at most ``shard_size`` characters, because
  solver start-up grows faster than linearly with the world's size. Shards of one size are the same model: the
  first is built through Newton, the others share its Newton model, solver maps and MjModel and get a copy of
  its MjData (Newton's conversion of 32 dragons takes ~1 min, most of it adding parent-child excludes).
  Newton builds the MuJoCo model and converts coordinates, but a policy step runs MuJoCo directly:
  targets -> ``ctrl`` once (Newton's conversion, redone in torch from Newton's actuator maps),
  ``mujoco.mj_step(nstep=substeps)``, then MuJoCo -> Newton state once (Newton's converter and FK).
  Stepping through ``SolverMuJoCo.step`` instead costs ~1 ms of Python per *substep* and shard, and rounds the
  state to float32 every substep. The PD actuators, torque limits and contacts are those Newton compiled, so
  the physics is the same. ``mj_step`` releases the GIL, so ``threads > 1`` steps shards concurrently.
  MuJoCo's auto-reset is off, so a character that blows up keeps its non-finite rows and is reset alone.
* ``"worlds"`` (GPU; also runs on CPU): MuJoCo-Warp over ``replicate``d separate worlds, the substep loop
  captured once in a Warp graph (CUDA graph on GPU; Warp also replays graphs on CPU). Partial resets write into
  the captured arrays in place.

Conventions at this boundary (checked in tests/test_sim.py): quaternions xyzw; free-joint ``joint_qd`` and
``body_qd`` are ``[v_com_world, w_world]``; ball ``joint_qd`` is the angular velocity in the parent joint frame;
a ball PD target is the child-frame-in-parent-frame quaternion, a hinge target its angle.
"""

from __future__ import annotations

import contextlib
import copy
import ctypes
import logging
import math
import os
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from types import SimpleNamespace

import mujoco
import numpy as np
import torch
import warp as wp

import newton
from mimic.motion.rotations import quat_normalize, quat_rotate, quat_to_rotvec
from mimic.motion.joint_layout import ROOT_COORDS, ROOT_DOFS
from mimic.motion.skeleton import Skeleton
from mimic.motion.state import CharacterState

__all__ = ["Simulator", "NATIVE_LOG"]

# What Warp and MuJoCo say (Warp's banner, its "Module ... load on device" lines and warnings, the CUDA-driver
# notice its C code prints, MuJoCo's warnings) goes to this logger instead of the terminal and MuJoCo's
# MUJOCO_LOG.TXT in the working directory. scripts/train.py sends it to the run's train.log only; without logging
# set up, Python prints its warnings (not its info) to stderr.
NATIVE_LOG = logging.getLogger("mimic.native")


class _WarpToLogging:
    """Warp's logger protocol (``warp.set_logger``) onto :data:`NATIVE_LOG`."""

    def debug(self, message: str) -> None:
        NATIVE_LOG.debug("Warp: %s", message)

    def info(self, message: str) -> None:
        NATIVE_LOG.info("Warp: %s", message)

    def warning(self, message: str, category=None, stacklevel: int = 1) -> None:
        NATIVE_LOG.warning("Warp: %s", str(message).strip())

    def error(self, message: str) -> None:
        NATIVE_LOG.error("Warp: %s", message)


def _mujoco_warning(message: str) -> None:
    NATIVE_LOG.warning("MuJoCo: %s", message)


wp.set_logger(_WarpToLogging())
mujoco.set_mju_user_warning(_mujoco_warning)  # instead of MUJOCO_LOG.TXT in the working directory and stdout


@contextlib.contextmanager
def _c_output_to_log():
    """What C code writes to file descriptors 1 and 2 meanwhile goes to :data:`NATIVE_LOG`, line by line."""
    sys.stdout.flush()
    sys.stderr.flush()
    with tempfile.TemporaryFile() as sink:
        saved = []
        try:
            for fd in (1, 2):
                saved.append((fd, os.dup(fd)))
                os.dup2(sink.fileno(), fd)
        except OSError:  # no such descriptor (a daemon, an embedded interpreter): leave the output alone
            pass
        try:
            yield
        finally:
            with contextlib.suppress(Exception):
                ctypes.CDLL(None).fflush(None)
            sys.stdout.flush()
            sys.stderr.flush()
            for fd, copy_fd in saved:
                os.dup2(copy_fd, fd)
                os.close(copy_fd)
        sink.seek(0)
        for line in sink.read().decode(errors="replace").splitlines():
            if line.strip():
                NATIVE_LOG.info("%s", line.rstrip())


def init_warp() -> None:
    """Initialise Warp now (it would on first use), with what its C code prints routed to :data:`NATIVE_LOG`."""
    if wp._src.context.runtime is None:
        with _c_output_to_log():
            wp.init()



def _character_builder(mjcf_path: str, kp, kd, torque_limit, friction: float, armature=None) -> newton.ModelBuilder:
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


def _check_matches_skeleton(builder: newton.ModelBuilder, skeleton: Skeleton, mjcf_path: str) -> None:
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


def _scene(character: newton.ModelBuilder, copies: int, separate_worlds: bool, origins: np.ndarray,
           friction: float, device: str) -> newton.Model:
    scene = newton.ModelBuilder()
    newton.solvers.SolverMuJoCo.register_custom_attributes(scene)
    scene.add_ground_plane(cfg=newton.ModelBuilder.ShapeConfig(mu=friction))
    xforms = [wp.transform(tuple(float(x) for x in o), wp.quat_identity()) for o in origins]
    scene.replicate(character, copies, separate_worlds=separate_worlds, xforms=xforms)
    return scene.finalize(device=device)


def _grid(count: int, spacing: float) -> np.ndarray:
    """[count, 3] origins on a square grid centred on the world origin (keeps float32 coordinates small)."""
    side = max(1, math.ceil(math.sqrt(count)))
    idx = np.arange(count)
    xy = np.stack([idx % side, idx // side], axis=1).astype(np.float64) - 0.5 * (side - 1)
    return np.concatenate([xy * spacing, np.zeros((count, 1))], axis=1)


def _local_body_of_mj_body(solver, bodies_per_char: int) -> tuple[np.ndarray, np.ndarray]:
    """For each MuJoCo body of world 0: (character index within the world, local body index), -1 for the world."""
    newton_body = solver.mjc_body_to_newton.numpy()[0]
    char = np.where(newton_body >= 0, newton_body // bodies_per_char, -1)
    local = np.where(newton_body >= 0, newton_body % bodies_per_char, -1)
    return char, local


class _CtrlMap:
    """Targets -> MuJoCo ``ctrl`` for a batch of characters, read off the maps Newton built for one character.

    Newton's own conversion (``SolverMuJoCo._apply_mjc_control``) costs ~1 ms of kernel launches and copies per
    call and shard on CPU; this is the same arithmetic as a few batched torch ops for all N. Hinge: ctrl = target
    angle. Ball: the rotation vector of the target quaternion rotated by the joint's child anchor, one component
    per actuator (3 actuators per ball). tests/test_sim.py compares it with Newton's conversion.
    """

    def __init__(self, solver, model, count: int, coords: int):
        source = solver.mjc_actuator_ctrl_source.numpy()
        dof = solver.mjc_actuator_to_newton_idx.numpy()
        dof_ref = getattr(getattr(model, "mujoco", None), "dof_ref", None)
        if (source != 0).any() or (dof < 0).any() or (dof_ref is not None and dof_ref.numpy().any()):
            raise ValueError("only joint-target position actuators without dof_ref are supported")
        target = solver.mjc_actuator_to_newton_target_q_idx.numpy().astype(np.int64)
        axis = solver.mjc_actuator_to_target_q_axis_idx.numpy().astype(np.int64)
        ball_joint = solver.mjc_actuator_to_newton_ball_jnt.numpy().astype(np.int64)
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


class _OneWorldShard:
    """Up to ``shard_size`` characters in one MuJoCo C world, built through Newton."""

    def __init__(self, character, count, spacing, friction, coords, dofs, bodies,
                 template: _OneWorldShard | None = None, solver_options: dict | None = None):
        """``template``: a freshly built shard of the same ``count`` whose model is shared (never stepped yet)."""
        self.count, self.coords, self.dofs, self.bodies = count, coords, dofs, bodies
        self.origins = _grid(count, spacing)
        if template is None:
            self.model = _scene(character, count, False, self.origins, friction, "cpu")
            self.solver = newton.solvers.SolverMuJoCo(self.model, use_mujoco_cpu=True, separate_worlds=False,
                                                      **(solver_options or {}))
            self.mj_model, self.mj_data = self.solver.mj_model, self.solver.mj_data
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
        # Zero-copy torch views of the Newton arrays (CPU: same memory).
        self.joint_q = wp.to_torch(self.state.joint_q).view(count, coords)
        self.joint_qd = wp.to_torch(self.state.joint_qd).view(count, dofs)
        self.body_q = wp.to_torch(self.state.body_q).view(count, bodies, 7)
        self.body_qd = wp.to_torch(self.state.body_qd).view(count, bodies, 6)
        self.target_q = wp.to_torch(self.control.joint_target_q).view(count, coords)
        self.origins_t = torch.as_tensor(self.origins, dtype=torch.float32)
        # MuJoCo qpos/qvel addresses of each character (Newton keeps its joint order, so they are contiguous).
        q_start, qd_start = self.solver.mj_q_start.numpy(), self.solver.mj_qd_start.numpy()
        joints = self.model.joint_count // count
        self.qpos_rows = np.stack([np.arange(q_start[c * joints], q_start[c * joints] + coords) for c in range(count)])
        self.qvel_rows = np.stack([np.arange(qd_start[c * joints], qd_start[c * joints] + dofs) for c in range(count)])
        assert self.qpos_rows[-1, -1] == self.mj_model.nq - 1 and self.qvel_rows[-1, -1] == self.mj_model.nv - 1
        char, local = _local_body_of_mj_body(self.solver, bodies)
        self.geom_char = char[self.mj_model.geom_bodyid]
        self.geom_body = local[self.mj_model.geom_bodyid]
        self.contact = torch.zeros(count, bodies, dtype=torch.bool)
        self.ctrl_map = _CtrlMap(self.solver, self.model, count, coords)
        self.ctrl = torch.from_numpy(self.mj_data.ctrl).view(count, -1)  # MuJoCo's own buffer (float64)

    def set_targets(self, targets: torch.Tensor, ctrl: torch.Tensor) -> None:
        """targets [n, coords - 7]; ctrl [n, actuators per character], their MuJoCo form (see _CtrlMap)."""
        self.target_q[:, ROOT_COORDS:] = targets
        self.ctrl.copy_(ctrl)

    def physics(self, substeps: int, dt: float) -> None:
        """The GIL-free part: MuJoCo's substeps (targets are constant over a policy step)."""
        self.mj_model.opt.timestep = dt
        mujoco.mj_step(self.mj_model, self.mj_data, nstep=substeps)

    def step(self, substeps: int, dt: float) -> None:
        self.physics(substeps, dt)
        self.pull()

    def pull(self) -> None:
        self.solver._update_newton_state(self.model, self.state, self.mj_data, state_prev=self.state)
        self._read_contacts()

    def _read_contacts(self) -> None:
        # d.contact holds the contacts MuJoCo used for the last substep.
        self.contact.zero_()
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
        self.contact[torch.from_numpy(self.geom_char[g]), torch.from_numpy(self.geom_body[g])] = True

    def reset(self, local: torch.Tensor, joint_q: torch.Tensor, joint_qd: torch.Tensor) -> None:
        q = joint_q.to(torch.float32).clone()
        q[:, :3] += self.origins_t[local]
        self.joint_q[local] = q
        self.joint_qd[local] = joint_qd.to(torch.float32)
        # Newton's converter fills a scratch copy of qpos/qvel; only the reset characters' rows go to MuJoCo, so
        # the others keep their double-precision state bit for bit.
        scratch = SimpleNamespace(qpos=np.empty(self.mj_model.nq), qvel=np.empty(self.mj_model.nv))
        self.solver._update_mjc_data(scratch, self.model, self.state)
        rows_q, rows_v = self.qpos_rows[local.numpy()].ravel(), self.qvel_rows[local.numpy()].ravel()
        self.mj_data.qpos[rows_q] = scratch.qpos[rows_q]
        self.mj_data.qvel[rows_v] = scratch.qvel[rows_v]
        # Warm-start and accelerations are per DoF: clearing them only for these characters is exact.
        self.mj_data.qacc_warmstart[rows_v] = 0.0
        self.mj_data.qacc[rows_v] = 0.0
        mask = torch.zeros(self.count, dtype=torch.bool)
        mask[local] = True
        newton.eval_fk(self.model, self.state.joint_q, self.state.joint_qd, self.state, mask=wp.from_torch(mask))
        self.contact[local] = False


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
    if c >= nacon[0] or dist[c] >= includemargin[c]:  # same rule as the CPU path
        return
    g = geom[c]
    b0 = geom_body[g[0]]
    b1 = geom_body[g[1]]
    if b0 < 0 and b1 >= 0:
        flags[worldid[c], b1] = True
    elif b1 < 0 and b0 >= 0:
        flags[worldid[c], b0] = True


class _Worlds:
    """N separate MuJoCo-Warp worlds, one character each, the substep loop captured in a Warp graph."""

    def __init__(self, character, count, friction, coords, dofs, bodies, device, substeps, dt, graph,
                 njmax, nconmax, solver_options: dict | None = None):
        self.count, self.coords, self.dofs, self.bodies = count, coords, dofs, bodies
        self.substeps, self.dt = substeps, dt
        self.model = _scene(character, count, True, np.zeros((count, 3)), friction, device)
        self.solver = newton.solvers.SolverMuJoCo(self.model, njmax=njmax, nconmax=nconmax, **(solver_options or {}))
        self.states = (self.model.state(), self.model.state())
        self.control = self.model.control()
        s0 = self.states[0]
        newton.eval_fk(self.model, self.model.joint_q, self.model.joint_qd, s0)
        self.joint_q = wp.to_torch(s0.joint_q).view(count, coords)
        self.joint_qd = wp.to_torch(s0.joint_qd).view(count, dofs)
        self.body_q = wp.to_torch(s0.body_q).view(count, bodies, 7)
        self.body_qd = wp.to_torch(s0.body_qd).view(count, bodies, 6)
        self.target_q = wp.to_torch(self.control.joint_target_q).view(count, coords)
        self.contact_wp = wp.zeros((count, bodies), dtype=wp.bool, device=device)
        self.contact = wp.to_torch(self.contact_wp)
        _, local = _local_body_of_mj_body(self.solver, bodies)
        self.geom_body = wp.array(local[self.solver.mj_model.geom_bodyid], dtype=int, device=device)
        self.world_mask = torch.zeros(count + 1, dtype=torch.bool, device=self.joint_q.device)
        self.graph = None
        if graph:
            # Warp 1.19 captures and replays graphs on CPU too (there ~15x faster than eager MuJoCo-Warp, and
            # bit-identical). One eager pass loads every kernel; then restore the initial state and capture.
            q0, qd0 = self.joint_q.clone(), self.joint_qd.clone()
            self._simulate()
            self.reset(torch.arange(count, device=self.joint_q.device), q0, qd0)
            with wp.ScopedCapture(device=self.model.device) as capture:
                self._simulate()
            self.graph = capture.graph

    def _simulate(self) -> None:
        s = self.states
        for k in range(self.substeps):
            self.solver.step(s[k % 2], s[(k + 1) % 2], self.control, None, self.dt)
        if self.substeps % 2:  # keep the result in states[0], whose arrays the torch views and the graph hold
            for name in ("joint_q", "joint_qd", "body_q", "body_qd"):
                wp.copy(getattr(s[0], name), getattr(s[1], name))
        self.contact_wp.zero_()
        data = self.solver.mjw_data
        wp.launch(_ground_contact_kernel, dim=data.naconmax,
                  inputs=[data.nacon, data.contact.geom, data.contact.worldid, data.contact.dist,
                          data.contact.includemargin, self.geom_body],
                  outputs=[self.contact_wp], device=self.model.device)

    def set_targets(self, targets: torch.Tensor) -> None:
        self.target_q[:, ROOT_COORDS:] = targets

    def step(self) -> None:
        if self.graph is not None:
            wp.capture_launch(self.graph)
        else:
            self._simulate()

    def reset(self, env_ids: torch.Tensor, joint_q: torch.Tensor, joint_qd: torch.Tensor) -> None:
        s0 = self.states[0]
        self.joint_q[env_ids] = joint_q.to(self.joint_q)
        self.joint_qd[env_ids] = joint_qd.to(self.joint_qd)
        self.world_mask.zero_()
        self.world_mask[env_ids] = True
        mask = wp.from_torch(self.world_mask)
        newton.eval_fk(self.model, s0.joint_q, s0.joint_qd, s0, mask=mask[: self.count])
        # Clears MuJoCo-Warp's warm-start, ctrl and applied forces of those worlds only; the next substep copies
        # joint_q/joint_qd into qpos/qvel.
        self.solver.reset(s0, world_mask=mask, flags=newton.StateFlags.NONE)
        self.contact[env_ids] = False


class Simulator:
    """N copies of one MJCF character under PD control, stepped in lock-step, state in and out as torch.

    Tensors returned by :meth:`get_state` and :meth:`ground_contacts` may be views of simulator memory: they
    hold until the next :meth:`step` or :meth:`reset_envs`; ``clone()`` them to keep them longer.

    ``skeleton`` is the character's structure as the reference uses it: its sizes are the simulator's, and the
    state's COM is computed from its masses and COMs, so that simulated and reference COM of one pose agree;
    Newton's reading of the MJCF is checked against it at construction.
    """

    def __init__(self, mjcf_path: str, num_envs: int, *, skeleton: Skeleton, device: str = "cpu",
                 sim_dt: float = 1 / 240, substeps: int = 8, kp, kd, torque_limit, layout: str = "auto",
                 shard_size: int = 32, env_spacing: float = 3.0, contact_bodies: list[int] | None = None, friction: float = 0.9,
                 graph: bool = True, threads: int = 1, njmax: int = 200, nconmax: int = 100, armature=None,
                 iterations: int | None = None, ls_iterations: int | None = None):
        init_warp()
        self.device = torch.device(device)
        if layout == "auto":
            layout = "worlds" if self.device.type == "cuda" else "one_world"
        if layout not in ("one_world", "worlds"):
            raise ValueError(f"layout must be 'auto', 'one_world' or 'worlds', got {layout!r}")
        if layout == "one_world" and self.device.type != "cpu":
            raise ValueError("layout 'one_world' runs MuJoCo C and needs device='cpu'")
        self.layout, self.num_envs, self.sim_dt, self.substeps = layout, num_envs, sim_dt, substeps
        character = _character_builder(mjcf_path, kp, kd, torque_limit, friction, armature)
        _check_matches_skeleton(character, skeleton, mjcf_path)
        self.skeleton = skeleton.to(self.device)  # masses and COMs of the simulated COM: the reference's own
        self.num_bodies = skeleton.num_bodies
        self.num_coords = skeleton.num_coords
        self.num_dofs = skeleton.num_dofs
        self.body_names = list(skeleton.body_names)
        self._contact_mask = None
        if contact_bodies is not None:
            self._contact_mask = torch.zeros(self.num_bodies, dtype=torch.bool, device=self.device)
            self._contact_mask[list(contact_bodies)] = True
        dims = (self.num_coords, self.num_dofs, self.num_bodies)
        # MuJoCo's constraint solver: at most `iterations` Newton steps, `ls_iterations` line-search steps each
        # (None: Newton's defaults, 100 / 50). MuJoCo C stops early at its tolerance; MuJoCo-Warp's batched solver
        # runs until every world has converged or the cap, so on the GPU the cap is a speed knob.
        solver_options = {k: v for k, v in (("iterations", iterations), ("ls_iterations", ls_iterations))
                          if v is not None}
        if layout == "one_world":
            sizes = [min(shard_size, num_envs - start) for start in range(0, num_envs, shard_size)]
            built: dict[int, _OneWorldShard] = {}
            self._shards = []
            for n in sizes:
                shard = _OneWorldShard(character, n, env_spacing, friction, *dims, template=built.get(n),
                                       solver_options=solver_options)
                built.setdefault(n, shard)
                self._shards.append(shard)
            self._shard_start = np.cumsum([0] + sizes)
            self._pool = ThreadPoolExecutor(threads) if threads > 1 and len(sizes) > 1 else None
            self._origins = torch.cat([s.origins_t for s in self._shards])
        else:
            self._worlds = _Worlds(character, num_envs, friction, *dims, str(self.device), substeps, sim_dt,
                                   graph, njmax, nconmax, solver_options)
            self._origins = None  # every world is at the origin

    # ---------------------------------------------------------------- control and stepping
    def set_targets(self, joint_target_q: torch.Tensor) -> None:
        """PD position targets [N, num_coords - 7] in joint_q layout without the root (ball: xyzw quaternion,
        hinge: angle)."""
        if self.layout == "worlds":
            self._worlds.set_targets(joint_target_q)
            return
        targets = joint_target_q.to(torch.float32)
        ctrl = self._shards[0].ctrl_map(targets)  # every shard's characters are alike
        for shard, start in zip(self._shards, self._shard_start):
            shard.set_targets(targets[start : start + shard.count], ctrl[start : start + shard.count])

    def step(self) -> None:
        """``substeps`` physics steps of ``sim_dt`` with the current targets."""
        if self.layout == "worlds":
            self._worlds.step()
            return
        if self._pool is None:
            for shard in self._shards:
                shard.step(self.substeps, self.sim_dt)
        else:
            list(self._pool.map(lambda s: s.step(self.substeps, self.sim_dt), self._shards))

    # ---------------------------------------------------------------- state io
    def _batched(self, name: str) -> torch.Tensor:
        if self.layout == "worlds":
            return getattr(self._worlds, name)
        parts = [getattr(s, name) for s in self._shards]
        return parts[0] if len(parts) == 1 else torch.cat(parts)

    def get_state(self) -> CharacterState:
        """The physics state with env-local positions (env origin subtracted)."""
        joint_q, joint_qd = self._batched("joint_q"), self._batched("joint_qd")
        body_q, body_qd = self._batched("body_q"), self._batched("body_qd")
        body_pos, body_rot = body_q[..., :3], body_q[..., 3:]
        if self._origins is not None:
            body_pos = body_pos - self._origins[:, None, :]
            joint_q = torch.cat([joint_q[:, :3] - self._origins, joint_q[:, 3:]], dim=1)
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
        if self.layout == "worlds":
            self._worlds.reset(env_ids.to(self.device), joint_q, joint_qd)
            return
        env_ids = env_ids.cpu()
        for shard, start in zip(self._shards, self._shard_start):
            sel = (env_ids >= start) & (env_ids < start + shard.count)
            if sel.any():
                shard.reset(env_ids[sel] - int(start), joint_q[sel], joint_qd[sel])

    def ground_contacts(self) -> torch.Tensor:
        """[N, B] bool: the body touched the ground in the last substep of the last :meth:`step`."""
        contact = self._batched("contact")
        return contact if self._contact_mask is None else contact & self._contact_mask


def bare_stepping_rate(sim: Simulator, steps: int) -> tuple[float, str]:
    """Policy steps/s (summed over envs) of the simulator's own physics model stepped bare, with none of mimic's
    work (targets held, no state read-back, no contacts): the ceiling the env is measured against.

    one_world: ``mujoco.mj_step(nstep=substeps)`` on each shard's MuJoCo model. worlds: Newton's
    ``SolverMuJoCo.step`` (MuJoCo-Warp) over the same replicated model, the substeps captured in one CUDA graph
    where the device allows. Advances the simulator's physics; reset its envs afterwards if you keep using it.
    """
    if sim.layout == "one_world":
        t = time.perf_counter()
        for _ in range(steps):
            for shard in sim._shards:
                shard.physics(sim.substeps, sim.sim_dt)
        return steps * sim.num_envs / (time.perf_counter() - t), "raw mujoco.mj_step"
    w = sim._worlds
    s = w.states

    def substeps():
        for k in range(w.substeps):
            w.solver.step(s[k % 2], s[(k + 1) % 2], w.control, None, w.dt)

    substeps()  # loads every kernel before timing or capture
    wp.synchronize_device(w.model.device)
    graph = None
    if w.graph is not None:
        with wp.ScopedCapture(device=w.model.device) as capture:
            substeps()
        graph = capture.graph
    t = time.perf_counter()
    for _ in range(steps):
        if graph is not None:
            wp.capture_launch(graph)
        else:
            substeps()
    wp.synchronize_device(w.model.device)
    name = "bare Newton+MuJoCo-Warp" + (" (graph)" if graph is not None else " (eager)")
    return steps * sim.num_envs / (time.perf_counter() - t), name
