"""Retargeting humanoid clips onto Atlas: mimic.authoring.retarget, scripts/retarget_clips.py and the clips it wrote
(assets/motions/atlas_{walk,run,backflip}.txt, Atlas's skills)."""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pytest
import torch

from mimic import ASSETS_DIR
from mimic.authoring.retarget import (
    RetargetError,
    RetargetSettings,
    box_sole_points,
    check_compatible,
    clamp_ball_angles,
    detect_contacts,
    floor_offset,
    format_clip,
    gaussian_smooth,
    hip_center_offset,
    interpolate_gaps,
    leg_length,
    load_kinematics,
    lowest_sole,
    retarget_clip,
    scale_root_path,
    sole_positions,
)
from mimic.commands import retarget_clips as SCRIPT
from mimic.envs.character import load_character
from mimic.envs.factory import build_library, make_env
from mimic.motion import rotations as rot
from mimic.motion.clip import HUMANOID3D_LAYOUT, load_clip, parse_clip
from mimic.motion.clip_files import skill_clip_files
from mimic.motion.library import frames_joint_q
from mimic.motion.skeleton import Skeleton
from tests.env_config import compose_config

FEET = ("right_ankle", "left_ankle")
HIPS = ("right_hip", "left_hip")
SKILLS = {"walk": "atlas_walk", "run": "atlas_run", "backflip": "atlas_backflip"}
# Hand-computed from the MJCFs: hip -> knee -> ankle -> underside of the foot box.
HUMANOID_LEG = 0.421546 + 0.40987 + (0.0225 + 0.0275)
ATLAS_LEG = 0.42 + 0.42 + (0.05 + 0.04)
WALK_CYCLE_ADVANCE = 1.23859  # m, root x of the source walk's last frame minus its first


@pytest.fixture(scope="module")
def source():
    return load_kinematics(load_character("humanoid").mjcf_path, FEET)


@pytest.fixture(scope="module")
def target():
    return load_kinematics(load_character("atlas").mjcf_path, FEET)


@pytest.fixture(scope="module")
def atlas():
    return load_character("atlas")


@pytest.fixture(scope="module")
def fresh(tmp_path_factory):
    """{skill: (written path, RetargetResult)} of a fresh run of the script into a temporary folder."""
    out = tmp_path_factory.mktemp("clips")
    results = SCRIPT.retarget_all("atlas", out)
    by_stem = {path.stem: (path, result) for path, result in results}
    return {skill: by_stem[stem] for skill, stem in SKILLS.items()}


@pytest.fixture(scope="module")
def libraries(atlas):
    """{skill: MotionLibrary} of Atlas's configured skills, built as the env factory builds them."""
    return {skill: build_library(atlas, skill_clip_files({"name": skill}, atlas.skills, atlas.clip_layout, atlas.name),
                                 "cpu") for skill in SKILLS}


def _sole_heights(library, target, times: torch.Tensor) -> torch.Tensor:
    ref = library.sample(torch.zeros(times.shape[0], dtype=torch.long), times)
    return lowest_sole(sole_positions(ref.body_pos.double(), ref.body_rot.double(), target.foot_ids,
                                      target.sole_points))[0]


# ---------------------------------------------------------------------------------------------------------
# Pure functions against hand-computed values


def test_leg_lengths_and_hip_centres_from_the_mjcfs(source, target):
    assert leg_length(source, HIPS) == pytest.approx(HUMANOID_LEG, abs=1e-6)
    assert leg_length(target, HIPS) == pytest.approx(ATLAS_LEG, abs=1e-6)
    assert hip_center_offset(source.skeleton, HIPS).tolist() == pytest.approx([0.0, 0.0, 0.0], abs=1e-7)
    assert hip_center_offset(target.skeleton, HIPS).tolist() == pytest.approx([0.0, 0.0, -0.05], abs=1e-7)
    assert target.hinge_range == {"right_elbow": (0.0, 2.36), "left_elbow": (0.0, 2.36),
                                  "right_knee": (-2.36, 0.0), "left_knee": (-2.36, 0.0)}
    assert target.ball_range == {}


def test_box_sole_points_are_the_corners_of_a_rotated_box():
    xml = """<mujoco><worldbody><body name="foot" pos="0 0 1"><freejoint/>
             <geom type="box" size="0.2 0.1 0.05" pos="0.1 0 -0.05" quat="0.70710678 0 0 0.70710678"/>
             <geom type="sphere" size="0.3"/></body></worldbody></mujoco>"""
    pts = box_sole_points(mujoco.MjModel.from_xml_string(xml), "foot")
    # 90 deg about z swaps the box's x and y extents; the sphere is no sole.
    expected = {(0.1 + sx * 0.1, sy * 0.2, -0.05 + sz * 0.05) for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)}
    assert pts.shape == (8, 3)
    assert {tuple(np.round(p, 9) + 0.0) for p in pts} == {tuple(np.round(e, 9) + 0.0) for e in expected}
    with pytest.raises(RetargetError, match="no box geom"):
        box_sole_points(mujoco.MjModel.from_xml_string(xml.replace('type="box"', 'type="capsule"')), "foot")


def _leg_skeleton(knee_axis="0 -1 0", knee_quat="1 0 0 0") -> Skeleton:
    xml = f"""<mujoco><worldbody><body name="root"><freejoint/><geom size="0.1"/>
              <body name="knee" pos="0 0 -0.4" quat="{knee_quat}"><joint name="knee" type="hinge" axis="{knee_axis}"/>
              <geom size="0.05"/></body></body></worldbody></mujoco>"""
    return Skeleton.from_mujoco(mujoco.MjModel.from_xml_string(xml))


def test_check_compatible_needs_identity_rest_frames_and_equal_hinge_axes():
    base = _leg_skeleton()
    check_compatible(base, _leg_skeleton(), [("knee", "knee")])
    with pytest.raises(RetargetError, match="axis"):
        check_compatible(base, _leg_skeleton(knee_axis="0 1 0"), [("knee", "knee")])
    with pytest.raises(RetargetError, match="rotated rest frame"):
        check_compatible(base, _leg_skeleton(knee_quat="0.70710678 0 0 0.70710678"), [("knee", "knee")])


def test_the_humanoid_and_atlas_joints_are_copy_compatible(source, target, atlas):
    pairs = [(j, j) for j in SCRIPT.body_joint_map(atlas).values()]
    check_compatible(source.skeleton, target.skeleton, pairs)  # raises if not


def test_scale_root_path_scales_the_hip_centre():
    root_pos = torch.tensor([[1.0, 2.0, 0.9], [0.0, 0.0, 1.0]], dtype=torch.float64)
    pitch = rot.quat_from_axis_angle(torch.tensor([0.0, 1.0, 0.0], dtype=torch.float64),
                                     torch.tensor(math.pi / 2, dtype=torch.float64))
    root_rot = torch.stack([rot.quat_identity(dtype=torch.float64), pitch])
    out = scale_root_path(root_pos, root_rot, torch.zeros(3, dtype=torch.float64),
                          torch.tensor([0.0, 0.0, -0.05], dtype=torch.float64), 2.0)
    # Upright: hip centre (1, 2, 0.9) -> (2, 4, 1.8), root 5 cm above it. Pitched 90 deg about +y the root's
    # -z axis points along -x, so the root sits 5 cm in +x of the scaled hip centre (0, 0, 2).
    expected = torch.tensor([[2.0, 4.0, 1.85], [0.05, 0.0, 2.0]], dtype=torch.float64)
    torch.testing.assert_close(out, expected, atol=1e-12, rtol=0.0)


def test_clamp_ball_angles_caps_the_angle_and_keeps_axis_and_sign():
    z = torch.tensor([0.0, 0.0, 1.0], dtype=torch.float64)
    big = rot.quat_from_axis_angle(z, torch.tensor(1.0, dtype=torch.float64))
    small = rot.quat_from_axis_angle(z, torch.tensor(0.3, dtype=torch.float64))
    q = torch.stack([big, -big, small])
    out = clamp_ball_angles(q, torch.full((3,), 0.5, dtype=torch.float64))
    expected = rot.quat_from_axis_angle(z, torch.tensor(0.5, dtype=torch.float64))
    assert out[0].tolist() == pytest.approx(expected.tolist(), abs=1e-12)
    assert out[1].tolist() == pytest.approx((-expected).tolist(), abs=1e-12)
    assert out[2].tolist() == pytest.approx(small.tolist(), abs=1e-12)


def test_detect_contacts_needs_low_and_still():
    times = torch.arange(5, dtype=torch.float64) * 0.1
    # One foot, two sole points: point 0 is the lower one. x moves 0, 0, 0.2, 0.4, 0.4 (m), z as given.
    x = torch.tensor([0.0, 0.0, 0.2, 0.4, 0.4], dtype=torch.float64)
    z = torch.tensor([0.0, 0.01, 0.01, 0.05, 0.0], dtype=torch.float64)
    p0 = torch.stack([x, torch.zeros(5, dtype=torch.float64), z], -1)
    p1 = p0 + torch.tensor([0.1, 0.0, 0.02], dtype=torch.float64)
    soles = torch.stack([p0, p1], 1)[:, None]  # [F, K=1, P=2, 3]
    # Speeds (central differences, one-sided at the ends): 0, 1, 2, 1, 0 m/s.
    contacts = detect_contacts(soles, times, height_tol=0.02, speed_tol=1.5)
    assert contacts[:, 0].tolist() == [True, True, False, False, True]


def test_gaussian_smooth_keeps_constants_and_mass():
    const = torch.full((9,), 3.0, dtype=torch.float64)
    assert gaussian_smooth(const, 1.5, periodic=False).tolist() == pytest.approx([3.0] * 9)
    impulse = torch.zeros(9, dtype=torch.float64)
    impulse[0] = impulse[-1] = 1.0  # periodic: the last sample is the first one of the next period
    out = gaussian_smooth(impulse, 1.0, periodic=True)
    assert float(out[:-1].sum()) == pytest.approx(1.0)
    assert float(out[-1]) == float(out[0])
    assert float(out[1]) == pytest.approx(float(out[-2]))  # symmetric about the seam
    assert float(out[0]) == pytest.approx(1.0 / (1.0 + 2 * math.exp(-0.5) + 2 * math.exp(-2.0) + 2 * math.exp(-4.5)))


def test_interpolate_gaps_linear_holding_and_periodic():
    t = torch.arange(5, dtype=torch.float64)
    v = torch.tensor([0.0, 9.0, 2.0, 9.0, 9.0], dtype=torch.float64)
    known = torch.tensor([False, False, True, False, True])
    v[4] = 4.0
    assert interpolate_gaps(v, known, t, periodic=False).tolist() == pytest.approx([2.0, 2.0, 2.0, 3.0, 4.0])
    # Periodic over 4 s (frame 4 is frame 0 again): known 0 at t = 0 and 2 at t = 2, so t = 3 runs back to 0.
    known_p = torch.tensor([True, False, True, False, False])
    vp = torch.tensor([0.0, 9.0, 2.0, 9.0, 9.0], dtype=torch.float64)
    assert interpolate_gaps(vp, known_p, t, periodic=True).tolist() == pytest.approx([0.0, 1.0, 2.0, 1.0, 0.0])


def test_floor_offset_pins_contacts_and_never_sinks():
    times = torch.arange(40, dtype=torch.float64) / 30.0
    # One foot planted 5 cm below the floor, then lifted 20 cm in swing (no contact), then planted again.
    height = torch.full((40, 1), -0.05, dtype=torch.float64)
    height[15:25, 0] = 0.15
    contacts = height < 0.0
    shift = floor_offset(height, contacts, times, loop=False, smooth_frames=1.5)
    assert shift[contacts[:, 0]].tolist() == pytest.approx([0.05] * 30, abs=1e-9)
    assert shift[15:25].tolist() == pytest.approx([0.05] * 10, abs=1e-9)  # interpolation between equal targets
    # A sole that would still be below the floor lifts the root, gradually.
    height2 = height.clone()
    height2[18:21, 0] = -0.30
    contacts2 = torch.zeros_like(contacts)
    contacts2[:10] = True
    shift2 = floor_offset(height2, contacts2, times, loop=False, smooth_frames=1.5)
    assert float((height2[:, 0] + shift2).min()) >= -1e-12
    assert float(shift2[18:21].sub(0.30).abs().max()) < 1e-9  # exactly the need where it binds...
    assert float(shift2.diff().abs().max()) < 0.12  # ...reached in steps, not in one 0.25 m jump
    assert float(shift2[:10].sub(0.05).abs().max()) < 0.005


def test_floor_offset_lifts_a_dip_between_frames():
    times = torch.arange(20, dtype=torch.float64) / 30.0
    height = torch.zeros(20, 1, dtype=torch.float64)  # both feet on the floor at every frame...
    contacts = torch.ones_like(height, dtype=torch.bool)
    alphas = torch.arange(1, 8, dtype=torch.float64) / 8
    between = torch.zeros(19, 7, dtype=torch.float64)
    between[9] = -0.04 * torch.sin(math.pi * alphas)  # ...but interval 9 swings 4 cm below them mid-way
    between[14, 0] = -0.02  # and interval 14 dips 2 cm just after frame 14
    without = floor_offset(height, contacts, times, loop=False, smooth_frames=1.5)
    assert without.abs().max() < 1e-12  # the frames alone ask for no shift
    shift = floor_offset(height, contacts, times, loop=False, smooth_frames=1.5, between=between, alphas=alphas)
    lerp = (1 - alphas) * shift[:-1, None] + alphas * shift[1:, None]
    assert float((between + lerp).min()) >= -1e-12  # the interpolated motion clears the floor everywhere
    # Both ends of the swing rise (their mean is the lerp mid-way), by about the dip rather than far more...
    assert float(shift[9:11].mean()) >= 0.04 - 1e-9 and float(shift[9:11].max()) < 0.045
    assert float(shift[14]) > float(shift[15])  # ...a dip next to a frame lifts mostly that frame...
    assert float(shift.diff().abs().max()) < 0.02  # ...gradually...
    assert float(shift[:3].abs().max()) < 0.001  # ...and far from the dips little moves.
    with pytest.raises(RetargetError, match="both"):
        floor_offset(height, contacts, times, loop=False, smooth_frames=1.5, between=between)


def test_format_clip_round_trips_through_the_loader():
    clip = load_clip("walk")
    back = parse_clip(format_clip(clip, HUMANOID3D_LAYOUT), HUMANOID3D_LAYOUT)
    assert back.loop == clip.loop and back.joint_names == clip.joint_names
    for field in ("frame_times", "root_pos", "root_rot", "joint_rot", "hinge_angle"):
        np.testing.assert_allclose(getattr(back, field), getattr(clip, field), atol=1e-7, err_msg=field)


# ---------------------------------------------------------------------------------------------------------
# The clips


def test_clip_files_are_what_the_script_writes(fresh, atlas):
    for skill, (path, _) in fresh.items():
        shipped = atlas.skill_clip_path(skill)
        assert shipped == (ASSETS_DIR / "motions" / path.name).resolve()
        a, b = load_clip(path), load_clip(shipped)
        for field in ("frame_times", "root_pos", "root_rot", "joint_rot", "hinge_angle"):
            np.testing.assert_allclose(getattr(a, field), getattr(b, field), atol=1e-6, err_msg=f"{skill} {field}")


def _frame_times(atlas, skill: str) -> torch.Tensor:
    return torch.tensor(load_clip(atlas.skill_clip_path(skill)).frame_times)


def test_walk_feet_touch_the_floor_at_contact_frames(fresh, libraries, target, atlas):
    _, result = fresh["walk"]
    library = libraries["walk"]
    times = _frame_times(atlas, "walk")
    sole = _sole_heights(library, target, times)  # from the shipped file, through the library
    contacts = result.contacts
    assert int(contacts[:, 0].sum()) >= 15 and int(contacts[:, 1].sum()) >= 15  # each foot stands ~half a cycle
    assert float(sole[contacts].max()) <= 0.02
    assert float(sole.min()) >= -0.01
    # Frames with a contact stand on the floor rather than hover: their lowest sole (of either foot: at heel
    # strike the landing foot may be lower than the one rolling off its toes) is at z = 0, up to the smoothing.
    lowest = sole.min(1).values[contacts.any(1)]
    assert float(lowest.abs().max()) <= 0.01


@pytest.mark.parametrize("skill", list(SKILLS))
def test_no_sole_below_the_floor_between_frames_either(skill, libraries, target):
    library = libraries[skill]
    duration = float(library.durations[0])
    times = torch.arange(0.0, 2 * duration, 1.0 / 120.0, dtype=torch.float64)
    assert float(_sole_heights(library, target, times).min()) >= -0.01


@pytest.mark.parametrize("skill", list(SKILLS))
def test_no_hinge_past_its_mjcf_range(skill, libraries, target, atlas):
    library = libraries[skill]
    sk = library.skeleton
    times = _frame_times(atlas, skill)
    q = library.sample(torch.zeros(times.shape[0], dtype=torch.long), times).joint_q
    for body, (lo, hi) in target.hinge_range.items():
        angle = q[:, sk.coord_start[sk.body_index(body)]]
        assert float(angle.min()) >= lo - 1e-6 and float(angle.max()) <= hi + 1e-6, (skill, body)


def test_hinges_past_the_atlas_ranges_are_clamped(source, target, atlas):
    # The humanoid's clips stay inside Atlas's hinge ranges (knees <= -0.014, elbows <= 1.87 rad), so bend a walk
    # past them: knees hyperextended by 0.2 rad, elbows flexed to 2.6 rad (Atlas stops at 0 and 2.36).
    clip = load_clip("walk")
    hinges = clip.hinge_angle.copy()
    knee, elbow = clip.hinge_index("right_knee"), clip.hinge_index("left_elbow")
    hinges[:, knee] += 0.2 - hinges[:, knee].max()
    hinges[:, elbow] = 2.6
    bent = dataclasses.replace(clip, hinge_angle=hinges)
    jmap = SCRIPT.body_joint_map(atlas)
    settings = RetargetSettings(feet=FEET, hips=HIPS)
    out = retarget_clip(bent, source, target, {n: n for n in clip.joint_names}, jmap, HUMANOID3D_LAYOUT,
                        settings).clip
    np.testing.assert_allclose(out.hinge_angle[:, knee], np.minimum(hinges[:, knee], 0.0), atol=1e-12)
    np.testing.assert_allclose(out.hinge_angle[:, elbow], 2.36, atol=1e-12)
    other = clip.hinge_index("left_knee")
    np.testing.assert_allclose(out.hinge_angle[:, other], clip.hinge_angle[:, other], atol=1e-12)
    # The neck has no Atlas joint: its column is the identity.
    np.testing.assert_allclose(out.joint_rot[:, out.ball_index("neck")], [[0.0, 0.0, 0.0, 1.0]] * out.num_frames)


def test_walk_root_advances_by_the_leg_ratio(fresh, libraries):
    _, result = fresh["walk"]
    ratio = ATLAS_LEG / HUMANOID_LEG
    assert result.leg_ratio == pytest.approx(ratio, abs=1e-6)
    library = libraries["walk"]
    duration = float(library.durations[0])
    ref = library.sample(torch.zeros(3, dtype=torch.long), torch.tensor([0.0, duration, 3 * duration]))
    advance = (ref.root_pos[1:, 0] - ref.root_pos[0, 0]).tolist()
    assert advance == pytest.approx([ratio * WALK_CYCLE_ADVANCE, 3 * ratio * WALK_CYCLE_ADVANCE], abs=0.01)


def _seam_gap(skeleton: Skeleton, joint_q: torch.Tensor) -> float:
    """Largest body displacement between the last frame and the first frame carried one cycle forward."""
    pos, _ = skeleton.forward_kinematics(joint_q[[0, -1]])
    gap = pos[1] - pos[0]
    gap[:, :2] -= joint_q[-1, :2] - joint_q[0, :2]
    return float(gap.norm(dim=-1).max())


def test_walk_loop_closes_as_well_as_the_source(fresh, source, target):
    clip = load_clip("walk")
    src_q = torch.tensor(frames_joint_q(clip, source.skeleton, {n: n for n in clip.joint_names}))
    _, result = fresh["walk"]
    src_gap, dst_gap = _seam_gap(source.skeleton, src_q), _seam_gap(target.skeleton, result.joint_q)
    assert dst_gap <= result.leg_ratio * src_gap + 0.01
    assert abs(float(result.joint_q[-1, 2] - result.joint_q[0, 2])) <= 0.005  # source: 0


def test_atlas_skills_play_through_the_library(libraries):
    for skill, library in libraries.items():
        assert library.clip_names == (SKILLS[skill],)
        duration = float(library.durations[0])
        ref = library.sample(torch.zeros(4, dtype=torch.long), torch.linspace(0.0, 2 * duration, 4))
        assert bool(ref.is_finite().all()) and ref.body_pos.shape == (4, 14, 3)


# ---------------------------------------------------------------------------------------------------------
# Physics


def test_atlas_holding_its_walk_reference_stays_up():
    env = make_env(compose_config("character=atlas", "skill=walk", "env.residual_action=false"), num_envs=2)
    td = env.reset()
    for _ in range(int(math.ceil(0.5 * env.settings.policy_hz))):
        ref = env.library.sample(env.clip_ids, env.motion_time + env.policy_dt)
        td["action"] = env.action_map.targets_to_action(ref.joint_q[:, 7:])
        td = env.step(td)["next"].clone()
        assert not bool(td["terminated"].any()), "Atlas fell while holding its retargeted walk as PD targets"
    assert float(env.sim.get_state().root_pos[:, 2].min()) > 0.8
