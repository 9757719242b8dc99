"""Tests of mimic.motion.clip against the pybullet_data clips (numbers read from those files)
and against small hand-written clips."""

from __future__ import annotations

import copy
import json
import math
import random
from pathlib import Path

import numpy as np
import pytest
import torch

from mimic.motion import rotations
from mimic.motion.clip import (
    HUMANOID3D_LAYOUT,
    ClipFormatError,
    ClipLayout,
    MotionClip,
    load_clip,
    parse_clip,
)
from mimic.motion.clip_files import available_clips, find_clip

# name: (frames, duration s, loops), from the notes' table (durations rounded to 1 ms there).
CLIP_TABLE = {
    "backflip": (29, 1.750, True),
    "cartwheel": (164, 2.717, True),
    "crawl": (177, 2.933, True),
    "dance_a": (98, 1.617, True),
    "dance_b": (153, 2.533, True),
    "getup_facedown": (183, 3.033, False),
    "getup_faceup": (227, 3.767, False),
    "jump": (107, 1.767, True),
    "kick": (47, 1.533, False),
    "punch": (65, 2.133, False),
    "roll": (121, 2.016, True),
    "run": (25, 0.800, True),
    "spin": (107, 4.417, True),
    "spinkick": (78, 1.283, True),
    "walk": (39, 1.267, True),
    "walker/0walk_forward": (38, 1.233, True),
    "walker/turn_left0": (38, 1.233, True),
    "walker/turn_left1": (38, 1.233, True),
    "walker/turn_right0": (38, 1.233, True),
    "walker/turn_right1": (38, 1.233, True),
}

S45 = math.sin(math.pi / 4)


def test_available_clips_are_the_15_humanoid3d_and_5_walker_clips():
    # pybullet_data ships 16 motion files at the top level: 15 humanoid3d clips plus laikago_walk, which has
    # another layout (20 columns) and is not offered by name.
    assert sorted(available_clips()) == sorted(CLIP_TABLE)
    motions = find_clip("walk").parent
    assert len(list(motions.glob("*.txt"))) == 16
    assert (motions / "laikago_walk.txt").is_file()


def test_humanoid3d_layout_columns():
    fields = {name: (start, stop) for name, start, stop in HUMANOID3D_LAYOUT.fields}
    assert HUMANOID3D_LAYOUT.width == 44
    assert fields["dt"] == (0, 1)
    assert fields["root_pos"] == (1, 4)
    assert fields["root_rot"] == (4, 8)
    assert fields["chest"] == (8, 12)
    assert fields["right_hip"] == (16, 20)
    assert fields["right_knee"] == (20, 21)
    assert fields["right_elbow"] == (29, 30)
    assert fields["left_elbow"] == (43, 44)
    assert HUMANOID3D_LAYOUT.joint_types.count("ball") == 8
    assert HUMANOID3D_LAYOUT.joint_types.count("hinge") == 4


@pytest.mark.parametrize("name", sorted(CLIP_TABLE))
def test_every_clip_loads_with_table_counts(name):
    frames, duration, loops = CLIP_TABLE[name]
    clip = load_clip(name)
    assert isinstance(clip, MotionClip)
    assert clip.num_frames == frames
    assert clip.duration == pytest.approx(duration, abs=1e-3)
    assert clip.loop is loops
    assert clip.frame_times[0] == 0.0
    assert np.all(np.diff(clip.frame_times) > 0)
    assert clip.root_pos.shape == (frames, 3)
    assert clip.root_rot.shape == (frames, 4)
    assert clip.joint_rot.shape == (frames, 8, 4)
    assert clip.hinge_angle.shape == (frames, 4)
    for q in (clip.root_rot, clip.joint_rot):
        np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0, atol=1e-12)
        # sign-continuous: consecutive frames never on opposite hemispheres
        assert np.all((q[1:] * q[:-1]).sum(-1) >= 0.0)
    assert clip.source.endswith(".txt")
    assert clip.name == name


@pytest.mark.parametrize("name,fps", [("walk", 30), ("backflip", 16), ("spin", 24), ("roll", 60), ("kick", 30)])
def test_fps_from_median_interval(name, fps):
    assert load_clip(name).fps == pytest.approx(fps, rel=1e-3)


def test_roll_uses_real_per_frame_intervals():
    clip = load_clip("roll")
    dts = np.diff(clip.frame_times)
    assert dts.max() == pytest.approx(0.032666, abs=1e-6)
    assert np.sum(dts > 0.02) == 1
    assert clip.duration == pytest.approx(2.016, abs=1e-3)  # a uniform 1/60 would give 2.000


def test_dance_b_ignores_last_frame_dt():
    # dance_b's last frame carries a nonzero dt; the duration still spans only the 152 intervals.
    clip = load_clip("dance_b")
    assert clip.duration == pytest.approx(152 * 0.016666, abs=1e-4)


def test_walk_is_z_up_and_advances_along_x():
    clip = load_clip("walk")
    z = clip.root_pos[:, 2]
    assert np.all((z > 0.80) & (z < 0.90))
    assert z[0] == pytest.approx(0.848, abs=2e-3)
    delta = clip.root_pos[-1] - clip.root_pos[0]
    assert delta[0] == pytest.approx(1.24, abs=0.01)
    assert abs(delta[1]) < 0.02 and abs(delta[2]) < 0.01
    assert np.abs(clip.root_pos[:, 1]).max() < 0.03
    # the pelvis' local up (+z after conversion) stays near world up, and the character faces +x
    q = torch.tensor(clip.root_rot)
    up = rotations.quat_rotate(q, torch.tensor([0.0, 0.0, 1.0], dtype=torch.float64))
    assert up[:, 2].min() > 0.98
    assert rotations.heading_angle(q).abs().max() < 0.2


def test_run_root_stays_above_ground():
    clip = load_clip("run")
    assert clip.root_pos[:, 2].min() > 0.7
    assert clip.root_pos[-1, 0] - clip.root_pos[0, 0] == pytest.approx(2.85, abs=0.01)


def test_turn_left_turns_towards_plus_y():
    # z-up, facing +x: left is +y. In the y-up file the walker ends at z = -0.402, which must map to y = +0.402.
    clip = load_clip("walker/turn_left0")
    assert clip.root_pos[-1, 1] == pytest.approx(0.402, abs=1e-3)
    assert load_clip("walker/turn_right0").root_pos[-1, 1] < -0.4


def test_kick_non_unit_quaternions_are_normalized_not_reshaped():
    path = find_clip("kick")
    raw = np.array(json.loads(path.read_text())["Frames"])
    hip = raw[:, 16:20]
    assert np.abs(np.linalg.norm(hip, axis=1) - 1).max() > 0.4  # the file really is off by ~0.42
    clip = load_clip("kick")
    expected = hip / np.linalg.norm(hip, axis=1, keepdims=True)
    expected = rotations.yup_to_zup_quat(torch.tensor(expected[:, [1, 2, 3, 0]])).numpy()
    got = clip.joint_rot[:, clip.ball_index("right_hip")]
    np.testing.assert_allclose(np.abs((got * expected).sum(-1)), 1.0, atol=1e-12)  # same rotation, up to sign


def test_index_helpers():
    clip = load_clip("walk")
    assert clip.ball_names[:3] == ("chest", "neck", "right_hip")
    assert clip.hinge_names == ("right_knee", "right_elbow", "left_knee", "left_elbow")
    assert clip.ball_index("right_ankle") == 3
    assert clip.hinge_index("left_knee") == 2
    with pytest.raises(KeyError, match="right_knee"):
        clip.ball_index("right_knee")
    # knees bend backwards (<= 0), elbows forwards (>= 0), per the DeepMimic joint limits
    assert clip.hinge_angle[:, clip.hinge_index("right_knee")].max() <= 1e-6
    assert clip.hinge_angle[:, clip.hinge_index("right_elbow")].min() >= -1e-6


def test_clip_is_immutable():
    clip = load_clip("walk")
    with pytest.raises(ValueError):
        clip.root_pos[0, 0] = 1.0
    with pytest.raises(AttributeError):
        clip.loop = False  # type: ignore[misc]


def test_motion_clip_constructor_checks_shapes():
    f = 3
    ok = dict(
        name="x",
        source="",
        loop=True,
        frame_times=np.array([0.0, 0.1, 0.2]),
        root_pos=np.zeros((f, 3)),
        root_rot=np.tile([0.0, 0.0, 0.0, 1.0], (f, 1)),
        joint_names=("a", "b"),
        joint_types=("ball", "hinge"),
        joint_rot=np.tile([0.0, 0.0, 0.0, 1.0], (f, 1, 1)),
        hinge_angle=np.zeros((f, 1)),
    )
    user_pos = ok["root_pos"]
    MotionClip(**ok)
    assert user_pos.flags.writeable  # the clip copied the array instead of freezing the caller's
    with pytest.raises(ValueError, match="hinge_angle"):
        MotionClip(**{**ok, "hinge_angle": np.zeros((f, 2))})
    with pytest.raises(ValueError, match="frame_times"):
        MotionClip(**{**ok, "frame_times": np.array([0.0, 0.2, 0.1])})


def test_unknown_name_lists_available_clips():
    with pytest.raises(FileNotFoundError) as err:
        load_clip("moonwalk")
    assert "moonwalk" in str(err.value) and "backflip" in str(err.value) and "walker/turn_left0" in str(err.value)


def test_custom_z_up_layout_loads_laikago():
    # laikago_walk: dt, base pos, base quat, 12 joint angles; authored z-up, so no axis conversion.
    layout = ClipLayout(joints=[[f"motor{i}", "hinge"] for i in range(12)], up_axis="z")
    path = find_clip("walk").parent / "laikago_walk.txt"
    clip = load_clip(path, layout=layout)
    raw = np.array(json.loads(path.read_text())["Frames"])
    assert clip.num_frames == 21
    assert clip.duration == pytest.approx(1.25)
    assert clip.name == "laikago_walk"
    np.testing.assert_allclose(clip.root_pos, raw[:, 1:4])
    np.testing.assert_allclose(clip.hinge_angle, raw[:, 8:20])
    assert clip.joint_rot.shape == (21, 0, 4)
    q0 = raw[0, [5, 6, 7, 4]]
    np.testing.assert_allclose(clip.root_rot[0], q0 / np.linalg.norm(q0) * np.sign(q0[3]), atol=1e-12)


def test_layout_rejects_bad_definitions():
    with pytest.raises(ValueError, match="type"):
        ClipLayout(joints=(("a", "slide"),))
    with pytest.raises(ValueError, match="unique"):
        ClipLayout(joints=(("a", "ball"), ("a", "hinge")))
    with pytest.raises(ValueError, match="up_axis"):
        ClipLayout(joints=(("a", "ball"),), up_axis="x")


# ---------------------------------------------------------------------------------------------------------
# Hand-made clips


def identity_frame(dt: float = 0.1) -> list[float]:
    row = [dt, 0.0, 0.9, 0.0, 1.0, 0.0, 0.0, 0.0]
    for _, kind in HUMANOID3D_LAYOUT.joints:
        row += [1.0, 0.0, 0.0, 0.0] if kind == "ball" else [0.0]
    return row


def set_field(row: list[float], field: str, values) -> None:
    start, stop = next((a, b) for n, a, b in HUMANOID3D_LAYOUT.fields if n == field)
    row[start:stop] = list(values) if stop - start > 1 else [values]


def write_clip(tmp_path: Path, frames, loop="wrap", name="tiny.txt", **extra) -> Path:
    path = tmp_path / name
    path.write_text(json.dumps({"Loop": loop, "Frames": frames, **extra}))
    return path


def test_y_up_to_z_up_by_hand(tmp_path):
    f0 = identity_frame()
    set_field(f0, "root_pos", [1.0, 2.0, 3.0])
    set_field(f0, "root_rot", [S45, 0.0, S45, 0.0])  # wxyz: +90 deg about y (up in the file)
    set_field(f0, "chest", [S45, S45, 0.0, 0.0])  # +90 deg about x: x is shared by both frames
    set_field(f0, "neck", [S45, 0.0, 0.0, S45])  # +90 deg about the file's z, which becomes -y
    set_field(f0, "right_knee", -0.7)
    f1 = identity_frame(dt=0.0)
    clip = load_clip(write_clip(tmp_path, [f0, f1]))

    np.testing.assert_allclose(clip.root_pos[0], [1.0, -3.0, 2.0])
    np.testing.assert_allclose(clip.root_pos[1], [0.0, 0.0, 0.9])  # file height y=0.9 -> z
    np.testing.assert_allclose(clip.root_rot[0], [0.0, 0.0, S45, S45], atol=1e-12)  # +90 deg about z
    np.testing.assert_allclose(clip.joint_rot[0, clip.ball_index("chest")], [S45, 0.0, 0.0, S45], atol=1e-12)
    np.testing.assert_allclose(clip.joint_rot[0, clip.ball_index("neck")], [0.0, -S45, 0.0, S45], atol=1e-12)
    np.testing.assert_allclose(clip.joint_rot[1], np.tile([0.0, 0.0, 0.0, 1.0], (8, 1)))
    assert clip.hinge_angle[0, clip.hinge_index("right_knee")] == -0.7
    # the converted root rotation turns the file's forward (+x) into +y in z-up, as a yaw of +90 deg should
    x_axis = rotations.quat_rotate(torch.tensor(clip.root_rot[0]), torch.tensor([1.0, 0.0, 0.0], dtype=torch.float64))
    np.testing.assert_allclose(x_axis.numpy(), [0.0, 1.0, 0.0], atol=1e-12)
    assert clip.frame_times.tolist() == [0.0, 0.1]
    assert clip.duration == pytest.approx(0.1)
    assert clip.name == "tiny" and clip.source == str(tmp_path / "tiny.txt")


def test_normalizes_and_makes_signs_continuous(tmp_path):
    frames = [identity_frame() for _ in range(4)]
    set_field(frames[0], "root_rot", [2.0, 0.0, 0.0, 0.0])  # identity, twice too long
    set_field(frames[1], "root_rot", [-1.0, 0.0, 0.0, 0.0])  # identity, other sign
    set_field(frames[2], "root_rot", [-0.6, 0.0, 0.8, 0.0])  # w < 0 but continuous with frame 1 as stored
    set_field(frames[3], "chest", [-0.5, 0.0, 0.0, 0.0])  # short, negative identity
    set_field(frames[0], "chest", [-3.0, 0.0, 0.0, 0.0])  # first frame starts with w < 0
    clip = load_clip(write_clip(tmp_path, frames))
    np.testing.assert_allclose(clip.root_rot[0], [0.0, 0.0, 0.0, 1.0])
    np.testing.assert_allclose(clip.root_rot[1], [0.0, 0.0, 0.0, 1.0])
    # stored (w=-0.6, y=0.8) -> flipped to w=0.6, y(file)=-0.8 -> z(z-up)=-0.8
    np.testing.assert_allclose(clip.root_rot[2], [0.0, 0.0, -0.8, 0.6], atol=1e-12)
    np.testing.assert_allclose(clip.joint_rot[:, clip.ball_index("chest")], np.tile([0, 0, 0, 1.0], (4, 1)))


def test_huge_quaternion_normalizes_without_overflow(tmp_path):
    frames = good_frames()
    set_field(frames[1], "chest", [1e308, 0.0, 1e308, 0.0])  # its squared norm overflows a float
    clip = load_clip(write_clip(tmp_path, frames))
    np.testing.assert_allclose(clip.joint_rot[1, clip.ball_index("chest")], [0.0, 0.0, S45, S45], atol=1e-12)


def test_long_arc_flip_in_the_middle_of_a_rotation(tmp_path):
    # a steady yaw whose stored sign flips halfway: the loaded sequence must be continuous
    frames = []
    for k in range(6):
        half = 0.5 * k * 0.4
        q = [math.cos(half), 0.0, math.sin(half), 0.0]
        if k >= 3:
            q = [-c for c in q]
        row = identity_frame()
        set_field(row, "root_rot", q)
        frames.append(row)
    clip = load_clip(write_clip(tmp_path, frames))
    dots = (clip.root_rot[1:] * clip.root_rot[:-1]).sum(-1)
    np.testing.assert_allclose(dots, math.cos(0.2), atol=1e-12)


# ---------------------------------------------------------------------------------------------------------
# Malformed files: ClipFormatError naming the file, the frame and the field


def error_of(path: Path) -> str:
    with pytest.raises(ClipFormatError) as err:
        load_clip(path)
    message = str(err.value)
    assert path.name in message
    return message


def good_frames(n: int = 5) -> list[list[float]]:
    return [identity_frame(0.1 if i < n - 1 else 0.0) for i in range(n)]


def test_error_is_a_value_error():
    assert issubclass(ClipFormatError, ValueError)


def test_zero_length_quaternion(tmp_path):
    frames = good_frames(14)
    set_field(frames[12], "right_hip", [0.0, 0.0, 0.0, 0.0])
    msg = error_of(write_clip(tmp_path, frames, name="humanoid3d_kick.txt"))
    assert msg.endswith("humanoid3d_kick.txt: frame 12, field 'right_hip' (columns 16-19): quaternion has zero length")


def test_zero_length_root_quaternion(tmp_path):
    frames = good_frames()
    set_field(frames[3], "root_rot", [1e-9, 0.0, 0.0, 0.0])
    msg = error_of(write_clip(tmp_path, frames))
    assert "frame 3" in msg and "field 'root_rot' (columns 4-7)" in msg and "zero length" in msg


def test_bad_json_reports_position(tmp_path):
    path = tmp_path / "broken.txt"
    path.write_text('{"Loop": "wrap",\n "Frames": [[0.1, 2,]]}')
    msg = error_of(path)
    assert "invalid JSON at line 2, column" in msg


def test_not_utf8(tmp_path):
    path = tmp_path / "binary.txt"
    path.write_bytes(b'{"Loop": "wrap", "Frames": [\xff\xfe]}')
    assert "UTF-8" in error_of(path)


def test_unreadable_file(tmp_path, monkeypatch):
    path = write_clip(tmp_path, good_frames(), name="locked.txt")

    def deny(self):
        raise PermissionError(13, "Permission denied", str(self))

    monkeypatch.setattr(Path, "read_bytes", deny)
    assert "cannot read" in error_of(path)


@pytest.mark.parametrize("key", ["Loop", "Frames"])
def test_missing_key(tmp_path, key):
    data = {"Loop": "wrap", "Frames": good_frames()}
    del data[key]
    path = tmp_path / "missing.txt"
    path.write_text(json.dumps(data))
    assert f"missing field '{key}'" in error_of(path)


@pytest.mark.parametrize("loop", ["forever", 1, None, ["wrap"]])
def test_bad_loop(tmp_path, loop):
    assert "field 'Loop'" in error_of(write_clip(tmp_path, good_frames(), loop=loop))


@pytest.mark.parametrize("top", [[1, 2], "clip", 3])
def test_top_level_not_an_object(tmp_path, top):
    path = tmp_path / "top.txt"
    path.write_text(json.dumps(top))
    assert "JSON object" in error_of(path)


def test_frames_not_a_list(tmp_path):
    assert "field 'Frames' must be a list" in error_of(write_clip(tmp_path, {"0": identity_frame()}))


def test_frame_not_a_list(tmp_path):
    frames = good_frames()
    frames[2] = 0.5
    msg = error_of(write_clip(tmp_path, frames))
    assert "frame 2, field 'Frames'" in msg and "list of numbers" in msg


@pytest.mark.parametrize("width", [43, 45, 0])
def test_wrong_frame_width(tmp_path, width):
    frames = good_frames()
    frames[3] = (frames[3] + [0.0, 0.0])[:width]
    msg = error_of(write_clip(tmp_path, frames))
    assert "frame 3, field 'Frames'" in msg and f"expected 44 numbers per frame, got {width}" in msg


@pytest.mark.parametrize("value", ["abc", "0.5", None, True, [1.0], {"w": 1}])
def test_non_numeric_entry(tmp_path, value):
    frames = good_frames()
    frames[3][13] = value
    msg = error_of(write_clip(tmp_path, frames))
    assert "frame 3, field 'neck' (columns 12-15)" in msg and "expected a number" in msg


def test_integer_out_of_float_range(tmp_path):
    path = tmp_path / "huge.txt"
    row = json.dumps(identity_frame()).replace("0.9", "1" + "0" * 400, 1)
    path.write_text('{"Loop": "wrap", "Frames": [' + row + "," + json.dumps(identity_frame(0.0)) + "]}")
    msg = error_of(path)
    assert "frame 0, field 'root_pos' (columns 1-3)" in msg and "out of float range" in msg


@pytest.mark.parametrize(
    "column,value,field",
    [(20, float("nan"), "field 'right_knee' (column 20)"), (2, float("inf"), "field 'root_pos' (columns 1-3)"),
     (0, float("-inf"), "field 'dt' (column 0)"), (40, float("nan"), "field 'left_shoulder' (columns 39-42)")],
)
def test_non_finite(tmp_path, column, value, field):
    frames = good_frames()
    frames[4][column] = value  # json.dumps writes NaN / Infinity, which Python's json reads back
    msg = error_of(write_clip(tmp_path, frames))
    assert f"frame 4, {field}" in msg


def test_negative_dt(tmp_path):
    frames = good_frames()
    frames[1][0] = -0.1
    msg = error_of(write_clip(tmp_path, frames))
    assert "frame 1, field 'dt' (column 0)" in msg and "negative" in msg


def test_negative_last_dt(tmp_path):
    frames = good_frames()
    frames[-1][0] = -1.0
    assert "frame 4, field 'dt' (column 0): dt is negative" in error_of(write_clip(tmp_path, frames))


def test_zero_total_duration(tmp_path):
    frames = [identity_frame(0.0) for _ in range(3)]
    msg = error_of(write_clip(tmp_path, frames))
    assert "frame 0, field 'dt' (column 0)" in msg and "total duration 0 s" in msg


def test_zero_interval_inside_clip(tmp_path):
    # a repeated time stamp would make the frame times non-increasing (division by zero when interpolating)
    frames = good_frames()
    frames[2][0] = 0.0
    assert "frame 2, field 'dt' (column 0)" in error_of(write_clip(tmp_path, frames))


def test_duration_overflow(tmp_path):
    frames = good_frames()
    frames[0][0] = frames[1][0] = 1e308
    assert "field 'dt' (column 0): the frame intervals add up" in error_of(write_clip(tmp_path, frames))


def test_dt_lost_in_rounding(tmp_path):
    frames = good_frames()
    frames[0][0] = 1e300
    assert "frame 1, field 'dt' (column 0): dt 0.1 does not advance" in error_of(write_clip(tmp_path, frames))


@pytest.mark.parametrize("n", [0, 1])
def test_too_few_frames(tmp_path, n):
    msg = error_of(write_clip(tmp_path, [identity_frame(0.1)] * n))
    assert f"field 'Frames' needs at least 2 frames, got {n}" in msg


def test_parse_clip_without_file_names_the_clip():
    with pytest.raises(ClipFormatError, match="^memory: invalid JSON"):
        parse_clip("{", name="memory")


# ---------------------------------------------------------------------------------------------------------
# Fuzz: random corruption of a real clip gives a clip or a ClipFormatError, never anything else

JUNK = ["x", "", None, True, float("nan"), float("inf"), -1e308, 1e308, [], [1.0], {}, 0]


def mutate(data: dict, rng: random.Random) -> dict:
    data = copy.deepcopy(data)
    frames = data["Frames"]
    kind = rng.randrange(9)
    i = rng.randrange(len(frames))
    if kind == 0:
        del frames[i][rng.randrange(len(frames[i]))]
    elif kind == 1:
        frames[i].insert(rng.randrange(len(frames[i]) + 1), rng.uniform(-2, 2))
    elif kind == 2:
        frames[i][rng.randrange(len(frames[i]))] = rng.choice(JUNK)
    elif kind == 3:
        start = rng.choice([4, 8, 12, 16, 21, 25, 30, 35, 39])
        frames[i][start : start + 4] = [0.0] * 4
    elif kind == 4:
        frames[i][0] = rng.choice([-0.1, 0.0, 1e-9, 1e300])
    elif kind == 5:
        frames[i] = rng.choice(JUNK)
    elif kind == 6:
        del frames[rng.randrange(len(frames)) :]
    elif kind == 7:
        data[rng.choice(["Loop", "Frames"])] = rng.choice(JUNK + ["wrap", "none"])
    else:
        del data[rng.choice(["Loop", "Frames"])]
    return data


def corrupt_text(text: str, rng: random.Random) -> str:
    kind = rng.randrange(3)
    cut = rng.randrange(len(text))
    if kind == 0:
        return text[:cut]
    if kind == 1:
        return text[:cut] + rng.choice('[]{},:"-e.0xN') + text[cut + 1 :]
    return text[:cut] + text[cut + rng.randrange(1, 40) :]


def test_fuzzed_clips_fail_cleanly(tmp_path):
    rng = random.Random(1234)
    source = find_clip("walk").read_text()
    data = json.loads(source)
    path = tmp_path / "fuzz.txt"
    outcomes = {"clip": 0, "error": 0}
    for case in range(300):
        if case % 3 == 2:
            text = corrupt_text(source, rng)
        else:
            text = json.dumps(mutate(data, rng))
            if rng.random() < 0.2:
                text = corrupt_text(text, rng)
        path.write_text(text)
        try:
            clip = load_clip(path)
        except ClipFormatError as err:
            assert "fuzz.txt" in str(err)
            outcomes["error"] += 1
        else:
            assert np.all(np.isfinite(clip.root_pos)) and np.all(np.isfinite(clip.joint_rot))
            np.testing.assert_allclose(np.linalg.norm(clip.root_rot, axis=-1), 1.0, atol=1e-9)
            assert clip.duration > 0
            outcomes["clip"] += 1
    # both branches must really be exercised for the test to mean anything
    assert outcomes["clip"] > 20 and outcomes["error"] > 150, outcomes
