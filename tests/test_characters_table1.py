"""The other characters of DeepMimic's Table 1 (Atlas, T-Rex, Dragon): assets/characters/{atlas,trex,dragon}.xml,
their configs, and scripts/make_creature_mjcf.py / mimic.authoring.mjcf_builder that write them."""

from __future__ import annotations

import json
import logging
import math
import re
import subprocess
import sys
import time
import warnings
from xml.etree import ElementTree as ET

import mujoco
import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

from mimic import CONF_DIR, PROJECT_ROOT
from mimic.commands import make_creature_mjcf as GEN
from mimic.config import EnvCfg
from mimic.envs.character import load_character
from mimic.envs.observations import mimic_observation_dim
from mimic.motion.clip import CLIP_LAYOUTS, HUMANOID3D_LAYOUT, parse_clip
from mimic.motion.rotations import quat_angle

SCRIPT = PROJECT_ROOT / "scripts" / "make_creature_mjcf.py"
GRAVITY = 9.81

# Table 1 of the paper: links (articulated bodies), total mass [kg], height [m], DoF, state and action sizes.
TABLE1 = {
    "atlas": {"links": 12, "mass": 169.8, "height": 1.82, "dof": 31, "state": 184, "action": 32},
    "trex": {"links": 20, "mass": 54.5, "height": 1.66, "dof": 55, "state": 262, "action": 64},
    "dragon": {"links": 32, "mass": 72.5, "height": 1.83, "dof": 79, "state": 418, "action": 94},
}
BODIES = {"atlas": 14, "trex": 20, "dragon": 32}
JOINT_COUNTS = {"atlas": (7, 4, 2), "trex": (15, 4, 0), "dragon": (21, 10, 0)}  # ball, hinge, fixed
FEET = {
    "atlas": ["right_ankle", "left_ankle"],
    "trex": ["right_ankle", "left_ankle"],
    "dragon": ["right_wrist", "left_wrist", "right_ankle", "left_ankle"],
}
NAMES = list(TABLE1)
GAIN_SCALE = {"atlas": 0.5, "trex": 1.0, "dragon": 1.0}  # kp, kd x this (scripts/make_creature_mjcf.py)


@pytest.fixture(scope="module", params=NAMES)
def name(request):
    return request.param


@pytest.fixture(scope="module")
def character(name):
    return load_character(name)


@pytest.fixture(scope="module")
def model(character):
    return mujoco.MjModel.from_xml_path(str(character.mjcf_path))


@pytest.fixture(scope="module")
def rest(model):
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)  # qpos0: the rest pose, root at its XML height
    return data


def _name(model, kind, i):
    return mujoco.mj_id2name(model, kind, i)


def _geom_z_range(model, data, g):
    """(lowest, highest) world z of geom g, from MuJoCo's own geom poses."""
    size, rot = model.geom_size[g], data.geom_xmat[g].reshape(3, 3)
    kind = model.geom_type[g]
    if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        reach = size[0]
    elif kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        reach = abs(rot[2, 2]) * size[1] + size[0]
    elif kind == mujoco.mjtGeom.mjGEOM_BOX:
        reach = float(np.abs(rot[2]) @ size)
    else:
        raise AssertionError(f"unexpected geom type {kind}")
    z = data.geom_xpos[g, 2]
    return z - reach, z + reach


def _body_geoms(model, body):
    return [g for g in range(model.ngeom) if model.geom_bodyid[g] == body]


# ----------------------------------------------------------------------------------------------- the files


def test_xml_is_what_the_generator_writes(tmp_path):
    subprocess.run([sys.executable, str(SCRIPT), "--out-dir", str(tmp_path)], check=True, capture_output=True)
    for name in NAMES:
        fresh = (tmp_path / f"{name}.xml").read_text()
        assert fresh == (PROJECT_ROOT / "assets" / "characters" / f"{name}.xml").read_text(), name


def test_mujoco_loads_without_warnings(character):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        model = mujoco.MjModel.from_xml_path(str(character.mjcf_path))
        data = mujoco.MjData(model)
        mujoco.mj_step(model, data, nstep=10)
    assert [str(w.message) for w in caught] == []
    assert data.warning.number.sum() == 0


# ----------------------------------------------------------------------------------------------- Table 1


def test_sizes_match_table1(name, character, model):
    row = TABLE1[name]
    assert character.num_bodies == model.nbody - 1 == BODIES[name]
    articulated = [b for b in range(1, model.nbody) if model.body_jntnum[b] > 0]
    assert len(articulated) == row["links"]
    types = character.body_joint_types
    assert (types.count("ball"), types.count("hinge"), types.count("fixed")) == JOINT_COUNTS[name]
    assert character.num_dofs == model.nv == row["dof"]
    assert character.num_coords == model.nq
    assert mimic_observation_dim(character.num_bodies) == row["state"]
    assert character.action_dim == row["action"]
    assert character.kp.shape == (row["dof"] - 6,)


def test_mass_and_standing_height_match_table1(name, character, model, rest):
    row = TABLE1[name]
    assert model.body_mass[1:].sum() == pytest.approx(row["mass"], rel=0.05)
    assert character.total_mass == pytest.approx(row["mass"], rel=0.05)
    ranges = np.array([_geom_z_range(model, rest, g) for g in range(model.ngeom)])
    soles = [_geom_z_range(model, rest, g)[0]
             for f in FEET[name] for g in _body_geoms(model, character.body_index(f) + 1)]
    height = ranges[:, 1].max() - min(soles)
    assert height == pytest.approx(row["height"], rel=0.05)


def test_feet_stand_on_the_ground_and_the_rest_is_clear(name, character, model, rest):
    """The XML's root height puts every sole on z = 0; every other geom is at least 4 cm up."""
    for g in range(model.ngeom):
        low, _ = _geom_z_range(model, rest, g)
        body = _name(model, mujoco.mjtObj.mjOBJ_BODY, model.geom_bodyid[g])
        if body in FEET[name]:
            assert model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX
            assert low == pytest.approx(0.0, abs=1e-9), body
        else:
            assert low > 0.04, body


def test_centre_of_mass_is_over_the_feet(name, character, model, rest):
    """Rest-pose balance: the COM projects inside the support rectangle spanned by the sole boxes, with margin."""
    corners = []
    for f in FEET[name]:
        (g,) = _body_geoms(model, character.body_index(f) + 1)
        c, half = rest.geom_xpos[g], model.geom_size[g]
        corners += [c[:2] + half[:2] * s for s in ((-1, -1), (-1, 1), (1, -1), (1, 1))]
    corners = np.array(corners)
    com = rest.subtree_com[1, :2]
    lo, hi = corners.min(0), corners.max(0)
    assert np.all(com > lo + 0.03) and np.all(com < hi - 0.03), (com, lo, hi)


def test_left_and_right_mirror(character, model, rest):
    names = character.body_names
    for b, body in enumerate(names):
        if not body.startswith("right_"):
            continue
        other = names.index("left_" + body.removeprefix("right_"))
        assert model.body_mass[b + 1] == model.body_mass[other + 1]
        np.testing.assert_allclose(rest.xpos[b + 1] * [1, -1, 1], rest.xpos[other + 1], atol=1e-12)
        assert rest.xpos[b + 1, 1] < 0.0  # the right side is -y, as the humanoid's


def test_mirrored_hinges_move_mirrored():
    """The same angle on a right and a left hinge moves the two children as mirror images (hinge axes are
    pseudovectors: the dragon's wing axes flip x and z between the sides)."""
    model = mujoco.MjModel.from_xml_path(str(load_character("dragon").mjcf_path))
    data = mujoco.MjData(model)
    for joint in ("wing_elbow", "wing_tip", "knee"):
        data.qpos[:] = model.qpos0
        for side in ("right", "left"):
            j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"{side}_{joint}")
            data.qpos[model.jnt_qposadr[j]] = 0.7
        mujoco.mj_forward(model, data)
        tip = {s: data.xpos[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{s}_wing_tip")]
               for s in ("right", "left")}
        np.testing.assert_allclose(tip["right"] * [1, -1, 1], tip["left"], atol=1e-12)
        foot = {s: data.geom_xpos[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"{s}_ankle_geom")]
                for s in ("right", "left")}
        np.testing.assert_allclose(foot["right"] * [1, -1, 1], foot["left"], atol=1e-12)


# ----------------------------------------------------------------------------------------------- inertias


def _full_inertia(model, b):
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, model.body_iquat[b])
    rot = rot.reshape(3, 3)
    return rot @ np.diag(model.body_inertia[b]) @ rot.T


def test_inertials_equal_mujoco_solids_of_the_shapes(name, model):
    """Strip the <inertial>s and give each geom its mass from the generator's table: MuJoCo's own geom-derived
    mass, COM and inertia tensor of every body (several shapes included) equal what the generator wrote."""
    table = {b.name: b for b in GEN.CREATURES[name]().bodies}
    root = ET.fromstring((PROJECT_ROOT / "assets" / "characters" / f"{name}.xml").read_text())
    for body in root.iter("body"):
        body.remove(body.find("inertial"))
        for geom_el, geom in zip(body.findall("geom"), table[body.get("name")].geoms, strict=True):
            geom_el.set("mass", repr(geom.mass))
    from_geoms = mujoco.MjModel.from_xml_string(ET.tostring(root, encoding="unicode"))
    np.testing.assert_allclose(from_geoms.body_mass, model.body_mass, rtol=1e-12)
    np.testing.assert_allclose(from_geoms.body_ipos, model.body_ipos, atol=1e-9)
    for b in range(1, model.nbody):
        np.testing.assert_allclose(_full_inertia(from_geoms, b), _full_inertia(model, b), rtol=1e-6, atol=1e-10)


def test_atlas_torso_inertia_by_hand():
    """Torso, head and backpack boxes of the Atlas chest: parallel-axis sum about their common COM."""
    model = mujoco.MjModel.from_xml_path(str(load_character("atlas").mjcf_path))
    parts = [(55.0, (0.30, 0.44, 0.42), (0.0, 0.0, 0.27)), (6.0, (0.20, 0.18, 0.20), (0.03, 0.0, 0.62)),
             (14.0, (0.16, 0.34, 0.36), (-0.23, 0.0, 0.28))]
    mass = sum(m for m, _, _ in parts)
    com = sum(m * np.array(p) for m, _, p in parts) / mass
    inertia = np.zeros((3, 3))
    for m, (sx, sy, sz), p in parts:
        r = np.array(p) - com
        own = m / 12 * np.diag([sy**2 + sz**2, sx**2 + sz**2, sx**2 + sy**2])
        inertia += own + m * (r @ r * np.eye(3) - np.outer(r, r))
    chest = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "chest")
    assert model.body_mass[chest] == pytest.approx(75.0)
    np.testing.assert_allclose(model.body_ipos[chest], com, atol=1e-9)
    np.testing.assert_allclose(_full_inertia(model, chest), inertia, rtol=1e-7)
    assert inertia[0, 2] != 0.0  # the backpack makes it a full tensor, written as fullinertia


# ----------------------------------------------------------------------------------------------- config


def test_gains_follow_the_static_torque_rule(character, model, rest):
    """kp = tau / 0.05 rad capped at I_pitch (280 rad/s)^2, limit = 3 kp 0.05 rad, then kp x the creature's gain
    scale and kd = kp / 10, recomputed from MuJoCo's subtree masses and COMs (tau: the larger of the subtree's
    weight at its COM distance and, for leg joints, the foot's share of the rest of the body at the rest's COM
    distance)."""
    name = character.name
    feet = {character.body_index(f) + 1 for f in FEET[name]}
    total = model.body_subtreemass[1]
    whole = rest.subtree_com[1] * total
    parent = model.body_parentid
    for j, (joint, body) in enumerate(zip(character.joint_names, character.layout.body_ids)):
        b = body + 1
        below = [c for c in range(1, model.nbody) if _is_below(parent, c, b)]
        m_sub, com_sub = model.body_subtreemass[b], rest.subtree_com[b]
        joint_pos = rest.xpos[b]
        tau = m_sub * GRAVITY * np.linalg.norm(com_sub - joint_pos)
        if feet & set(below):
            m_rest = total - m_sub
            com_rest = (whole - m_sub * com_sub) / m_rest
            tau = max(tau, m_rest / len(feet) * GRAVITY * np.linalg.norm(com_rest - joint_pos))
        pitch = 0.0
        for c in below:
            d = rest.xipos[c] - joint_pos
            pitch += _full_inertia(model, c)[1, 1] + model.body_mass[c] * (d[0] ** 2 + d[2] ** 2)
        dof = character.layout.dof_start[j] - 6
        kp, kd, limit = (float(t[dof]) for t in (character.kp, character.kd, character.torque_limit))
        rule_kp = min(tau / 0.05, pitch * 280.0**2)
        assert kp == pytest.approx(GAIN_SCALE[name] * rule_kp, rel=0.006), joint
        assert kd == pytest.approx(kp / 10, rel=0.006), joint
        assert limit == pytest.approx(3 * 0.05 * rule_kp, rel=0.006), joint  # 3 tau unless kp is capped
        assert limit <= 3 * tau * 1.006, joint


def _is_below(parent, c, b) -> bool:
    while c > 0:
        if c == b:
            return True
        c = parent[c]
    return False


def test_hinge_limits_are_the_mjcf_ranges(character, model):
    for j, (joint, kind) in enumerate(zip(character.joint_names, character.joint_types)):
        if kind != "hinge":
            continue
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint)
        lo, hi = model.jnt_range[jid]
        assert model.jnt_limited[jid] and lo <= 0.0 <= hi and lo < hi, joint  # the rest pose is reachable
        assert character.joint_limits[j].tolist() == pytest.approx([lo, hi]), joint


def test_end_effectors_and_fall_bodies(name, character):
    fall = {character.body_names[i] for i in character.fall_contact_body_ids}
    assert fall == set(character.body_names) - set(FEET[name])
    ee = [character.body_names[i] for i in character.end_effector_ids]
    assert set(FEET[name]) <= set(ee)
    for skill in character.skills:  # every configured skill names a clip file that exists
        assert character.skill_clip_path(skill).is_file(), skill


@pytest.mark.parametrize("name", ["trex", "dragon"])
def test_creature_clip_layout_is_the_mjcf_joint_list(name):
    character = load_character(name)
    layout = CLIP_LAYOUTS[character.clip_layout]
    assert character.clip_layout == name and layout.up_axis == "z"
    assert layout.joint_names == character.joint_names
    assert layout.joint_types == character.joint_types
    assert character.clip_joint_map == {n: j for j, n in enumerate(character.joint_names)}
    # A two-frame z-up clip in that layout is read without axis conversion.
    n_ball, n_hinge = character.joint_types.count("ball"), character.joint_types.count("hinge")
    assert layout.width == 8 + 4 * n_ball + n_hinge
    half = math.sqrt(0.5)
    frame = [1 / 30, 0.1, 0.2, 1.0, half, 0.0, 0.0, half]  # root yawed 90 deg about z (wxyz)
    for kind in character.joint_types:
        frame += [1.0, 0.0, 0.0, 0.0] if kind == "ball" else [0.25]
    clip = parse_clip(json.dumps({"Loop": "wrap", "Frames": [frame, frame]}), layout, name=name)
    np.testing.assert_allclose(clip.root_pos[0], [0.1, 0.2, 1.0])
    np.testing.assert_allclose(clip.root_rot[0], [0.0, 0.0, half, half])
    assert clip.joint_names == character.joint_names
    np.testing.assert_allclose(clip.hinge_angle[0], [0.25] * n_hinge)


def test_atlas_plays_humanoid_clips_without_the_neck():
    atlas = load_character("atlas")
    assert atlas.clip_layout == "humanoid3d"
    assert set(atlas.clip_joint_map) == set(HUMANOID3D_LAYOUT.joint_names) - {"neck"}
    humanoid = load_character("humanoid")
    for clip_joint, j in atlas.clip_joint_map.items():
        assert atlas.joint_names[j] == clip_joint
        assert atlas.joint_types[j] == humanoid.joint_types[humanoid.joint_index(clip_joint)]
    # Same hinge axes as the humanoid, so a clip's knee and elbow angles bend Atlas the same way.
    for joint in ("right_knee", "left_elbow"):
        torch.testing.assert_close(atlas.joint_axes[atlas.joint_index(joint)],
                                   humanoid.joint_axes[humanoid.joint_index(joint)])


def test_config_files_name_their_mjcf():
    for name in NAMES:
        cfg = OmegaConf.load(CONF_DIR / "character" / f"{name}.yaml")
        assert cfg.name == name and cfg.mjcf == f"assets/characters/{name}.xml"


# ----------------------------------------------------------------------------------------------- Newton


def test_newton_loads_without_complaints(character, model, capfd, caplog):
    import warp as wp

    import newton

    wp.init()
    capfd.readouterr()
    caplog.clear()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        builder = newton.ModelBuilder()
        newton.solvers.SolverMuJoCo.register_custom_attributes(builder)
        builder.add_mjcf(str(character.mjcf_path))
        newton_model = builder.finalize(device="cpu")
    printed = capfd.readouterr()
    lines = [ln for ln in (printed.out + printed.err).splitlines() if ln.strip() and not ln.startswith("Module ")]
    complaints = [ln for ln in lines if re.search(r"warn|inertia|joint|mass", ln, re.IGNORECASE)]
    complaints += [r.getMessage() for r in caplog.records if r.levelno >= logging.WARNING]
    assert complaints + [str(w.message) for w in caught] == []
    assert newton_model.body_count == character.num_bodies
    assert tuple(label.rsplit("/", 1)[-1] for label in builder.body_label) == character.body_names
    assert (newton_model.joint_coord_count, newton_model.joint_dof_count) == (character.num_coords, character.num_dofs)
    np.testing.assert_allclose(newton_model.body_mass.numpy(), model.body_mass[1:], rtol=1e-6)
    np.testing.assert_allclose(newton_model.body_com.numpy(), model.body_ipos[1:], atol=1e-6)
    inertia = newton_model.body_inertia.numpy()
    for b in range(1, model.nbody):
        np.testing.assert_allclose(inertia[b - 1], _full_inertia(model, b), rtol=1e-5, atol=1e-7)


def test_stands_under_pd_holding_the_rest_pose(character):
    """Newton + MuJoCo at the default 240 Hz / 8 substeps, 1 s: PD targets = the rest pose, started at rest at the
    MJCF's standing height. The character stays up and upright, and only its feet touch the ground."""
    from mimic.envs.sim import Simulator

    sim = Simulator(character, EnvCfg(num_envs=1))
    start = sim.get_state().clone()
    sim.reset_envs(torch.tensor([0]), start.joint_q, torch.zeros_like(start.joint_qd))
    sim.set_targets(start.joint_q[:, 7:])
    feet = {character.body_index(f) for f in FEET[character.name]}
    t0 = time.perf_counter()
    touched = set()
    for _ in range(30):  # 1 s at 30 Hz
        sim.step()
        touched |= set(torch.nonzero(sim.ground_contacts()[0]).flatten().tolist())
    elapsed = time.perf_counter() - t0
    state = sim.get_state()
    assert state.is_finite().all()
    assert state.root_pos[0, 2] > 0.7 * start.root_pos[0, 2]
    assert quat_angle(state.root_rot[0]).item() < 0.2  # upright, not merely high
    assert {character.body_names[b] for b in touched - feet} == set()
    assert touched == feet  # every foot carries weight
    assert elapsed < 20.0


def test_random_targets_stay_finite(character):
    """8 characters, 2 s of random PD targets within the joint limits (new ones every policy step): the light
    distal links must not spin up until MuJoCo diverges (what the kp cap, the torque limits that follow it and the
    armature are for)."""
    from mimic.envs.sim import Simulator
    from mimic.motion.rotations import quat_from_rotvec

    n = 8
    sim = Simulator(character, EnvCfg(num_envs=n))
    rest_q = sim.get_state().joint_q[:, 7:].clone()
    generator = torch.Generator().manual_seed(0)
    fastest = 0.0
    for _ in range(60):
        targets = rest_q.clone()
        for j, kind in enumerate(character.joint_types):
            c = character.layout.coord_start[j] - 7
            lo, hi = character.joint_limits[j].tolist()
            if kind == "ball":
                targets[:, c : c + 4] = quat_from_rotvec(torch.randn(n, 3, generator=generator) * (hi - lo) / 3.5)
            else:
                targets[:, c] = lo + (hi - lo) * torch.rand(n, generator=generator)
        sim.set_targets(targets)
        sim.step()
        state = sim.get_state()
        assert state.is_finite().all()
        fastest = max(fastest, state.joint_qd[:, 6:].abs().max().item())
    assert fastest < 300.0
