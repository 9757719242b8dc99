"""The DeepMimic humanoid asset (assets/characters/humanoid.xml), its config and mimic.envs.character."""

from __future__ import annotations

import copy
import logging
import math
import re
import subprocess
import sys
import warnings
from xml.etree import ElementTree as ET

import mujoco
import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

from mimic import CONF_DIR, PROJECT_ROOT
from mimic.envs.character import load_character
from mimic.envs.observations import mimic_observation_dim

HUMANOID_BODIES = (
    "root", "chest", "neck",
    "right_shoulder", "right_elbow", "right_wrist",
    "left_shoulder", "left_elbow", "left_wrist",
    "right_hip", "right_knee", "right_ankle",
    "left_hip", "left_knee", "left_ankle",
)  # fmt: skip


@pytest.fixture(scope="module")
def humanoid():
    return load_character("humanoid")


@pytest.fixture(scope="module")
def mj_model(humanoid):
    return mujoco.MjModel.from_xml_path(str(humanoid.mjcf_path))


@pytest.fixture()
def humanoid_cfg():
    return OmegaConf.to_container(OmegaConf.load(CONF_DIR / "character" / "humanoid.yaml"))


def _geom_id(model, name):
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name)


# ----------------------------------------------------------------------------------------------- the MJCF


def test_xml_is_what_the_generator_writes(humanoid, tmp_path):
    out = tmp_path / "humanoid.xml"
    subprocess.run([sys.executable, str(PROJECT_ROOT / "scripts" / "make_humanoid_mjcf.py"), "--out", str(out)],
                   check=True, capture_output=True)
    assert out.read_text() == humanoid.mjcf_path.read_text()


def test_mujoco_loads_without_warnings(humanoid):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        model = mujoco.MjModel.from_xml_path(str(humanoid.mjcf_path))
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
    assert [str(w.message) for w in caught] == []
    assert data.warning.number.sum() == 0


def test_mujoco_structure(mj_model):
    names = tuple(mujoco.mj_id2name(mj_model, mujoco.mjtObj.mjOBJ_BODY, b) for b in range(1, mj_model.nbody))
    assert names == HUMANOID_BODIES
    assert (mj_model.nq, mj_model.nv) == (43, 34)
    articulated = [b for b in range(1, mj_model.nbody) if mj_model.body_jntnum[b] > 0]
    assert len(articulated) == 13  # the two wrists are welded
    assert mj_model.body_mass[1:].sum() == pytest.approx(45.0, abs=0.5)


def test_inertias_equal_mujoco_solids_of_the_collision_shapes(humanoid, mj_model):
    """Strip the explicit <inertial>s and give each geom its body's mass: MuJoCo's own geom-derived mass,
    COM and inertia must equal what the generator wrote."""
    root = ET.parse(humanoid.mjcf_path).getroot()
    for body in root.iter("body"):
        inertial = body.find("inertial")
        body.find("geom").set("mass", inertial.get("mass"))
        body.remove(inertial)
    from_geoms = mujoco.MjModel.from_xml_string(ET.tostring(root, encoding="unicode"))
    np.testing.assert_allclose(from_geoms.body_mass, mj_model.body_mass, atol=1e-9)
    np.testing.assert_allclose(from_geoms.body_ipos, mj_model.body_ipos, atol=1e-9)
    np.testing.assert_allclose(from_geoms.body_inertia, mj_model.body_inertia, rtol=1e-6, atol=1e-12)


def test_hip_capsule_inertia_by_hand(mj_model):
    # r .055, cylinder .30, 4.5 kg: split mass by volume, hemispheres with the parallel-axis term.
    r, length, m = 0.055, 0.30, 4.5
    v_cyl, v_sph = math.pi * r * r * length, 4 / 3 * math.pi * r**3
    m_cyl, m_sph = m * v_cyl / (v_cyl + v_sph), m * v_sph / (v_cyl + v_sph)
    h = length / 2
    i_axial = m_cyl * r * r / 2 + m_sph * 2 / 5 * r * r
    i_trans = m_cyl * (r * r / 4 + length**2 / 12) + 2 * (m_sph / 2) * (83 / 320 * r * r + (h + 3 * r / 8) ** 2)
    body = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_BODY, "right_hip")
    np.testing.assert_allclose(mj_model.body_inertia[body], [i_trans, i_trans, i_axial], rtol=1e-7)


def test_tpose_height_and_feet_on_the_ground(mj_model):
    data = mujoco.MjData(mj_model)
    mujoco.mj_forward(mj_model, data)  # qpos0: root at its XML height, every joint at identity
    neck = _geom_id(mj_model, "neck_geom")
    head_top = data.geom_xpos[neck, 2] + mj_model.geom_size[neck, 0]
    soles = []
    for side in ("right", "left"):
        g = _geom_id(mj_model, f"{side}_ankle_geom")
        half = mj_model.geom_size[g]
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
        world = data.geom_xpos[g] + corners @ data.geom_xmat[g].reshape(3, 3).T
        soles.append(world[:, 2].min())
    assert head_top - min(soles) == pytest.approx(1.62, abs=0.03)
    root = data.xpos[1, 2]
    assert head_top - root == pytest.approx(0.7375, abs=1e-4)
    assert root - min(soles) == pytest.approx(0.8814, abs=1e-4)
    assert soles == pytest.approx([0.0, 0.0], abs=1e-6)  # the XML's root height stands it on z = 0


def test_right_side_is_minus_y(mj_model):
    data = mujoco.MjData(mj_model)
    mujoco.mj_forward(mj_model, data)
    body = {n: i + 1 for i, n in enumerate(HUMANOID_BODIES)}
    assert data.xpos[body["right_hip"], 1] == pytest.approx(-0.084887)
    assert data.xpos[body["right_wrist"], 1] < -0.18 < 0.18 < data.xpos[body["left_wrist"], 1]


@pytest.mark.parametrize(
    ("joint", "angle", "child", "sign"),
    [("right_knee", -math.pi / 2, "right_ankle", -1.0), ("left_elbow", math.pi / 2, "left_wrist", +1.0)],
)
def test_hinge_angles_bend_as_in_deepmimic(mj_model, joint, angle, child, sign):
    """A DeepMimic knee angle < 0 folds the shin backwards (-x); an elbow angle > 0 brings the forearm forward."""
    data = mujoco.MjData(mj_model)
    j = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_JOINT, joint)
    data.qpos[mj_model.jnt_qposadr[j]] = angle
    mujoco.mj_forward(mj_model, data)
    parent = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_BODY, joint)
    c = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_BODY, child)
    bone = -mj_model.body_pos[c, 2]
    np.testing.assert_allclose(data.xpos[c] - data.xpos[parent], [sign * bone, 0.0, 0.0], atol=1e-9)


def test_characters_touch_only_the_ground(humanoid):
    """Two copies at the same spot plus a floor with the simulator's bits (contype 1, conaffinity 2): every
    contact is with the floor, and the copies move identically, so they never touched each other."""
    spec = mujoco.MjSpec.from_file(str(humanoid.mjcf_path))
    other = mujoco.MjSpec.from_file(str(humanoid.mjcf_path))
    spec.worldbody.add_frame().attach_body(other.body("root"), "copy_", "")
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[5, 5, 0.1], contype=1,
                            conaffinity=2)
    model = spec.compile()
    data = mujoco.MjData(model)
    floor = _geom_id(model, "floor")
    seen = 0
    for _ in range(300):  # 0.6 s: the passive body collapses onto the floor
        mujoco.mj_step(model, data)
        contacts = data.contact[: data.ncon]
        assert all(floor in (c.geom1, c.geom2) for c in contacts)
        seen += data.ncon
    assert seen > 0
    np.testing.assert_allclose(data.qpos[:43], data.qpos[43:], atol=1e-9)
    assert np.allclose(model.geom_friction[model.geom_bodyid > 0, 0], 0.9)


def _newton_humanoid(path, capfd, caplog):
    """Load an MJCF into Newton, returning every complaint: Python warnings, log records of WARNING or above
    (Newton's importer uses both) and printed lines that look like warnings."""
    import warp as wp

    import newton

    wp.init()  # warp's own start-up banner (e.g. "no CUDA driver") is not about our file
    capfd.readouterr()
    caplog.clear()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        builder = newton.ModelBuilder()
        newton.solvers.SolverMuJoCo.register_custom_attributes(builder)
        builder.add_mjcf(str(path))
        model = builder.finalize(device="cpu")
    printed = capfd.readouterr()
    # warp reports each kernel module it loads ("Module ... load on device ..."); anything else is a complaint
    lines = [ln for ln in (printed.out + printed.err).splitlines() if ln.strip() and not ln.startswith("Module ")]
    complaints = [ln for ln in lines if re.search(r"warn|inertia|joint|mass", ln, re.IGNORECASE)]
    logged = [r.getMessage() for r in caplog.records if r.levelno >= logging.WARNING]
    return newton, builder, model, [str(w.message) for w in caught] + logged + complaints


def test_newton_loads_the_humanoid_as_is(humanoid, capfd, caplog):
    newton, builder, model, complaints = _newton_humanoid(humanoid.mjcf_path, capfd, caplog)
    assert complaints == []
    assert model.body_count == 15  # the fixed wrists are not collapsed
    assert tuple(label.rsplit("/", 1)[-1] for label in builder.body_label) == HUMANOID_BODIES
    jt = newton.JointType
    expected = [jt.FREE] + [
        {"ball": jt.BALL, "hinge": jt.REVOLUTE, "fixed": jt.FIXED}[t] for t in humanoid.body_joint_types[1:]
    ]
    assert [int(t) for t in builder.joint_type] == [int(t) for t in expected]
    types = [int(t) for t in builder.joint_type]
    assert (types.count(int(jt.BALL)), types.count(int(jt.REVOLUTE)), types.count(int(jt.FIXED))) == (8, 4, 2)
    assert (model.joint_coord_count, model.joint_dof_count) == (43, 34)
    assert float(model.body_mass.numpy().sum()) == pytest.approx(45.0, abs=0.5)
    np.testing.assert_allclose(model.body_mass.numpy(), humanoid.body_masses.numpy(), rtol=1e-6)
    np.testing.assert_allclose(model.body_com.numpy(), humanoid.body_coms.numpy(), atol=1e-6)
    # hinge axes (0,-1,0) and the DeepMimic ranges come through, in radians
    dof = model.joint_qd_start.numpy()
    for name in ("right_knee", "right_elbow"):
        d = dof[humanoid.layout.body_ids[humanoid.joint_index(name)]]
        np.testing.assert_allclose(model.joint_axis.numpy()[d], [0.0, -1.0, 0.0])
        lo, hi = model.joint_limit_lower.numpy()[d], model.joint_limit_upper.numpy()[d]
        assert (lo, hi) == pytest.approx((-3.14, 0.0) if name == "right_knee" else (0.0, 3.14))
    # Newton's DoF order is the Character's: kp[k] belongs to joint_qd[6 + k]
    starts = [int(dof[b]) for b in humanoid.layout.body_ids]
    assert starts == list(humanoid.layout.dof_start)
    coord = model.joint_q_start.numpy()
    assert [int(coord[b]) for b in humanoid.layout.body_ids] == list(humanoid.layout.coord_start)


def test_newton_complaint_check_catches_a_doctored_file(humanoid, capfd, caplog, tmp_path):
    """The check above is live: an invalid joint attribute in an otherwise identical file is reported."""
    xml = humanoid.mjcf_path.read_text()
    knee = '<joint name="right_knee" type="hinge"'
    bad = xml.replace(knee, knee.replace(' type=', ' solreflimit="0.02 -1" type='))
    assert bad != xml
    path = tmp_path / "humanoid_bad.xml"
    path.write_text(bad)
    *_, complaints = _newton_humanoid(path, capfd, caplog)
    assert any("right_knee" in c for c in complaints)


def test_newton_mujoco_solver_keeps_the_collision_bits(humanoid):
    import newton

    from mimic.envs.sim.newton_adapter import mujoco_model

    builder = newton.ModelBuilder()
    newton.solvers.SolverMuJoCo.register_custom_attributes(builder)
    builder.add_mjcf(str(humanoid.mjcf_path))
    solver = newton.solvers.SolverMuJoCo(builder.finalize(device="cpu"), use_mujoco_cpu=True,
                                         separate_worlds=False)
    mj = mujoco_model(solver)
    assert mj.ngeom == 15
    assert set(mj.geom_contype.tolist()) == {2} and set(mj.geom_conaffinity.tolist()) == {1}
    assert mj.body_mass.sum() == pytest.approx(45.0, abs=1e-4)


# ------------------------------------------------------------------------------------------ the Character


def test_character_sizes(humanoid):
    assert humanoid.body_names == HUMANOID_BODIES
    assert humanoid.num_bodies == 15
    assert humanoid.mjcf_path.is_absolute() and humanoid.mjcf_path.is_file()
    assert humanoid.num_coords == 43
    assert humanoid.num_dofs == 34
    assert humanoid.action_dim == 36
    assert mimic_observation_dim(humanoid.num_bodies) == 197
    assert humanoid.total_mass == pytest.approx(45.0, abs=0.5)
    assert humanoid.joint_types.count("ball") == 8 and humanoid.joint_types.count("hinge") == 4
    assert len(humanoid.joint_names) == 12 and "right_wrist" not in humanoid.joint_names


def test_character_tree(humanoid):
    parents = dict(zip(humanoid.body_names, humanoid.body_parents))
    name = humanoid.body_names
    assert parents["root"] == -1
    assert name[parents["neck"]] == "chest"
    assert name[parents["left_shoulder"]] == "chest"
    assert name[parents["right_wrist"]] == "right_elbow"
    assert name[parents["left_hip"]] == "root"
    assert humanoid.body_joint_types[humanoid.body_index("right_wrist")] == "fixed"
    np.testing.assert_allclose(humanoid.body_offsets[humanoid.body_index("right_shoulder")],
                               [-0.02405, -0.18311, 0.2435], atol=1e-6)
    np.testing.assert_allclose(humanoid.body_coms[humanoid.body_index("left_ankle")], [0.045, 0.0, -0.0225],
                               atol=1e-6)
    knee = humanoid.joint_index("left_knee")
    np.testing.assert_allclose(humanoid.joint_axes[knee], [0.0, -1.0, 0.0])
    np.testing.assert_allclose(humanoid.joint_axes[humanoid.joint_index("chest")], [0.0, 0.0, 0.0])


def test_character_per_dof_gains(humanoid):
    assert humanoid.kp.shape == humanoid.kd.shape == humanoid.torque_limit.shape == (28,)
    # MJCF order chest(3) neck(3) r_shoulder(3) r_elbow(1) ...; DoF index k is joint_qd index 6 + k
    chest, neck, r_shoulder = slice(0, 3), slice(3, 6), slice(6, 9)
    assert humanoid.kp[chest].tolist() == [1000.0] * 3 and humanoid.kd[neck].tolist() == [10.0] * 3
    r_elbow = humanoid.layout.dof_start[humanoid.joint_index("right_elbow")] - 6
    assert r_elbow == 9
    assert (humanoid.kp[r_elbow], humanoid.kd[r_elbow], humanoid.torque_limit[r_elbow]) == (300.0, 30.0, 60.0)
    assert humanoid.torque_limit[r_shoulder].tolist() == [100.0] * 3
    l_knee = humanoid.layout.dof_start[humanoid.joint_index("left_knee")] - 6
    assert (humanoid.kp[l_knee], humanoid.torque_limit[l_knee]) == (500.0, 150.0)
    l_ankle = humanoid.layout.dof_start[humanoid.joint_index("left_ankle")] - 6
    assert l_ankle == 25 and humanoid.torque_limit[l_ankle:].tolist() == [90.0] * 3
    # actions share joint_q[:, 7:]'s layout: left ankle, a ball, is the last 4 entries
    assert humanoid.layout.coord_start[-1] - 7 + 4 == humanoid.action_dim


def test_action_scales_match_the_port(humanoid):
    # The port's theta scales 0.5/(hi-lo) and bound centres (hi+lo)/2 for chest, hip, left shoulder, knee
    lim = humanoid.joint_limits
    scale = 0.5 / (lim[:, 1] - lim[:, 0])
    mid = lim.mean(dim=1)
    j = humanoid.joint_index
    assert scale[j("chest")].item() == pytest.approx(0.20833333, rel=1e-5)
    assert scale[j("right_hip")].item() == pytest.approx(0.12077295, rel=1e-5)
    assert mid[j("right_hip")].item() == pytest.approx(0.5, abs=1e-6)  # bounds [-7.78, 8.78]
    assert scale[j("left_shoulder")].item() == pytest.approx(0.10775862, rel=1e-5)
    assert mid[j("left_shoulder")].item() == pytest.approx(0.82, abs=1e-6)  # bounds [-8.46, 10.1]
    assert scale[j("right_shoulder")].item() == pytest.approx(0.07961783, rel=1e-5)
    assert mid[j("left_knee")].item() == pytest.approx(-1.57, abs=1e-6)


def test_character_bodies_and_clip_map(humanoid):
    ee = [humanoid.body_names[i] for i in humanoid.end_effector_ids]
    assert ee == ["right_ankle", "left_ankle", "right_wrist", "left_wrist"]
    fall = {humanoid.body_names[i] for i in humanoid.fall_contact_body_ids}
    assert fall == set(HUMANOID_BODIES) - {"right_ankle", "left_ankle"}
    assert len(humanoid.clip_joint_map) == 12
    for clip_joint, j in humanoid.clip_joint_map.items():
        assert humanoid.joint_names[j] == clip_joint


def test_skills_resolve_to_clip_files(humanoid):
    assert humanoid.skill_clip("walk") == "walk"
    assert humanoid.skill_clip_path("walk").name == "humanoid3d_walk.txt"
    assert humanoid.skill_clip_path("turn_left0").parts[-2:] == ("walker", "turn_left0.txt")
    for skill in humanoid.skills:
        assert humanoid.skill_clip_path(skill).is_file()
    with pytest.raises(ValueError, match=r"no skill 'moonwalk'.*backflip.*walk"):
        humanoid.skill_clip("moonwalk")


def test_load_from_composed_config(humanoid_cfg):
    character = load_character(OmegaConf.create(humanoid_cfg))
    assert character.num_dofs == 34 and character.name == "humanoid"
    cfg = copy.deepcopy(humanoid_cfg)
    cfg["joints"]["chest"]["kp"] = 123.0
    assert load_character(cfg).kp[:3].tolist() == [123.0] * 3


def test_unknown_character_lists_available():
    with pytest.raises(ValueError, match=r"unknown character 'robot'.*humanoid"):
        load_character("robot")


def _bad(cfg, edit):
    cfg = copy.deepcopy(cfg)
    edit(cfg)
    return cfg


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda c: c["joints"].pop("neck"), r"joints\.neck: missing gains"),
        (lambda c: c["joints"]["chest"].pop("kd"), r"joints\.chest\.kd: missing"),
        (lambda c: c["joints"].update(tail={"kp": 1, "kd": 1, "torque_limit": 1, "limits": [-1, 1]}),
         r"joints\.tail: not an actuated joint of the MJCF"),
        (lambda c: c["joints"].update(right_wrist={"kp": 1, "kd": 1, "torque_limit": 1, "limits": [-1, 1]}),
         r"joints\.right_wrist: not an actuated joint"),
        (lambda c: c["joints"]["neck"].update(limits=[1.0, -1.0]), r"joints\.neck\.limits"),
        (lambda c: c["end_effectors"].append("right_hand"), r"end_effectors: 'right_hand' is not a body"),
        (lambda c: c["fall_contact_bodies"].append("head"), r"fall_contact_bodies: 'head' is not a body"),
        (lambda c: c["clip_joints"].update(neck="head"), r"clip_joints\.neck: maps to 'head'"),
        (lambda c: c["clip_joints"].update(tail="chest"), r"clip_joints\.tail: not a joint of clip layout"),
        (lambda c: c["clip_joints"].update(right_knee="right_hip"), r"clip_joints\.right_knee: .*hinge"),
        (lambda c: c["clip_joints"].update(neck="chest"), r"clip_joints\.neck: 'chest' is already driven"),
        (lambda c: c.update(clip_layout="bvh_cmu"), r"clip_layout: unknown layout 'bvh_cmu'.*humanoid3d"),
        (lambda c: c.pop("skills"), r"character\.skills: missing"),
        (lambda c: c["joints"]["neck"].update(kp=-1),
         r"character\.joints\.neck\.kp=-1\.0 is not allowed: must be >= 0"),
        (lambda c: c["joints"]["neck"].update(stiffness=1),
         r"character\.joints\.neck\.stiffness: Key 'stiffness' not in 'JointCfg'"),
        (lambda c: c.update(armature="light"), r"character\.armature: .*Float"),
        (lambda c: c["reward_joint_weights"].pop("root"),
         r"reward_joint_weights: must name 'root'.*missing \['root'\]"),
        (lambda c: c["reward_joint_weights"].update(right_wrist=0.0),
         r"reward_joint_weights: .*unknown \['right_wrist'\]"),
        (lambda c: c["reward_joint_weights"].update(root=1.0), r"reward_joint_weights: weights must sum to 1 \(divide"),
        (lambda c: c["reward_joint_weights"].update(neck=-0.0625, chest=0.229167),
         r"reward_joint_weights: weights must be >= 0"),
        (lambda c: c["reward_joint_weights"].update(neck="heavy"), r"character\.reward_joint_weights\.neck: .*Float"),
    ],
)
def test_bad_configs_name_the_key(humanoid_cfg, edit, message):
    with pytest.raises(ValueError, match=message):
        load_character(_bad(humanoid_cfg, edit))


def test_reward_joint_weights_are_the_yamls_or_uniform(humanoid, humanoid_cfg):
    """As written when the yaml gives them (the release's DiffWeights / 4.8), root first then MJCF order; without
    them the root and every joint weigh alike, summing to 1."""
    assert list(humanoid.reward_joint_weights) == ["root", *humanoid.joint_names]
    assert humanoid.reward_joint_weights["root"] == 0.208333 and humanoid.reward_joint_weights["neck"] == 0.0625
    uniform = load_character(_bad(humanoid_cfg, lambda c: c.pop("reward_joint_weights"))).reward_joint_weights
    assert list(uniform) == ["root", *humanoid.joint_names]
    assert set(uniform.values()) == {1.0 / 13} and sum(uniform.values()) == pytest.approx(1.0)


def test_missing_mjcf_file(humanoid_cfg):
    with pytest.raises(FileNotFoundError, match=r"mjcf: file not found"):
        load_character(_bad(humanoid_cfg, lambda c: c.update(mjcf="assets/characters/nobody.xml")))


def test_tensors_are_float32_cpu(humanoid):
    for t in (humanoid.kp, humanoid.kd, humanoid.torque_limit, humanoid.joint_limits, humanoid.joint_axes,
              humanoid.body_masses, humanoid.body_coms, humanoid.body_offsets):
        assert t.dtype == torch.float32 and t.device.type == "cpu"
