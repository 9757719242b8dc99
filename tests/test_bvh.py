"""BVH files and their import onto the humanoid and Atlas: mimic.authoring.bvh (reading, writing, a clip as a BVH),
mimic.authoring.bvh_retarget (the joint map, rest alignment, scale, feet on the floor, limits), scripts/import_bvh.py
and the clip it writes as a skill's clip."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from mimic.authoring.bvh import (
    BvhFormatError,
    BvhMotion,
    axes_rotation,
    clip_to_bvh,
    euler_from_quat,
    read_bvh,
    reorient,
    write_bvh,
)
from mimic.authoring.bvh_retarget import (
    bvh_map_path,
    bvh_target,
    limit_hits,
    load_bvh_map,
    retarget_bvh,
    source_joint_q,
    source_skeleton,
)
from mimic.authoring.retarget import clip_joint_bodies, lowest_sole, sole_positions, write_clip
from mimic.commands import import_bvh
from mimic.envs.character import load_character
from mimic.envs.factory import make_env
from mimic.errors import ConfigError
from mimic.motion import rotations as rot
from mimic.motion.clip import load_clip
from mimic.motion.library import frames_joint_q
from tests.env_config import compose_config

WALK = load_clip("walk")
CHARACTERS = ("humanoid", "atlas")
ANGLE_TOL = 1e-4  # rad: what a round trip through a BVH file may change a joint rotation by
# The test's CMU-named skeleton against the humanoid's: legs, torso and arms scaled apart; lengths in inches.
LEG, TORSO, ARM, INCH = 1.2, 1.1, 0.9, 0.0254
SPINE_GAP = 0.05  # [m] Spine -> Spine1, Neck -> Neck1 -> Head: joints the humanoid does not have
# [m] End Sites of the CMU-like file (the fingers' have no length); its toes reach 3 cm beyond the humanoid's foot
END_SITES = {"Head": [0.0, 0.0, 0.04], "LeftToeBase": [0.03, 0.0, 0.0], "RightToeBase": [0.03, 0.0, 0.0]}




@pytest.fixture(scope="module")
def characters():
    return {name: load_character(name) for name in CHARACTERS}


def _humanoid_q(clip) -> tuple[object, torch.Tensor]:
    humanoid = load_character("humanoid")
    return humanoid, torch.tensor(frames_joint_q(clip, humanoid.structure, clip_joint_bodies(humanoid)))


def _angle_errors(q: torch.Tensor, expected: torch.Tensor, skeleton) -> dict[str, float]:
    """Body -> largest rotation difference [rad] of its joint (the root's world rotation too) over the frames."""
    out = {}
    for b, kind in enumerate(skeleton.joint_types):
        s = skeleton.coord_start[b]
        if kind == "free":
            out[skeleton.body_names[b]] = float(rot.quat_diff_angle(q[:, 3:7], expected[:, 3:7]).max())
        elif kind == "ball":
            out[skeleton.body_names[b]] = float(rot.quat_diff_angle(q[:, s : s + 4], expected[:, s : s + 4]).max())
        elif kind == "hinge":
            out[skeleton.body_names[b]] = float((q[:, s] - expected[:, s]).abs().max())
    return out


# ---------------------------------------------------------------------------------------------------------
# The test's other skeleton: CMU bone names, extra joints and End Sites, other proportions, a T-pose, +z forward


def _about(axis, angle) -> torch.Tensor:
    """[..., 4] xyzw rotations by ``angle`` [...] (rad) about ``axis`` [3]."""
    angle = torch.as_tensor(angle, dtype=torch.float64)
    return rot.quat_from_axis_angle(torch.as_tensor(axis, dtype=torch.float64).expand(*angle.shape, 3), angle)


def _cmu_like_joints(humanoid) -> list[tuple[str, str | None, np.ndarray, str, torch.Tensor]]:
    """(name, parent, offset [m] in the mimic frame at rest, the humanoid body it follows, its rest alignment):
    the humanoid's bones scaled by LEG / TORSO / ARM, with CMU's extra joints (zero-length hip joints, a
    three-joint spine and neck, clavicles, toes, two fingers with End Sites) and arms held out sideways (a
    T-pose: the humanoid's arm turned by its alignment, +-90 deg about the forward axis)."""
    lp = {name: humanoid.structure.local_pos[b].double().numpy() for b, name in enumerate(humanoid.body_names)}
    up = np.array([0.0, 0.0, SPINE_GAP])
    none = torch.tensor([0.0, 0.0, 0.0, 1.0], dtype=torch.float64)
    joints = [("Hips", None, np.zeros(3), "root", none)]
    for side, s in (("Left", "left"), ("Right", "right")):
        joints += [
            (f"{side[0]}HipJoint", "Hips", np.zeros(3), "root", none),
            (f"{side}UpLeg", f"{side[0]}HipJoint", LEG * lp[f"{s}_hip"], f"{s}_hip", none),
            (f"{side}Leg", f"{side}UpLeg", LEG * lp[f"{s}_knee"], f"{s}_knee", none),
            (f"{side}Foot", f"{side}Leg", LEG * lp[f"{s}_ankle"], f"{s}_ankle", none),
            # the toe on the humanoid's sole (the underside of its foot box), so the hip heights scale by LEG
            (f"{side}ToeBase", f"{side}Foot", LEG * np.array([0.1335, 0.0, -0.05]), f"{s}_ankle", none),
        ]
    joints += [
        ("LowerBack", "Hips", np.zeros(3), "root", none),
        ("Spine", "LowerBack", TORSO * lp["chest"], "chest", none),
        ("Spine1", "Spine", TORSO * up, "chest", none),
        ("Neck", "Spine1", TORSO * (lp["neck"] - up), "neck", none),
        ("Neck1", "Neck", TORSO * up, "neck", none),
        ("Head", "Neck1", TORSO * up, "neck", none),
    ]
    for side, s, sign in (("Left", "left", 1.0), ("Right", "right", -1.0)):
        t_pose = _about([1.0, 0.0, 0.0], sign * math.pi / 2)  # arm down (-z) -> out to its side (+-y)
        arm = lambda v, t_pose=t_pose: ARM * rot.quat_rotate(t_pose, torch.tensor(v, dtype=torch.float64)).numpy()  # noqa: E731
        clavicle = TORSO * (lp[f"{s}_shoulder"] - up)
        joints += [
            (f"{side}Shoulder", "Spine1", clavicle / 2, "chest", none),
            (f"{side}Arm", f"{side}Shoulder", clavicle / 2, f"{s}_shoulder", t_pose),
            (f"{side}ForeArm", f"{side}Arm", arm(lp[f"{s}_elbow"]), f"{s}_elbow", t_pose),
            (f"{side}Hand", f"{side}ForeArm", arm(lp[f"{s}_wrist"]), f"{s}_wrist", t_pose),
            (f"{side}HandIndex1", f"{side}Hand", arm([0.0, 0.0, -0.06]), f"{s}_wrist", t_pose),
            (f"{side[0]}Thumb", f"{side}Hand", arm([0.03, 0.0, -0.02]), f"{s}_wrist", t_pose),
        ]
    return joints


def cmu_like_motion(clip, humanoid_q: torch.Tensor | None = None) -> BvhMotion:
    """The humanoid's ``clip`` (or joint coordinates ``humanoid_q``) played by the CMU-like skeleton, written as
    a CMU file is: y up, the rest pose facing +z, inches. Each joint's world rotation is its humanoid body's
    times the inverse of its rest alignment, so every bone points where the humanoid's does."""
    humanoid, q = _humanoid_q(clip)
    q = q if humanoid_q is None else humanoid_q
    body_pos, body_rot = humanoid.structure.forward_kinematics(q)
    joints = _cmu_like_joints(humanoid)
    names = [j[0] for j in joints]
    world = [rot.quat_mul(body_rot[:, humanoid.body_names.index(body)], rot.quat_conj(align).expand(q.shape[0], 4))
             for _, _, _, body, align in joints]
    parents = [names.index(p) if p else -1 for _, p, _, _, _ in joints]
    local = [w if p < 0 else rot.quat_mul(rot.quat_conj(world[p]), w) for w, p in zip(world, parents)]
    leaves = [j for j in range(len(names)) if j not in parents]
    mimic_frame = BvhMotion(
        joint_names=tuple(names), parents=tuple(parents), offsets=np.stack([j[2] for j in joints]),
        frame_time=float(np.median(np.diff(clip.frame_times))),
        root_pos=LEG * body_pos[:, 0].numpy(),  # a taller character: its hips path scales with its legs
        rotations=torch.stack(local, dim=1).numpy(),
        end_sites={j: np.array(END_SITES.get(names[j], [0.0, 0.0, 0.0])) for j in leaves},
    )
    return reorient(mimic_frame, axes_rotation("+y", "+z").T, scale=1.0 / INCH)


def exaggerated_walk_q() -> torch.Tensor:
    """The humanoid's walk pushed past the limits: the chest bent forward 1.4 rad (the humanoid allows 1.2,
    Atlas 0.66), the right elbow bent backwards -0.4 rad (both: >= 0), the left arm raised 2.0 rad (Atlas: 1.57)."""
    humanoid, q = _humanoid_q(WALK)
    sk = humanoid.structure
    q = q.clone()
    f = q.shape[0]
    s = sk.coord_start[sk.body_index("chest")]
    q[:, s : s + 4] = _about([0.0, 1.0, 0.0], torch.full((f,), 1.4))  # +y is left: the chest tips forward
    q[:, sk.coord_start[sk.body_index("right_elbow")]] = -0.4
    s = sk.coord_start[sk.body_index("left_shoulder")]
    q[:, s : s + 4] = _about([0.0, -1.0, 0.0], torch.full((f,), 2.0))  # the arm forward and up
    return q


@pytest.fixture(scope="module")
def walk_bvh(tmp_path_factory):
    """The humanoid's walk exported with clip_to_bvh and written to a file."""
    humanoid = load_character("humanoid")
    motion = clip_to_bvh(WALK, humanoid.mjcf_path, clip_joint_bodies(humanoid))
    return motion, write_bvh(motion, tmp_path_factory.mktemp("bvh") / "walk.bvh")


@pytest.fixture(scope="module")
def cmu_bvh(tmp_path_factory):
    """{"walk": file, "exaggerated": file} of the CMU-like skeleton."""
    folder = tmp_path_factory.mktemp("cmu")
    return {"walk": write_bvh(cmu_like_motion(WALK), folder / "cmu_walk.bvh"),
            "exaggerated": write_bvh(cmu_like_motion(WALK, exaggerated_walk_q()), folder / "cmu_exaggerated.bvh")}


def _import(path, character, map_name, loop=True):
    bvh_map, label = load_bvh_map(map_name), str(bvh_map_path(map_name))
    target = bvh_target(character, bvh_map.feet, label)
    return retarget_bvh(read_bvh(path), bvh_map, target, loop=loop, name="imported", label=label), target


# ---------------------------------------------------------------------------------------------------------
# Euler angles and the file round trip


@pytest.mark.parametrize("order", ["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"])
def test_euler_angles_compose_back_to_the_rotation_also_at_gimbal_lock(order):
    g = torch.Generator().manual_seed(0)
    q = rot.quat_normalize(torch.randn(500, 4, generator=g, dtype=torch.float64))
    axes = torch.eye(3, dtype=torch.float64)
    i, j, k = ("XYZ".index(a) for a in order)
    # locked (middle angle +-90 deg: the first and last axes coincide) and next to it
    for middle in (math.pi / 2, -math.pi / 2, math.pi / 2 - 1e-8, math.pi / 2 - 1e-6):
        a, c = torch.rand(2, 50, generator=g, dtype=torch.float64) * 6 - 3
        b = torch.full((50,), middle, dtype=torch.float64)
        locked = rot.quat_mul(rot.quat_mul(_about(axes[i], a), _about(axes[j], b)), _about(axes[k], c))
        q = torch.cat([q, locked])
    angles = torch.tensor(euler_from_quat(q.numpy(), order))
    back = rot.quat_identity(q.shape[0], dtype=torch.float64)
    for axis, column in zip((i, j, k), angles.unbind(-1)):
        back = rot.quat_mul(back, _about(axes[axis], column))
    assert float(rot.quat_diff_angle(back, q).max()) < 1e-7  # 1e-8 next to the lock, where a and c blur


def test_a_written_bvh_reads_back_as_the_same_motion(walk_bvh):
    motion, path = walk_bvh
    back = read_bvh(path)
    assert back.joint_names == motion.joint_names and back.parents == motion.parents
    assert back.frame_time == pytest.approx(motion.frame_time, rel=1e-9) and back.num_frames == WALK.num_frames
    assert np.abs(back.offsets - motion.offsets).max() < 1e-5  # cm, 6 decimals
    assert np.abs(back.root_pos - motion.root_pos).max() < 1e-4  # cm: bvhio holds positions in float32
    assert set(back.end_sites) == set(motion.end_sites)
    assert float(rot.quat_diff_angle(torch.tensor(back.rotations), torch.tensor(motion.rotations)).max()) < 1e-6


def test_the_exported_bvh_poses_the_humanoid_as_its_clip_in_y_up_centimetres(walk_bvh):
    """The file's FK, turned back from DeepMimic's y-up frame and centimetres, is the humanoid's FK of the clip:
    the axes, units, joint order and hinge rotations of the export are what a BVH reader expects."""
    _, path = walk_bvh
    motion = reorient(read_bvh(path), axes_rotation("+y", "+x"), scale=0.01)
    pos, _ = source_skeleton(motion).forward_kinematics(source_joint_q(motion))
    humanoid, q = _humanoid_q(WALK)
    expected, _ = humanoid.structure.forward_kinematics(q)
    assert motion.joint_names == humanoid.body_names
    assert float((pos - expected).abs().max()) < 1e-5
    # the feet's End Sites are the fronts of the soles: the file says where the foot touches the floor
    ankle = humanoid.body_names.index("right_ankle")
    assert motion.end_sites[ankle].tolist() == pytest.approx([0.1335, 0.0, -0.05], abs=1e-6)


def test_a_clip_exported_to_bvh_and_imported_back_matches_within_1e4_rad(walk_bvh, characters):
    _, path = walk_bvh
    result, target = _import(path, characters["humanoid"], "humanoid")
    _, expected = _humanoid_q(WALK)
    errors = _angle_errors(result.joint_q, expected, target.kinematics.skeleton)
    assert len(errors) == 13 and max(errors.values()) < ANGLE_TOL, errors
    assert result.leg_ratio == pytest.approx(0.01, rel=1e-6)  # the file is in centimetres
    assert float((result.joint_q[:, :2] - expected[:, :2]).abs().max()) < 1e-5  # the ground path, m
    assert float((result.joint_q[:, 2] - expected[:, 2]).abs().max()) < 0.02  # height: only the floor fix
    # ... and the file written from it is the clip the library loads
    assert result.clip.loop and result.clip.joint_names == WALK.joint_names


# ---------------------------------------------------------------------------------------------------------
# Another skeleton: names, proportions, extra joints and End Sites, T-pose, axes, units


def test_a_skeleton_with_other_names_and_proportions_moves_the_humanoid_as_its_clip(cmu_bvh, characters):
    """Every bone of the CMU-like file points where the humanoid's does, so the rest alignment (T-pose arms),
    the skipped joints and the axes must give back the walk's own rotations, and scaling by hip height its path."""
    result, target = _import(cmu_bvh["walk"], characters["humanoid"], "cmu")
    _, expected = _humanoid_q(WALK)
    errors = _angle_errors(result.joint_q, expected, target.kinematics.skeleton)
    assert max(errors.values()) < ANGLE_TOL, errors
    assert result.leg_ratio == pytest.approx(INCH / LEG, rel=1e-6)
    assert float((result.joint_q[:, :2] - expected[:, :2]).abs().max()) < 1e-4


@pytest.mark.parametrize("name", CHARACTERS)
def test_another_skeleton_retargets_with_feet_on_the_ground_and_joints_in_their_limits(name, cmu_bvh, characters,
                                                                                        tmp_path):
    character = characters[name]
    result, target = _import(cmu_bvh["exaggerated"], character, "cmu")
    # feet: measured on the written clip as the env will read it, not on the retargeter's own numbers
    clip = load_clip(write_clip(result.clip, target.layout, tmp_path / "clip.txt"), layout=target.layout)
    kin = target.kinematics
    q = torch.tensor(frames_joint_q(clip, kin.skeleton, target.clip_joints))
    pos, body_rot = kin.skeleton.forward_kinematics(q)
    sole, _ = lowest_sole(sole_positions(pos, body_rot, kin.foot_ids, kin.sole_points))
    contacts = result.contacts
    assert contacts.sum(0).min() >= 10, f"contact frames per foot {contacts.sum(0).tolist()}"
    assert float(sole[contacts].abs().max()) <= 0.02
    assert float(sole.min()) >= -1e-6  # and nothing below the floor anywhere
    # limits: the character's YAML limits and MJCF ranges
    for j, kind in enumerate(character.joint_types):
        s = character.layout.coord_start[j]
        lo, hi = character.joint_limits[j].double().tolist()
        body = character.body_names[character.layout.body_ids[j]]
        if kind == "hinge":
            mjcf_lo, mjcf_hi = kin.hinge_range.get(body, (-math.inf, math.inf))
            assert max(lo, mjcf_lo) - 1e-6 <= float(q[:, s].min()) and float(q[:, s].max()) <= min(hi, mjcf_hi) + 1e-6
        else:
            assert float(rot.quat_angle(q[:, s : s + 4]).max()) <= max(abs(lo), abs(hi)) + 1e-6, body
    # ... and the exaggerated joints were held at them
    hits = limit_hits(result.joint_q, target)
    assert hits.get("chest") == clip.num_frames and hits.get("right_elbow") == clip.num_frames
    assert ("left_shoulder" in hits) == (name == "atlas")


# ---------------------------------------------------------------------------------------------------------
# Errors


MALFORMED = ("cut short", "a word", "nan", "a number short", "no frames", "empty", "a typo in a channel",
             "a joint twice", "no OFFSET", "frame time 0")


def _malformed(text: str) -> dict[str, tuple[str, str]]:
    """Case -> (``text``, a BVH file, corrupted; what the error must say)."""
    lines = text.splitlines()
    motion = lines.index("MOTION")
    frame = motion + 3
    first_joint_offset = next(n for n, line in enumerate(lines) if n > 4 and line.strip().startswith("OFFSET"))
    without = lambda n: "\n".join(lines[:n] + lines[n + 1 :]) + "\n"  # noqa: E731
    return {
        "cut short": ("\n".join(lines[:-3]) + "\n", f"'Frames: {len(lines) - frame}'"),
        "a word": (text.replace(lines[frame], lines[frame].replace(" ", " abc ", 1)), "'abc' is not a finite number"),
        "nan": (text.replace(lines[frame + 1], "nan " + lines[frame + 1].split(" ", 1)[1]), "'nan' is not a finite"),
        "a number short": (text.replace(lines[frame + 2], lines[frame + 2].rsplit(" ", 1)[0]),
                           "CHANNELS of the hierarchy add up to"),
        "no frames": ("\n".join(lines[:motion]) + "\n", "no 'MOTION' line"),
        "empty": ("", "the first line must be 'HIERARCHY'"),
        "a typo in a channel": (text.replace("Zrotation Xrotation Yrotation", "Zrotation Xrot Yrotation", 1),
                                "unknown channel(s) ['Xrot']"),
        "a joint twice": (text.replace("JOINT left_hip", "JOINT right_hip"), "repeated: ['right_hip']"),
        "no OFFSET": (without(first_joint_offset), f"Expected OFFSET definition for joint, at "
                                                   f"'{lines[first_joint_offset + 1].strip()}'"),
        "frame time 0": (text.replace(lines[motion + 2], "Frame Time: 0"), "'Frame Time:' needs a number > 0"),
    }


def test_each_malformed_case_corrupts_the_file(walk_bvh):
    text = walk_bvh[1].read_text()
    cases = _malformed(text)
    assert tuple(cases) == MALFORMED and all(bad != text for bad, _ in cases.values())


@pytest.mark.parametrize("case", MALFORMED)
def test_a_malformed_bvh_is_one_line_naming_the_file_and_the_problem(case, walk_bvh, tmp_path):
    bad, says = _malformed(walk_bvh[1].read_text())[case]
    path = tmp_path / "bad.bvh"
    path.write_text(bad)
    with pytest.raises(BvhFormatError) as info:
        read_bvh(path)
    message = str(info.value)
    assert "\n" not in message and message.startswith(f"{path}: ") and says in message, message


def test_a_map_that_does_not_fit_the_file_names_the_map_and_the_joint(walk_bvh, characters):
    with pytest.raises(ConfigError, match=r"cmu\.yaml: bodies\.root is BVH joint 'Hips', which .*walk\.bvh does not"):
        _import(walk_bvh[1], characters["atlas"], "cmu")
    with pytest.raises(ConfigError, match="no BVH map 'nope'.*'cmu', 'humanoid'"):
        load_bvh_map("nope")


def test_the_script_reports_user_errors_in_one_line(walk_bvh, tmp_path, capsys):
    path = tmp_path / "bad.bvh"
    path.write_text(walk_bvh[1].read_text().replace("Frame Time: ", "Frame Time: -"))
    cases = [(["--bvh", str(path), "--map", "humanoid", "--out", str(tmp_path / "a.txt")], f"{path}: line "),
             (["--bvh", str(walk_bvh[1]), "--map", "humanoid", "--character", "robot", "--out", "a.txt"],
              "unknown character 'robot'"),
             (["--bvh", str(tmp_path / "none.bvh"), "--map", "cmu", "--out", "a.txt"], "no BVH file"),
             (["--bvh", str(walk_bvh[1]), "--out", "a.txt"], "--map")]
    for argv, says in cases:
        with pytest.raises(SystemExit) as info:
            import_bvh.main(argv)
        message = (capsys.readouterr().err.strip() or str(info.value.code))
        assert info.value.code != 0 and "\n" not in message and message.startswith("error: ") and says in message
    assert not (tmp_path / "a.txt").exists()


# ---------------------------------------------------------------------------------------------------------
# The imported clip as a skill


@pytest.mark.parametrize("name", CHARACTERS)
def test_the_imported_clip_builds_an_env_whose_library_samples_it(name, cmu_bvh, tmp_path, capsys):
    out = import_bvh.import_clip(["--bvh", str(cmu_bvh["walk"]), "--character", name, "--map", "cmu", "--loop",
                       "--out", str(tmp_path / f"{name}_mocap.txt")])
    assert f"skill.clips=[{out}]" in capsys.readouterr().out
    env = make_env(compose_config(f"character={name}", f"skill.clips=['{out}']"), num_envs=2)
    try:
        assert env.library.clip_names == (f"{name}_mocap",)
        duration = float(env.library.durations[0])
        assert duration == pytest.approx(WALK.duration, abs=1e-6)
        ref = env.library.sample(torch.zeros(5, dtype=torch.long), torch.linspace(0.0, 2 * duration, 5))
        assert bool(ref.is_finite().all())
        td = env.reset()
        assert bool(td["observation"].isfinite().all())
    finally:
        env.close()
