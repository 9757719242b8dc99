"""Keyframed clip authoring (mimic.authoring.keyframes) and the creatures' authored clips (assets/motions/*.txt).

The clip checks measure the committed files independently of the authoring code: they load each clip with the
loader, put every frame through MuJoCo's own kinematics for the geom heights, and through the motion library for
what the environments see.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest
import torch

from mimic import ASSETS_DIR
from mimic.authoring.keyframes import (
    CreatureModel,
    KeyframeError,
    author_clip,
    clamped_hermite,
    clip_json,
    hinge_mirror_sign,
    interval_stance,
    load_keys,
    mirror_rotvec,
    periodic_hermite,
    stance_mask,
    swing_progress,
)
from mimic.envs.character import load_character
from mimic.envs.factory import build_library
from mimic.motion import rotations as rot
from mimic.motion.clip import CLIP_LAYOUTS, load_clip
from mimic.motion.skeleton import BALL, Skeleton

KEYS_DIR = ASSETS_DIR / "motions" / "keys"
# (character, skill, clip file stem, feet in contact order of the gait)
CLIPS = [
    ("trex", "walk", "trex_walk"),
    ("dragon", "walk", "dragon_walk"),
    ("dragon", "glide", "dragon_glide"),
]
FEET = {"trex": ["left_ankle", "right_ankle"],
        "dragon": ["left_ankle", "left_wrist", "right_ankle", "right_wrist"]}
CONTACT_HEIGHT = 0.01  # m: a foot whose lowest point is below this is on the ground


# ----------------------------------------------------------------------------------------------- curves


def test_periodic_hermite_passes_through_keys_and_closes_the_loop():
    phases = torch.tensor([0.1, 0.45, 0.7], dtype=torch.float64)
    values = torch.tensor([[1.0, -2.0], [3.0, 0.5], [-1.0, 4.0]], dtype=torch.float64)
    assert torch.allclose(periodic_hermite(phases, values, phases), values)
    eps = 1e-6
    ends = periodic_hermite(phases, values, torch.tensor([1.0 - eps, 0.0, eps], dtype=torch.float64))
    assert torch.allclose(ends[0], ends[1], atol=1e-4)  # the value is continuous across the wrap
    slope_before = (ends[1] - ends[0]) / eps
    slope_after = (ends[2] - ends[1]) / eps
    assert torch.allclose(slope_before, slope_after, atol=1e-3)  # and so is the slope
    # Catmull-Rom tangent at the middle key: (p[2] - p[0]) / (t[2] - t[0]).
    around = periodic_hermite(phases, values, torch.tensor([0.45 - eps, 0.45 + eps], dtype=torch.float64))
    expected = (values[2] - values[0]) / (0.7 - 0.1)
    assert torch.allclose((around[1] - around[0]) / (2 * eps), expected, atol=1e-4)


def test_periodic_hermite_two_keys_and_one_key_by_hand():
    # Two keys 0 at 0 and 1 at 0.5: both tangents are 0, so at a quarter of a segment the value is the smoothstep
    # 3 s^2 - 2 s^3 = 0.15625 (s = 0.25), and the second half comes back down symmetrically.
    phases = torch.tensor([0.0, 0.5], dtype=torch.float64)
    values = torch.tensor([[0.0], [1.0]], dtype=torch.float64)
    got = periodic_hermite(phases, values, torch.tensor([0.125, 0.25, 0.875, 1.125], dtype=torch.float64))
    assert torch.allclose(got[:, 0], torch.tensor([0.15625, 0.5, 0.15625, 0.15625], dtype=torch.float64))
    one = periodic_hermite(torch.tensor([0.3]), torch.tensor([[2.0, 5.0]]), torch.tensor([0.0, 0.6]))
    assert torch.equal(one, torch.tensor([[2.0, 5.0], [2.0, 5.0]]))


def test_mirror_rotvec_is_the_reflection_of_the_rotation():
    # Reflecting a rotation across the x-z plane is M R M with M = diag(1, -1, 1).
    v = torch.tensor([[0.3, -0.7, 0.2], [-1.1, 0.4, 0.9]], dtype=torch.float64)
    m = torch.diag(torch.tensor([1.0, -1.0, 1.0], dtype=torch.float64))
    r = rot.roma.rotvec_to_rotmat(v)
    assert torch.allclose(rot.roma.rotvec_to_rotmat(mirror_rotvec(v)), m @ r @ m, atol=1e-12)
    assert torch.equal(mirror_rotvec(torch.tensor([10.0, -20.0, 30.0])), torch.tensor([-10.0, -20.0, -30.0]))


def test_hinge_mirror_sign_from_the_creature_axes():
    assert hinge_mirror_sign((0, -1, 0), (0, -1, 0)) == 1.0  # pitch hinges: same angle both sides
    assert hinge_mirror_sign((0, 0, 1), (0, 0, -1)) == 1.0  # the dragon's wing folds (builder's mirror_axis)
    assert hinge_mirror_sign((1, 0, 0), (1, 0, 0)) == -1.0  # a roll hinge with the same axis: opposite angle
    with pytest.raises(KeyframeError):
        hinge_mirror_sign((0, 0, 1), (1, 0, 0))


def test_stance_mask_and_swing_progress_wrap():
    phases = torch.tensor([0.0, 0.05, 0.1, 0.3, 0.5, 0.7, 0.9])
    assert stance_mask(phases, (0.5, 0.1)).tolist() == [True, True, True, False, True, True, True]
    progress = swing_progress(phases, (0.5, 0.1))  # swing from 0.1 to 0.5
    assert torch.allclose(progress, torch.tensor([0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 0.0]))


def test_leg_chains_end_at_the_branching_body():
    dragon = CreatureModel.from_mjcf(ASSETS_DIR / "characters" / "dragon.xml")
    assert dragon.leg_chain("left_wrist") == ["left_shoulder", "left_elbow", "left_wrist"]
    assert dragon.leg_chain("right_ankle") == ["right_hip", "right_knee", "right_ankle"]
    assert dragon.joint_names == CLIP_LAYOUTS["dragon"].joint_names
    trex = CreatureModel.from_mjcf(ASSETS_DIR / "characters" / "trex.xml")
    assert trex.joint_names == CLIP_LAYOUTS["trex"].joint_names
    assert trex.box_corners["left_ankle"].shape == (8, 3)
    assert np.isclose(trex.box_corners["left_ankle"][:, 2].min(), -0.06)  # foot box: centre -0.03, half 0.03


# ----------------------------------------------------------------------------------------------- keys


def _write_keys(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "probe.yaml"
    path.write_text(text)
    return path


BASE_KEYS = """character: trex
cycle_s: 0.2
speed: 0.5
fps: 30
mirror:
  - {joints: [hip, knee, ankle], shift: 0.5}
feet:
  - {body: left_ankle, stance: [0.0, 0.6], lift: 0.05}
keys:
"""


def test_bad_keys_name_the_problem(tmp_path):
    with pytest.raises(KeyframeError, match="keys\\[0\\].root: unknown channel 'bounce'"):
        load_keys(_write_keys(tmp_path, BASE_KEYS + "  - {phase: 0.0, root: {bounce: 1}}\n"))
    with pytest.raises(KeyframeError, match="a phase must be in \\[0, 1\\)"):
        load_keys(_write_keys(tmp_path, BASE_KEYS + "  - {phase: 1.0, joints: {left_knee: 5}}\n"))
    with pytest.raises(KeyframeError, match="whole number of frames"):
        load_keys(_write_keys(tmp_path, BASE_KEYS.replace("cycle_s: 0.2", "cycle_s: 0.21")
                              + "  - {phase: 0.0, joints: {left_knee: 5}}\n"))
    model = CreatureModel.from_mjcf(ASSETS_DIR / "characters" / "trex.xml")
    unknown = load_keys(_write_keys(tmp_path, BASE_KEYS + "  - {phase: 0.0, joints: {left_toe: [0, 1, 0]}}\n"))
    with pytest.raises(KeyframeError, match="unknown joint 'left_toe'"):
        author_clip(unknown, model, iterations=1)
    both = load_keys(_write_keys(tmp_path, BASE_KEYS + "  - {phase: 0.0, joints: {right_knee: -5}}\n"))
    with pytest.raises(KeyframeError, match="'right_knee' is keyed and also mirrored"):
        author_clip(both, model, iterations=1)
    short = load_keys(_write_keys(tmp_path, BASE_KEYS + "  - {phase: 0.0, joints: {left_hip: [0, 1]}}\n"))
    with pytest.raises(KeyframeError, match="'left_hip' at phase 0 needs 3 value"):
        author_clip(short, model, iterations=1)


def test_mirrored_side_replays_the_keys_half_a_cycle_later(tmp_path):
    # With no clean-up iterations the output is the keys alone: the right hip at phase p is the mirror of the
    # left hip at p - 0.5, and the written file loads with the creature's layout.
    keys = load_keys(_write_keys(tmp_path, BASE_KEYS + "  - {phase: 0.0, joints: {left_hip: [10, -20, 5]}}\n"
                                 "  - {phase: 0.5, joints: {left_hip: [0, 20, 0]}}\n"))
    model = CreatureModel.from_mjcf(ASSETS_DIR / "characters" / "trex.xml")
    clip = author_clip(keys, model, iterations=0)
    assert clip.joint_q.shape == (7, model.skeleton.num_coords)  # 6 frames per cycle + the closing frame
    sk = model.skeleton
    left = sk.coord_start[sk.body_index("left_hip")]
    right = sk.coord_start[sk.body_index("right_hip")]
    got_left = rot.quat_to_rotvec(clip.joint_q[[0, 3], left : left + 4])
    got_right = rot.quat_to_rotvec(clip.joint_q[[3, 0], right : right + 4])
    assert torch.allclose(got_left[0], torch.deg2rad(torch.tensor([10.0, -20.0, 5.0], dtype=torch.float64)))
    assert torch.allclose(got_right, mirror_rotvec(got_left), atol=1e-9)
    assert torch.allclose(clip.joint_q[-1, 0], clip.joint_q[0, 0] + 0.5 * 0.2)
    path = tmp_path / "probe.txt"
    path.write_text(clip_json(clip, model))
    loaded = load_clip(path, layout=CLIP_LAYOUTS["trex"])
    assert loaded.loop and loaded.num_frames == 7 and math.isclose(loaded.duration, 0.2, rel_tol=1e-12)


# ----------------------------------------------------------------------------------------------- the clips


def _clip_joint_q(clip, skeleton: Skeleton) -> np.ndarray:
    """[F, num_coords] skeleton coordinates of a creature clip (its joints are the MJCF's, in MJCF order)."""
    q = np.zeros((clip.num_frames, skeleton.num_coords))
    q[:, 0:3], q[:, 3:7] = clip.root_pos, clip.root_rot
    ball, hinge = 0, 0
    for b, kind in enumerate(skeleton.joint_types[1:], start=1):
        s = skeleton.coord_start[b]
        if kind == BALL:
            q[:, s : s + 4] = clip.joint_rot[:, ball]
            ball += 1
        else:
            q[:, s] = clip.hinge_angle[:, hinge]
            hinge += 1
    return q


def _geom_bottoms(model, joint_q: np.ndarray) -> np.ndarray:
    """[F, ngeom] lowest z of every geom per frame, from MuJoCo's kinematics (qpos is wxyz)."""
    data = mujoco.MjData(model)
    out = np.zeros((joint_q.shape[0], model.ngeom))
    for f, q in enumerate(joint_q):
        qpos = q.copy()
        for j in range(model.njnt):
            kind = int(model.jnt_type[j])  # `np.int32 in (enum, ...)` is always False: compare ints
            if kind in (int(mujoco.mjtJoint.mjJNT_FREE), int(mujoco.mjtJoint.mjJNT_BALL)):
                a = model.jnt_qposadr[j] + (3 if kind == int(mujoco.mjtJoint.mjJNT_FREE) else 0)
                qpos[a : a + 4] = q[[a + 3, a, a + 1, a + 2]]
        data.qpos[:] = qpos
        mujoco.mj_kinematics(model, data)
        for g in range(model.ngeom):
            z, axis_z, size = data.geom_xpos[g, 2], data.geom_xmat[g].reshape(3, 3)[2], model.geom_size[g]
            kind = int(model.geom_type[g])
            if kind == int(mujoco.mjtGeom.mjGEOM_BOX):
                reach = np.abs(axis_z) @ size
            elif kind == int(mujoco.mjtGeom.mjGEOM_CAPSULE):
                reach = abs(axis_z[2]) * size[1] + size[0]
            else:
                reach = size[0]
            out[f, g] = z - reach
    return out


@pytest.fixture(scope="module", params=CLIPS, ids=[c[2] for c in CLIPS])
def authored(request):
    name, skill, stem = request.param
    character = load_character(name)
    path = character.skill_clip_path(skill)
    assert path == (ASSETS_DIR / "motions" / f"{stem}.txt").resolve()
    clip = load_clip(path, layout=CLIP_LAYOUTS[character.clip_layout])
    skeleton = Skeleton.from_mjcf(character.mjcf_path)
    model = mujoco.MjModel.from_xml_path(str(character.mjcf_path))
    q = _clip_joint_q(clip, skeleton)
    bottoms = _geom_bottoms(model, q)
    geom_body = [skeleton.body_names[b - 1] for b in model.geom_bodyid]
    feet = FEET[name]
    foot_z = np.stack([bottoms[:, [g for g, b in enumerate(geom_body) if b == f]].min(1) for f in feet], 1)
    other = bottoms[:, [g for g, b in enumerate(geom_body) if b not in feet]]
    pos, _ = skeleton.forward_kinematics(torch.tensor(q))
    foot_xy = pos[:, [skeleton.body_index(f) for f in feet], :2].numpy()
    return dict(name=name, skill=skill, character=character, clip=clip, skeleton=skeleton, q=q, foot_z=foot_z,
                other_z=other, foot_xy=foot_xy, body_pos=pos.numpy(), keys=load_keys(KEYS_DIR / f"{stem}.yaml"))


def test_clip_loads_loops_and_closes(authored):
    clip, q, sk = authored["clip"], authored["q"], authored["skeleton"]
    keys = authored["keys"]
    assert clip.loop and clip.num_frames == keys.num_frames + 1
    assert math.isclose(clip.duration, keys.cycle_s, rel_tol=1e-9)
    assert math.isclose(clip.fps, keys.fps, rel_tol=1e-6)
    # Last frame against the first frame moved by the cycle's displacement: every body, every rotation.
    shift = q[-1, 0:2] - q[0, 0:2]
    assert math.isclose(shift[0], keys.speed * keys.cycle_s, abs_tol=1e-5) and abs(shift[1]) < 1e-5
    pos, body_rot = sk.forward_kinematics(torch.tensor(q[[0, -1]]))
    pos[0, :, 0:2] += torch.tensor(shift)
    assert float((pos[1] - pos[0]).norm(dim=-1).max()) < 0.01
    assert float(rot.quat_diff_angle(body_rot[0], body_rot[1]).max()) < math.radians(2.0)


def test_no_foot_sinks_and_only_feet_touch(authored):
    assert authored["foot_z"].min() > -0.01, authored["foot_z"].min()
    assert authored["other_z"].min() > 0.03, "a body that ends an episode on contact reaches the ground"


def test_feet_plant_and_alternate(authored):
    foot_z, foot_xy, keys = authored["foot_z"], authored["foot_xy"], authored["keys"]
    on = foot_z < CONTACT_HEIGHT  # [F, feet]
    dt = 1.0 / keys.fps
    both = on[1:] & on[:-1]
    speed = np.linalg.norm(np.diff(foot_xy, axis=0), axis=-1) / dt  # [F - 1, feet]
    assert speed[both].max() < 0.03 * keys.speed + 0.005, speed[both].max()  # planted: ~0 vs the walking speed
    assert (~on).any(0).all(), "every foot must swing"
    assert on.sum(1).min() >= len(FEET[authored["name"]]) // 2, "a walk has no flight phase"
    # Touchdowns (a frame on the ground after one off it): one per foot per cycle, the feet taking turns.
    cycle = on[:-1]  # the closing frame repeats frame 0
    touchdown = [int(np.flatnonzero(cycle[:, i] & ~np.roll(cycle[:, i], 1, 0))[0]) for i in range(on.shape[1])]
    assert all(int((cycle[:, i] & ~np.roll(cycle[:, i], 1, 0)).sum()) == 1 for i in range(on.shape[1]))
    phases = np.array(touchdown) / cycle.shape[0]
    gaps = np.diff(np.concatenate([phases, phases[:1] + 1.0]))  # in FEET order: the gait's footfall order
    expected = 1.0 / len(phases)  # biped: left, right half a cycle apart; quadruped: a four-beat walk
    assert np.allclose(gaps, expected, atol=0.1), phases


def test_root_moves_forward_steadily(authored):
    clip, keys = authored["clip"], authored["keys"]
    vx = np.diff(clip.root_pos[:, 0]) / np.diff(clip.frame_times)
    assert math.isclose(vx.mean(), keys.speed, rel_tol=1e-3)
    assert vx.std() < 0.02 * vx.mean()
    library = build_library(authored["character"], [clip.source], "cpu")
    n = 4 * keys.num_frames
    state = library.sample(torch.zeros(n, dtype=torch.long), torch.arange(n, dtype=torch.float64) / keys.fps)
    com_vx = state.com_vel[:, 0].numpy()  # what the environments see, across cycle boundaries
    assert abs(com_vx.mean() - keys.speed) < 0.05 * keys.speed and com_vx.std() < 0.25 * keys.speed
    assert np.all(np.diff(state.root_pos[:, 0].numpy()) > 0)


# ----------------------------------------------------------------------------------------------- played once


def test_clamped_hermite_is_flat_at_its_ends_and_holds_outside():
    phases = torch.tensor([0.2, 0.5, 1.0], dtype=torch.float64)
    values = torch.tensor([[0.0], [2.0], [1.0]], dtype=torch.float64)
    assert torch.allclose(clamped_hermite(phases, values, phases), values)
    eps = 1e-6
    ends = clamped_hermite(phases, values, torch.tensor([0.2, 0.2 + eps, 1.0 - eps, 1.0], dtype=torch.float64))
    assert abs(float(ends[1, 0] - ends[0, 0])) < 1e-9 and abs(float(ends[3, 0] - ends[2, 0])) < 1e-9
    # The inner key's slope is Catmull-Rom's: (1 - 0) / (1.0 - 0.2).
    around = clamped_hermite(phases, values, torch.tensor([0.5 - eps, 0.5 + eps], dtype=torch.float64))
    assert math.isclose(float(around[1, 0] - around[0, 0]) / (2 * eps), 1.0 / 0.8, rel_tol=1e-4)
    held = clamped_hermite(phases, values, torch.tensor([0.0, 0.1], dtype=torch.float64))
    assert torch.equal(held, torch.zeros(2, 1, dtype=torch.float64))
    # Two keys: the smoothstep between them.
    two = clamped_hermite(torch.tensor([0.0, 1.0]), torch.tensor([[0.0], [1.0]]), torch.tensor([0.25]))
    assert math.isclose(float(two), 0.15625, rel_tol=1e-6)


def test_interval_stance_of_a_clip_played_once():
    phases = torch.tensor([0.0, 0.1, 0.2, 0.3, 0.5, 0.6, 1.0], dtype=torch.float64)
    on, progress, mid = interval_stance(phases, ((0.0, 0.2), (0.6, 1.0)), loop=False)
    assert on.tolist() == [True, True, True, False, False, True, True]
    assert torch.allclose(progress, torch.tensor([0.0, 0.0, 0.0, 0.25, 0.75, 0.0, 0.0], dtype=torch.float64))
    assert torch.allclose(mid[on], torch.tensor([0.1, 0.1, 0.1, 0.8, 0.8], dtype=torch.float64))
    # A looping foot: the same as stance_mask / swing_progress.
    loop_on, loop_progress, _ = interval_stance(phases, ((0.5, 0.1),), loop=True)
    assert torch.equal(loop_on, stance_mask(phases, (0.5, 0.1)))
    assert torch.equal(loop_progress, swing_progress(phases, (0.5, 0.1)))


ONCE_KEYS = """character: trex
loop: false
duration_s: 0.2
fps: 30
feet:
  - {body: left_ankle, stance: [[0.0, 0.3], [0.7, 1.0]], lift: 0.05}
keys:
  - {phase: 0.0, root: {forward: 0.0}, joints: {left_hip: [0, 0, 0]}}
  - {phase: 1.0, root: {forward: 0.3}, joints: {left_hip: [0, 20, 0]}}
"""


def test_a_clip_played_once_keeps_its_ends(tmp_path):
    keys = load_keys(_write_keys(tmp_path, ONCE_KEYS))
    assert not keys.loop and keys.speed == 0.0 and keys.feet[0].stance == ((0.0, 0.3), (0.7, 1.0))
    model = CreatureModel.from_mjcf(ASSETS_DIR / "characters" / "trex.xml")
    clip = author_clip(keys, model, iterations=0)
    assert clip.joint_q.shape == (7, model.skeleton.num_coords)  # 6 frame intervals, both ends
    assert math.isclose(float(clip.joint_q[-1, 0] - clip.joint_q[0, 0]), 0.3, abs_tol=1e-9)  # the forward key
    sk = model.skeleton
    hip = sk.coord_start[sk.body_index("left_hip")]
    last = rot.quat_to_rotvec(clip.joint_q[-1, hip : hip + 4])
    assert torch.allclose(last, torch.deg2rad(torch.tensor([0.0, 20.0, 0.0], dtype=torch.float64)))
    path = tmp_path / "once.txt"
    path.write_text(clip_json(clip, model))
    loaded = load_clip(path, layout=CLIP_LAYOUTS["trex"])
    assert not loaded.loop and loaded.num_frames == 7 and math.isclose(loaded.duration, 0.2, rel_tol=1e-12)


def test_bad_keys_of_a_clip_played_once(tmp_path):
    with pytest.raises(KeyframeError, match="missing field 'duration_s'"):
        load_keys(_write_keys(tmp_path, ONCE_KEYS.replace("duration_s", "cycle_s")))
    with pytest.raises(KeyframeError, match="unknown fields \\['speed'\\]"):
        load_keys(_write_keys(tmp_path, ONCE_KEYS.replace("fps: 30", "fps: 30\nspeed: 1.0")))
    with pytest.raises(KeyframeError, match="intervals must be in order"):
        load_keys(_write_keys(tmp_path, ONCE_KEYS.replace("[[0.0, 0.3], [0.7, 1.0]]", "[[0.7, 1.0], [0.0, 0.3]]")))
    with pytest.raises(KeyframeError, match="must be in \\[0, 1\\]"):
        load_keys(_write_keys(tmp_path, ONCE_KEYS.replace("phase: 1.0", "phase: 1.5")))
    mirrored = ONCE_KEYS.replace("feet:", "mirror:\n  - {joints: [hip], shift: 0.5}\nfeet:")
    with pytest.raises(KeyframeError, match="shift must be 0"):
        load_keys(_write_keys(tmp_path, mirrored))


def test_two_link_ik_reaches_its_target_with_the_joint_toward_the_pole():
    from mimic.authoring.limb_ik import limb_frame, two_link

    base, target, pole = np.zeros(3), np.array([0.3, 0.1, -0.5]), np.array([1.0, 0.0, 0.0])
    for toward_x in (True, False):
        limb = two_link(base, target, pole, 0.42, 0.41, bend_toward_x=toward_x)
        first = limb.frame @ np.array([0.0, 0.0, -1.0])
        middle = base + 0.42 * first
        # the second segment leaves the middle joint along the first's -z turned by the bend toward +-x
        sign = 1.0 if toward_x else -1.0
        second = limb.frame @ np.array([sign * math.sin(limb.bend), 0.0, -math.cos(limb.bend)])
        assert np.allclose(middle + 0.41 * second, target, atol=1e-9) and limb.reach == 0.0
        line = target / np.linalg.norm(target)
        off_line = middle - (middle @ line) * line
        assert off_line @ pole > 0  # the knee / elbow points toward the pole
    far = two_link(base, np.array([0.0, 0.0, -2.0]), pole, 0.42, 0.41, bend_toward_x=False)
    assert math.isclose(far.reach, 2.0 - 0.999 * 0.83, rel_tol=1e-9)
    frame = limb_frame([1.0, 0.0, 0.0], [0.0, 0.0, 1.0])
    assert np.allclose(frame @ [0, 0, -1], [1, 0, 0]) and np.allclose(frame @ [1, 0, 0], [0, 0, 1])
    assert np.allclose(frame.T @ frame, np.eye(3)) and math.isclose(np.linalg.det(frame), 1.0)


def test_the_throw_keys_are_what_their_script_writes():
    from mimic.commands import design_throw_keys as module

    assert module.keys_yaml() == (KEYS_DIR / "humanoid_throw.yaml").read_text()


@pytest.mark.slow
def test_committed_throw_clip_matches_its_keys():
    """assets/motions/humanoid_throw.txt is what scripts/author_creature_clips.py writes from its keys (through
    the humanoid's y-up DeepMimic layout)."""
    from mimic.authoring import retarget

    keys = load_keys(KEYS_DIR / "humanoid_throw.yaml")
    character = load_character("humanoid")
    model = CreatureModel.from_mjcf(character.mjcf_path)
    authored = author_clip(keys, model)
    committed = load_clip(ASSETS_DIR / "motions" / "humanoid_throw.txt", layout=CLIP_LAYOUTS["humanoid3d"])
    sk = model.skeleton
    joint_map = {c: sk.body_names[sk.layout.body_ids[j]] for c, j in character.clip_joint_map.items()}
    times = np.arange(authored.joint_q.shape[0]) / keys.fps
    fresh = retarget.clip_from_joint_q(authored.joint_q, sk, CLIP_LAYOUTS["humanoid3d"], joint_map, times, False, "x")
    assert np.abs(fresh.root_pos - committed.root_pos).max() < 1e-4
    assert np.abs(np.abs((fresh.joint_rot * committed.joint_rot).sum(-1)) - 1.0).max() < 1e-6


@pytest.mark.slow
@pytest.mark.parametrize("stem", [c[2] for c in CLIPS])
def test_committed_clip_matches_its_keys(stem):
    """The committed file is what scripts/author_creature_clips.py writes from the committed keys (up to the
    optimizer's float round-off on another machine)."""
    keys = load_keys(KEYS_DIR / f"{stem}.yaml")
    model = CreatureModel.from_mjcf(ASSETS_DIR / "characters" / f"{keys.character}.xml")
    fresh = np.array(json.loads(clip_json(author_clip(keys, model), model))["Frames"])
    committed = np.array(json.loads((ASSETS_DIR / "motions" / f"{stem}.txt").read_text())["Frames"])
    assert fresh.shape == committed.shape and np.abs(fresh - committed).max() < 1e-4


# ----------------------------------------------------------------------------------------------- physics


@pytest.mark.parametrize("character", ["trex", "dragon"])
def test_holding_the_reference_keeps_the_creature_up(character):
    from mimic.envs.factory import make_env
    from tests.env_config import compose_config

    env = make_env(compose_config(f"character={character}", "skill=walk", "env.rsi=true", "env.et=true",
                                  "env.residual_action=false"), num_envs=2)
    td = env.reset()
    for _ in range(int(math.ceil(0.5 * env.settings.policy_hz))):
        ref = env.library.sample(env.clip_ids, env.motion_time + env.policy_dt)
        td["action"] = env.action_map.targets_to_action(ref.joint_q[:, 7:])
        td = env.step(td)["next"].clone()
        assert not bool(td["terminated"].any()), f"the {character} fell while tracking its walk"
