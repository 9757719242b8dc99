"""Every use of Newton's (and Warp's) private or undocumented API in mimic, in one module.

Newton's ``SolverMuJoCo`` compiles our characters into MuJoCo and converts coordinates both ways; its public
``step`` does both every substep. The CPU backend instead steps MuJoCo itself and calls the conversions once per
policy step, which needs the solver's internals: its MuJoCo handles, its index maps and its converters. The GPU
backend reads MuJoCo-Warp's contact buffers through the solver. Everything of that kind is a function here, and
:data:`PRIVATE_API` lists what these functions rely on; tests/test_newton_contract.py checks each entry against
the installed Newton and fails naming the entry, so a Newton upgrade that moves one is found here, not as a
wrong number in a training curve. Written against the Newton and Warp versions pyproject.toml pins.
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import NamedTuple

import numpy as np
import warp as wp

# What the functions below rely on, checked by tests/test_newton_contract.py. Methods: the leading parameters
# (after self) that we pass. Arrays: their number of dimensions on a built solver. Handles: attributes that hold
# MuJoCo's (C or Warp) model and data objects.
PRIVATE_API = {
    "methods": {
        "_update_newton_state": ("model", "state", "mj_data", "state_prev"),
        "_update_mjc_data": ("mj_data", "model", "state"),
        "_apply_mjc_control": ("model", "state", "control", "mj_data"),
        "_data_is_mjwarp": ("data",),
    },
    "arrays": {
        "mj_q_start": 1,
        "mj_qd_start": 1,
        "mjc_body_to_newton": 2,
        "mjc_actuator_ctrl_source": 1,
        "mjc_actuator_to_newton_idx": 1,
        "mjc_actuator_to_newton_target_q_idx": 1,
        "mjc_actuator_to_target_q_axis_idx": 1,
        "mjc_actuator_to_newton_ball_jnt": 1,
    },
    "cpu_handles": ("mj_model", "mj_data"),
    "warp_handles": ("mj_model", "mjw_data"),
    "warp_data_fields": ("nacon", "naconmax", "contact.geom", "contact.worldid", "contact.dist",
                         "contact.includemargin"),
    "model_custom_attributes": ("mujoco.dof_ref",),
    "warp_private": ("_src.context.runtime",),
}


def warp_initialized() -> bool:
    """Whether Warp's runtime exists yet (Warp has no public query; ``wp.init`` would start it)."""
    return wp._src.context.runtime is not None


# ---------------------------------------------------------------- MuJoCo handles and index maps


def mujoco_cpu_handles(solver):
    """(MjModel, MjData) of a solver built with ``use_mujoco_cpu=True``."""
    return solver.mj_model, solver.mj_data


def mujoco_model(solver):
    """The MjModel the solver compiled (also kept on the MuJoCo-Warp path, where it is only read)."""
    return solver.mj_model


def newton_body_of_mujoco_body(solver) -> np.ndarray:
    """[nbody] Newton body index of each MuJoCo body of world 0, -1 for MuJoCo's world body."""
    return solver.mjc_body_to_newton.numpy()[0]


def mujoco_coord_starts(solver) -> tuple[np.ndarray, np.ndarray]:
    """(qpos address, qvel address) of each Newton joint in MuJoCo's arrays."""
    return solver.mj_q_start.numpy(), solver.mj_qd_start.numpy()


class ActuatorMaps(NamedTuple):
    """Per MuJoCo actuator, how Newton's control feeds it (see ``SolverMuJoCo.mjc_actuator_*``)."""

    ctrl_source: np.ndarray  # 0: joint target, 1: direct ctrl
    dof: np.ndarray  # Newton DOF (>= 0: position actuator)
    target_q: np.ndarray  # index into Control.joint_target_q
    axis: np.ndarray  # ball joints: which rotation-vector component (0/1/2), -1 otherwise
    ball_joint: np.ndarray  # ball joints: Newton joint whose child anchor rotates the target, -1 otherwise
    dof_ref: np.ndarray | None  # the model's MuJoCo dof_ref custom attribute, None where absent


def actuator_maps(solver, model) -> ActuatorMaps:
    dof_ref = getattr(getattr(model, "mujoco", None), "dof_ref", None)
    return ActuatorMaps(
        ctrl_source=solver.mjc_actuator_ctrl_source.numpy(),
        dof=solver.mjc_actuator_to_newton_idx.numpy(),
        target_q=solver.mjc_actuator_to_newton_target_q_idx.numpy(),
        axis=solver.mjc_actuator_to_target_q_axis_idx.numpy(),
        ball_joint=solver.mjc_actuator_to_newton_ball_jnt.numpy(),
        dof_ref=None if dof_ref is None else dof_ref.numpy(),
    )


# ---------------------------------------------------------------- coordinate conversion (MuJoCo C)


def newton_state_from_mujoco(solver, model, state, mj_data) -> None:
    """MuJoCo's qpos/qvel -> ``state`` (joint coordinates and Newton's FK of the bodies), in place."""
    solver._update_newton_state(model, state, mj_data, state_prev=state)


def mujoco_coords_of(solver, model, state, nq: int, nv: int) -> tuple[np.ndarray, np.ndarray]:
    """Newton's conversion of ``state``'s joint coordinates to MuJoCo's ([nq] qpos, [nv] qvel), written into
    scratch arrays so that the caller copies only the rows it means to change. The scratch object has no
    ``nworld``, which is how Newton tells MuJoCo C data from MuJoCo-Warp data."""
    scratch = SimpleNamespace(qpos=np.empty(nq), qvel=np.empty(nv))
    solver._update_mjc_data(scratch, model, state)
    return scratch.qpos, scratch.qvel


def newton_ctrl_into(solver, model, state, control, mj_data) -> None:
    """Newton's own targets -> ``mj_data.ctrl`` conversion: the reference the CPU backend's torch version is
    tested against."""
    solver._apply_mjc_control(model, state, control, mj_data)


# ---------------------------------------------------------------- MuJoCo-Warp contacts


class WarpContacts(NamedTuple):
    """MuJoCo-Warp's contact buffers of all worlds (device arrays; the first ``nacon[0]`` rows are live)."""

    capacity: int  # naconmax
    count: wp.array  # nacon, [1]
    geom: wp.array  # [capacity] vec2i
    world: wp.array  # [capacity]
    dist: wp.array  # [capacity]
    includemargin: wp.array  # [capacity]


def warp_contacts(solver) -> WarpContacts:
    data = solver.mjw_data
    contact = data.contact
    return WarpContacts(data.naconmax, data.nacon, contact.geom, contact.worldid, contact.dist,
                        contact.includemargin)
