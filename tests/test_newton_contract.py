"""The private Newton (and Warp) API that mimic/envs/sim/newton_adapter.py relies on is there, as it expects.

Each entry of the adapter's PRIVATE_API is checked against the installed Newton, on a solver built for two
humanoids on each path (MuJoCo C and MuJoCo-Warp, both on CPU); a failure names the entry and the adapter. The
last tests keep the list honest: what the adapter touches is listed, and no other module of mimic touches it.
"""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import mujoco
import mujoco_warp
import numpy as np
import pytest
import torch
import warp as wp

import newton

from mimic import PROJECT_ROOT
from mimic.envs.character import load_character
from mimic.envs.sim import init_warp
from mimic.envs.sim import newton_adapter as nwa
from mimic.envs.sim.scene import character_builder, grid, scene

ADAPTER = Path(nwa.__file__)
API = nwa.PRIVATE_API
SOLVER = newton.solvers.SolverMuJoCo
# What any module may call on a solver: Newton's documented SolverMuJoCo API.
PUBLIC_SOLVER_API = {"step", "reset", "register_custom_attributes"}


def changed(what: str, library: str = f"Newton {newton.__version__}") -> str:
    return f"{library} {what}; {ADAPTER.relative_to(PROJECT_ROOT)} must be updated"


def dotted(obj, path: str):
    """``obj.a.b`` for path "a.b", None where a link is missing."""
    for part in path.split("."):
        obj = getattr(obj, part, None)
    return obj


@pytest.fixture(scope="module")
def built():
    """(Newton model, SolverMuJoCo) of two humanoids: MuJoCo C in one world and MuJoCo-Warp in two."""
    init_warp()
    ch = load_character("humanoid")
    character = character_builder(str(ch.mjcf_path), ch.kp, ch.kd, ch.torque_limit, 0.9)
    cpu_model = scene(character, 2, False, grid(2, 3.0), 0.9, "cpu")
    warp_model = scene(character, 2, True, np.zeros((2, 3)), 0.9, "cpu")
    return {
        "cpu": (cpu_model, SOLVER(cpu_model, use_mujoco_cpu=True, separate_worlds=False)),
        "warp": (warp_model, SOLVER(warp_model, njmax=200, nconmax=100)),
    }


@pytest.mark.parametrize("name", sorted(API["methods"]))
def test_solver_methods_take_what_the_adapter_passes(name):
    method = getattr(SOLVER, name, None)
    assert callable(method), changed(f"no longer has SolverMuJoCo.{name}")
    params = tuple(p for p in inspect.signature(method).parameters if p != "self")
    expected = API["methods"][name]
    assert params[: len(expected)] == expected, changed(
        f"has SolverMuJoCo.{name}({', '.join(params)}), the adapter passes ({', '.join(expected)})")


@pytest.mark.parametrize("name", sorted(API["arrays"]))
def test_solver_index_maps(built, name):
    model, solver = built["cpu"]
    array = getattr(solver, name, None)
    assert isinstance(array, wp.array), changed(f"no longer has the array SolverMuJoCo.{name}")
    assert array.ndim == API["arrays"][name] and array.dtype == wp.int32, changed(
        f"has SolverMuJoCo.{name} of {array.ndim} dimensions, dtype {array.dtype.__name__} (the adapter reads "
        f"{API['arrays'][name]}, int32)")
    mj = solver.mj_model
    length = {"mj_q_start": model.joint_count, "mj_qd_start": model.joint_count, "mjc_body_to_newton": mj.nbody}
    axis = 1 if name == "mjc_body_to_newton" else 0
    want = length.get(name, mj.nu)  # the actuator maps: one entry per MuJoCo actuator
    assert array.shape[axis] == want, changed(f"has SolverMuJoCo.{name} of shape {array.shape} (expected {want} "
                                              f"along axis {axis})")


@pytest.mark.parametrize("path, names", [("cpu", API["cpu_handles"]), ("warp", API["warp_handles"])])
def test_mujoco_handles(built, path, names):
    _, solver = built[path]
    types = {"mj_model": mujoco.MjModel, "mj_data": mujoco.MjData, "mjw_data": mujoco_warp.Data}
    for name in names:
        handle = getattr(solver, name, None)
        assert isinstance(handle, types[name]), changed(
            f"holds {type(handle).__name__} in SolverMuJoCo.{name} on the {path} path (expected "
            f"{types[name].__name__})")


def test_mujoco_warp_contact_buffers(built):
    _, solver = built["warp"]
    data = solver.mjw_data
    dtypes = {"contact.geom": wp.vec2i, "contact.worldid": wp.int32, "contact.dist": wp.float32,
              "contact.includemargin": wp.float32}
    for field in API["warp_data_fields"]:
        value = dotted(data, field)
        assert value is not None, changed(f"has no mjw_data.{field}")
        if field == "naconmax":
            assert isinstance(value, int), changed(f"has mjw_data.naconmax of type {type(value).__name__}")
        elif field == "nacon":
            assert value.shape == (1,) and value.dtype == wp.int32, changed(f"has mjw_data.nacon of {value.shape}")
        else:
            assert value.dtype == dtypes[field] and value.shape == (data.naconmax,), changed(
                f"has mjw_data.{field} of dtype {value.dtype.__name__}, shape {value.shape} (the ground-contact "
                f"kernel reads {dtypes[field].__name__}, ({data.naconmax},))")
    contacts = nwa.warp_contacts(solver)
    assert contacts.capacity == data.naconmax and contacts.geom is data.contact.geom


def test_model_custom_attributes(built):
    model, _ = built["cpu"]
    for name in API["model_custom_attributes"]:
        value = dotted(model, name)
        assert isinstance(value, wp.array) and value.shape == (model.joint_dof_count,), changed(
            f"has no per-DoF model.{name} (SolverMuJoCo.register_custom_attributes)")


def test_warp_private_state():
    init_warp()
    for name in API["warp_private"]:
        assert dotted(wp, name) is not None, changed(f"has no wp.{name} (or it is None once Warp started)",
                                                     library=f"Warp {wp.config.version}")
    assert nwa.warp_initialized()


def test_coordinate_conversions_are_inverse(built):
    """Newton -> MuJoCo into scratch arrays, then MuJoCo -> Newton, gives back the pose (the CPU backend's reset
    and step rely on both), and only the scratch arrays are written."""
    model, solver = built["cpu"]
    ch = load_character("humanoid")
    mj_model, mj_data = nwa.mujoco_cpu_handles(solver)
    state = model.state()
    q = wp.to_torch(state.joint_q).view(2, -1)
    q[1, :3] += torch.tensor([0.2, -0.1, 0.3])
    q[1, ch.layout.coord_start[ch.joint_index("right_knee")]] = -0.4
    chest = ch.layout.coord_start[ch.joint_index("chest")]
    q[0, chest : chest + 4] = torch.tensor([0.0, 0.0, 0.6, 0.8])
    before = mj_data.qpos.copy()
    qpos, qvel = nwa.mujoco_coords_of(solver, model, state, mj_model.nq, mj_model.nv)
    assert np.array_equal(mj_data.qpos, before), changed("writes MjData in _update_mjc_data given scratch arrays")
    assert qpos.shape == (mj_model.nq,) and qvel.shape == (mj_model.nv,)
    assert not np.allclose(qpos, before)  # the pose did go through
    mj_data.qpos[:], mj_data.qvel[:] = qpos, qvel
    back = model.state()
    nwa.newton_state_from_mujoco(solver, model, back, mj_data)
    mj_data.qpos[:] = before
    got = wp.to_torch(back.joint_q).view(2, -1)
    assert torch.allclose(got, q, atol=1e-6), changed("converts joint coordinates MuJoCo <-> Newton differently")


def test_actuator_maps_describe_the_pd_actuators(built):
    model, solver = built["cpu"]
    maps = nwa.actuator_maps(solver, model)
    nu = solver.mj_model.nu
    assert all(len(a) == nu for a in maps[:5])
    assert (maps.ctrl_source == 0).all() and (maps.dof >= 0).all(), changed("maps joint targets to actuators "
                                                                            "differently")
    assert maps.dof_ref is not None and not maps.dof_ref.any()


# ------------------------------------------------------------------ the list is complete and the adapter alone


def _attributes(path: Path):
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Attribute):
            yield node


def _owner(node: ast.Attribute) -> str | None:
    return node.value.id if isinstance(node.value, ast.Name) else None


def test_private_api_lists_what_the_adapter_touches():
    listed = set(API["methods"]) | set(API["arrays"]) | set(API["cpu_handles"]) | set(API["warp_handles"])
    listed_private = {name.split(".")[0] for name in API["warp_private"]} | set(API["methods"])
    data_fields = {f.split(".")[0] for f in API["warp_data_fields"]}
    contact_fields = {f.split(".")[1] for f in API["warp_data_fields"] if f.startswith("contact.")}
    for node in _attributes(ADAPTER):
        where = f"{ADAPTER.name}:{node.lineno}"
        if _owner(node) == "solver":
            assert node.attr in listed, f"{where} reads solver.{node.attr}, which PRIVATE_API does not list"
        if node.attr.startswith("_") and not node.attr.startswith("__"):
            assert node.attr in listed_private, f"{where} uses .{node.attr}, which PRIVATE_API does not list"
        if _owner(node) == "data":
            assert node.attr in data_fields, f"{where} reads mjw_data.{node.attr}, which PRIVATE_API does not list"
        if _owner(node) == "contact":
            assert node.attr in contact_fields, f"{where} reads contact.{node.attr}, unlisted in PRIVATE_API"


def test_no_other_module_touches_private_newton_api():
    for path in sorted(ADAPTER.parent.glob("*.py")):
        if path == ADAPTER:
            continue
        for node in _attributes(path):
            where = f"{path.relative_to(PROJECT_ROOT)}:{node.lineno}"
            private = node.attr.startswith("_") and not node.attr.startswith("__")
            assert not (private and _owner(node) not in ("self", "cls")), (
                f"{where} uses .{node.attr}: private API goes through {ADAPTER.name}")
            if _owner(node) == "solver" or (isinstance(node.value, ast.Attribute) and node.value.attr == "solver"):
                assert node.attr in PUBLIC_SOLVER_API, f"{where} reads solver.{node.attr}: go through {ADAPTER.name}"


def test_only_the_sim_package_imports_newton_or_warp_and_steps_physics():
    """What the package docstring of mimic.envs.sim claims."""
    sim_package = ADAPTER.parent
    for path in sorted((PROJECT_ROOT / "mimic").rglob("*.py")):
        if sim_package in path.parents:
            continue
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            where = f"{path.relative_to(PROJECT_ROOT)}:{getattr(node, 'lineno', 0)}"
            if isinstance(node, ast.Import):
                roots = {alias.name.split(".")[0] for alias in node.names}
            elif isinstance(node, ast.ImportFrom):
                roots = {(node.module or "").split(".")[0]}
            else:
                roots = set()
            assert not roots & {"newton", "warp", "mujoco_warp"}, f"{where} imports {roots}: only mimic.envs.sim may"
            if isinstance(node, ast.Attribute):
                assert node.attr not in ("mj_step", "mj_step1", "mj_step2"), f"{where} steps MuJoCo outside the sim"
