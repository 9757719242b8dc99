"""MotionLibrary: exact frames, slerp between frames, body poses that are FK of the sampled joints, velocities that
are the derivatives of the sampled poses, cycles, clamping, phase."""

import numpy as np
import pytest
import torch

from mimic import ASSETS_DIR
from mimic.envs.character import load_character
from mimic.envs.factory import build_library
from mimic.motion import rotations as rot
from mimic.motion.clip import CLIP_LAYOUTS, MotionClip, load_clip
from mimic.motion.library import MotionLibrary, MotionLibraryError, frames_joint_q
from mimic.motion.skeleton import Skeleton

CLIP_JOINTS = {j: j for j in ["chest", "neck", "right_hip", "right_knee", "right_ankle", "right_shoulder",
                              "right_elbow", "left_hip", "left_knee", "left_ankle", "left_shoulder",
                              "left_elbow"]}


@pytest.fixture(scope="module")
def skeleton():
    return Skeleton.from_mjcf(ASSETS_DIR / "characters" / "humanoid.xml")


@pytest.fixture(scope="module")
def clips():
    return [load_clip(n) for n in ("walk", "kick", "roll", "backflip")]


@pytest.fixture(scope="module")
def lib(clips, skeleton):
    return MotionLibrary(clips, skeleton, CLIP_JOINTS)


def frame_q(clip, skeleton):
    return torch.tensor(frames_joint_q(clip, skeleton, CLIP_JOINTS), dtype=torch.float32)


def test_frame_times_return_frames_exactly(lib, clips, skeleton):
    for c, clip in enumerate(clips):
        q = frame_q(clip, skeleton)
        frames = torch.arange(0, clip.num_frames - 1, 3)
        times = torch.tensor(clip.frame_times[frames.numpy()], dtype=torch.float64)
        s = lib.sample(torch.full_like(frames, c), times)
        torch.testing.assert_close(s.joint_q, q[frames], atol=1e-6, rtol=0)
        pos, wrot = skeleton.forward_kinematics(q[frames])
        torch.testing.assert_close(s.body_pos, pos, atol=1e-5, rtol=0)
        assert float(rot.quat_diff_angle(s.body_rot, wrot).max()) < 1e-4


def test_half_way_is_the_slerp(lib, clips, skeleton):
    clip = clips[3]  # backflip: 16 fps, large rotations between frames
    q = frame_q(clip, skeleton)
    f = 10
    t = 0.5 * (clip.frame_times[f] + clip.frame_times[f + 1])
    s = lib.sample(torch.tensor([3]), torch.tensor([t], dtype=torch.float64))
    chest = skeleton.coord_start[skeleton.body_index("chest")]
    expect = rot.quat_slerp(q[f, chest : chest + 4], q[f + 1, chest : chest + 4], torch.tensor(0.5))
    assert float(rot.quat_diff_angle(s.joint_q[0, chest : chest + 4], expect)) < 1e-5
    # a hand slerp at 1/2: the normalized sum of the two (sign-aligned) quaternions
    a, b = q[f, 3:7], q[f + 1, 3:7]
    b = b if float((a * b).sum()) >= 0 else -b
    half = (a + b) / (a + b).norm()
    assert float(rot.quat_diff_angle(s.root_rot[0], half)) < 1e-5
    torch.testing.assert_close(s.root_pos[0], 0.5 * (q[f, 0:3] + q[f + 1, 0:3]), atol=1e-6, rtol=0)


def test_velocities_are_frame_differences(lib, clips, skeleton):
    """Joint rates are constant over interval [t_f, t_f+1]: the finite difference of the joints at its two ends.
    Body and COM velocities vary inside it (they are those of FK of the interpolated joints), so it is their mean
    over the interval that is the finite difference of the poses at its ends."""
    walk = clips[0]
    f = torch.tensor([3, 11, 20, 30])
    t0 = torch.tensor(walk.frame_times[f.numpy()], dtype=torch.float64)
    t1 = torch.tensor(walk.frame_times[(f + 1).numpy()], dtype=torch.float64)
    ids = torch.zeros(4, dtype=torch.long)
    a, b, mid = lib.sample(ids, t0), lib.sample(ids, t1), lib.sample(ids, 0.3 * t0 + 0.7 * t1)
    dt = (t1 - t0).float()[:, None]
    for bi, jt in enumerate(skeleton.joint_types):
        s, d = skeleton.coord_start[bi], skeleton.dof_start[bi]
        if jt == "ball":
            qa, qb = a.joint_q[:, s : s + 4], b.joint_q[:, s : s + 4]
            wj = rot.quat_to_rotvec(rot.quat_canonical(rot.quat_mul(qb, rot.quat_conj(qa)))) / dt
            torch.testing.assert_close(mid.joint_qd[:, d : d + 3], wj, atol=1e-3, rtol=1e-4)
        elif jt == "hinge":
            torch.testing.assert_close(mid.joint_qd[:, d], (b.joint_q[:, s] - a.joint_q[:, s]) / dt[:, 0],
                                       atol=1e-3, rtol=1e-4)
    wr = rot.quat_to_rotvec(rot.quat_canonical(rot.quat_mul(b.root_rot, rot.quat_conj(a.root_rot)))) / dt
    torch.testing.assert_close(mid.root_ang_vel, wr, atol=1e-3, rtol=1e-4)
    # the mean over the interval (trapezoid rule on 201 samples, open at the far end so that every sample lies in
    # [t_f, t_f+1) and reads that interval's rates) against the displacement between its ends
    u = torch.linspace(0.0, 1.0, 201, dtype=torch.float64)[:, None]
    grid = (t0 + u * (t1 - t0)).reshape(-1)
    grid = torch.minimum(grid, torch.nextafter(t1, t0).repeat(201))
    s = lib.sample(ids.repeat(201), grid)
    mean_vel = torch.trapezoid(s.body_lin_vel.view(201, 4, -1, 3), dx=1.0 / 200, dim=0)
    com_a = skeleton.body_com_world(a.body_pos, a.body_rot)
    com_b = skeleton.body_com_world(b.body_pos, b.body_rot)
    torch.testing.assert_close(mean_vel, (com_b - com_a) / dt[:, :, None], atol=2e-3, rtol=1e-3)
    mean_com_vel = torch.trapezoid(s.com_vel.view(201, 4, 3), dx=1.0 / 200, dim=0)
    torch.testing.assert_close(mean_com_vel, (b.com_pos - a.com_pos) / dt, atol=2e-3, rtol=1e-3)
    # the root's linear velocity is that of its centre of mass (Newton's free-joint convention)
    torch.testing.assert_close(mid.root_lin_vel, mid.body_lin_vel[:, 0])


def test_walk_cycles_carry_root_forward(lib, clips):
    walk = clips[0]
    T = walk.duration
    cycles = torch.tensor([0, 1, 7], dtype=torch.float64)
    ids = torch.zeros(3, dtype=torch.long)
    for tau in (0.0, 0.4):
        s = lib.sample(ids, cycles * T + tau)
        step = s.root_pos[1] - s.root_pos[0]
        assert float(step[0]) == pytest.approx(1.24, abs=0.01)  # along its heading (+x)
        assert abs(float(step[1])) < 0.01 and abs(float(step[2])) < 1e-6
        torch.testing.assert_close(s.root_pos[2] - s.root_pos[0], 7 * step, atol=1e-4, rtol=0)
        # everything else about the pose is periodic
        torch.testing.assert_close(s.joint_q[2, 3:], s.joint_q[0, 3:], atol=1e-5, rtol=0)
        torch.testing.assert_close(s.body_pos[2] - s.body_pos[0], (7 * step).expand(15, 3), atol=1e-4, rtol=0)
        torch.testing.assert_close(s.joint_qd[2], s.joint_qd[0])


def test_non_looping_clip_clamps(lib, clips):
    kick = clips[1]
    assert not bool(lib.loop[1])
    end = lib.sample(torch.tensor([1]), torch.tensor([kick.duration], dtype=torch.float64))
    times = torch.tensor([kick.duration + 0.5, 10 * kick.duration], dtype=torch.float64)
    past = lib.sample(torch.tensor([1, 1]), times)
    torch.testing.assert_close(past.joint_q, end.joint_q.expand(2, -1))
    torch.testing.assert_close(past.body_pos, end.body_pos.expand(2, -1, -1))


def test_phase(lib, clips):
    walk, kick = clips[0], clips[1]
    T = walk.duration
    ids = torch.zeros(4, dtype=torch.long)
    ph = lib.phase(ids, torch.tensor([0.0, 0.25 * T, 3.5 * T, T], dtype=torch.float64))
    torch.testing.assert_close(ph, torch.tensor([0.0, 0.25, 0.5, 0.0]), atol=1e-6, rtol=0)
    pk = lib.phase(torch.tensor([1, 1]), torch.tensor([0.5 * kick.duration, 2 * kick.duration], dtype=torch.float64))
    assert float(pk[0]) == pytest.approx(0.5, abs=1e-6)
    assert 0.99 < float(pk[1]) < 1.0


def test_roll_uneven_frame(lib, clips):
    """roll has one 0.0327 s frame: times after it still land on the right frames."""
    roll = clips[2]
    q = torch.tensor(roll.frame_times)
    f = int(torch.argmax(q.diff()))
    t = torch.tensor([roll.frame_times[f + 1], roll.frame_times[f + 5]], dtype=torch.float64)
    s = lib.sample(torch.tensor([2, 2]), t)
    ref = frame_q(roll, lib.skeleton)
    torch.testing.assert_close(s.joint_q, ref[[f + 1, f + 5]], atol=1e-6, rtol=0)


def test_mixed_batch_and_device(lib):
    ids = torch.tensor([0, 1, 2, 3, 0])
    t = torch.tensor([0.2, 0.3, 0.4, 0.5, 0.2], dtype=torch.float64)
    s = lib.sample(ids, t)
    assert s.joint_q.shape == (5, 43) and s.body_pos.shape == (5, 15, 3) and s.joint_qd.shape == (5, 34)
    torch.testing.assert_close(s.joint_q[0], s.joint_q[4])
    assert bool(s.is_finite().all())
    norms = s.body_rot.norm(dim=-1)
    torch.testing.assert_close(norms, torch.ones_like(norms), atol=1e-5, rtol=0)


def test_joint_map_errors(clips, skeleton):
    with pytest.raises(MotionLibraryError, match="tail"):
        MotionLibrary(clips[:1], skeleton, {**CLIP_JOINTS, "chest": "tail"})
    with pytest.raises(MotionLibraryError, match="wing"):
        MotionLibrary(clips[:1], skeleton, {**CLIP_JOINTS, "wing": "chest"})
    with pytest.raises(MotionLibraryError, match="hinge"):
        MotionLibrary(clips[:1], skeleton, {**CLIP_JOINTS, "right_knee": "right_hip"})
    with pytest.raises(MotionLibraryError, match="at least one"):
        MotionLibrary([], skeleton, CLIP_JOINTS)


# ---------------------------------------------------------------- against a slow, independent reference
def reference_sample(clips, skeleton, clip_ids, times):
    """Sampling written the obvious way, to check the library's tables against: per clip, the interval by numpy
    searchsorted, rot.quat_slerp of every rotation (the arc from acos of the dot product, per sample, where the
    library precomputes it per node), lerp of the rest, the cycle shift on the x/y positions; then, in float64,
    Skeleton FK of exactly those joints, and velocities as the derivative of that pose along the interval (a
    central difference in the interval fraction, one-sided at its ends, where the rates jump)."""
    n = len(clip_ids)
    out = {}
    ball = [b for b, t in enumerate(skeleton.joint_types) if t == "ball"]
    hinge = [b for b, t in enumerate(skeleton.joint_types) if t == "hinge"]
    hq = [skeleton.coord_start[b] for b in hinge]
    for c, clip in enumerate(clips):
        sel = (clip_ids == c).nonzero().squeeze(1)
        if len(sel) == 0:
            continue
        q = torch.tensor(frames_joint_q(clip, skeleton, CLIP_JOINTS))
        ft, T = clip.frame_times, clip.duration
        t = times[sel].numpy()
        cycles = np.floor(t / T) if clip.loop else np.zeros_like(t)
        tau = np.clip(t - cycles * T, 0.0, T)
        f = np.clip(np.searchsorted(ft, tau, side="right") - 1, 0, clip.num_frames - 2)
        a = torch.tensor(np.clip((tau - ft[f]) / (ft[f + 1] - ft[f]), 0.0, 1.0))
        dt = torch.tensor(ft[f + 1] - ft[f])
        f = torch.tensor(f)
        shift = torch.tensor(cycles)[:, None] * (q[-1, 0:2] - q[0, 0:2])

        def pose(a, q=q, f=f, shift=shift):
            jq = torch.lerp(q[f], q[f + 1], a[:, None])
            for s in [3] + [skeleton.coord_start[b] for b in ball]:
                jq[:, s : s + 4] = rot.quat_slerp(q[f, s : s + 4], q[f + 1, s : s + 4], a)
            jq[:, 0:2] += shift
            pos, wrot = skeleton.forward_kinematics(jq)
            return jq, pos, wrot, skeleton.body_com_world(pos, wrot), skeleton.center_of_mass(pos, wrot)

        jq, pos, wrot, _, com = pose(a)
        eps = 1e-6
        lo, hi = (a - eps).clamp(min=0.0), (a + eps).clamp(max=1.0)
        (_, _, r_lo, bc_lo, c_lo), (_, _, r_hi, bc_hi, c_hi) = pose(lo), pose(hi)
        span = ((hi - lo) * dt)[:, None]
        values = {
            "joint_q": jq,
            "body_pos": pos,
            "body_rot": wrot,
            "com_pos": com,
            "hinge_qd": (q[f + 1][:, hq] - q[f][:, hq]) / dt[:, None],
            "body_lin_vel": (bc_hi - bc_lo) / span[:, :, None],
            "body_ang_vel": rot.quat_to_rotvec(rot.quat_canonical(rot.quat_mul(r_hi, rot.quat_conj(r_lo))))
            / span[:, :, None],
            "com_vel": (c_hi - c_lo) / span,
        }
        for k, v in values.items():
            if k not in out:
                out[k] = torch.full((n,) + v.shape[1:], float("nan"), dtype=torch.float64)
            out[k][sel] = v
    return out


def assert_matches_reference(lib, clips, skeleton, clip_ids, times, pose_atol, vel_rtol):
    """joint_q is the interpolated pose up to float32 rounding (positions reach a few metres). The bodies carry the
    library's cubic between nodes as well: ``pose_atol`` [m and rad]; velocities are
    compared relative to their scale (up to 1e5 on the random clips below)."""
    s = lib.sample(clip_ids, times)
    ref = reference_sample(clips, skeleton, clip_ids, times)
    hinge_dofs = [skeleton.dof_start[b] for b, t in enumerate(skeleton.joint_types) if t == "hinge"]
    got = {"joint_q": s.joint_q, "body_pos": s.body_pos, "body_rot": s.body_rot, "com_pos": s.com_pos,
           "hinge_qd": s.joint_qd[:, hinge_dofs], "body_lin_vel": s.body_lin_vel, "body_ang_vel": s.body_ang_vel,
           "com_vel": s.com_vel}
    # rotations by angle: the library's body quaternions keep one sign along a clip, FK's need not
    angle = rot.quat_diff_angle(s.body_rot.double(), ref["body_rot"])
    assert float(angle.max()) < pose_atol, f"body_rot: {float(angle.max())} rad"
    del got["body_rot"]
    for k in ("body_lin_vel", "body_ang_vel", "com_vel"):
        # per 3-vector, relative to its length: a small component of a fast body's velocity is no scale
        err = (got.pop(k).double() - ref[k]).norm(dim=-1)
        bound = 1e-3 + vel_rtol * ref[k].norm(dim=-1)
        assert bool((err <= bound).all()), f"{k}: worst error / bound {float((err / bound).max()):.3g}"
    for k, v in got.items():
        atol = 1e-5 if k in ("joint_q", "hinge_qd") else pose_atol
        torch.testing.assert_close(v.double(), ref[k], atol=atol, rtol=1e-5, msg=lambda m, k=k: f"{k}: {m}")


def test_matches_reference_on_random_times(lib, clips, skeleton):
    g = torch.Generator().manual_seed(0)
    n = 4000
    ids = torch.randint(0, len(clips), (n,), generator=g)
    dur = torch.tensor([c.duration for c in clips], dtype=torch.float64)
    times = (torch.rand(n, generator=g, dtype=torch.float64) * 3.5 - 0.5) * dur[ids]
    # exact frame times and clip ends, where the interval lookup and the weights must be exact
    frame_ids = torch.cat([torch.full((c.num_frames,), i) for i, c in enumerate(clips)])
    frame_times = torch.cat([torch.tensor(c.frame_times) for c in clips])
    ids = torch.cat([ids, frame_ids, torch.arange(len(clips))])
    times = torch.cat([times, frame_times, dur])
    assert_matches_reference(lib, clips, skeleton, ids, times, pose_atol=1e-4, vel_rtol=1e-3)


def _random_unit_quats(g, *shape):
    q = torch.randn(*shape, 4, generator=g, dtype=torch.float64)
    return q / q.norm(dim=-1, keepdim=True)


def test_irregular_frames_and_arcs_match_reference(clips, skeleton):
    """Frame intervals spanning four decades (the grid lookup needs several steps), arcs from 0 to the largest
    (random rotations), repeated frames and 1e-6 rad steps."""
    walk = clips[0]
    g = torch.Generator().manual_seed(1)
    nf = 60
    dt = torch.exp(torch.empty(nf - 1, dtype=torch.float64).uniform_(np.log(1e-3), np.log(0.1), generator=g))
    dt[7] = 1e-5
    frame_times = np.concatenate([[0.0], np.cumsum(dt.numpy())])
    root_rot = _random_unit_quats(g, nf)
    joint_rot = _random_unit_quats(g, nf, len(walk.ball_names))
    for f in (10, 11, 30):  # zero arcs
        joint_rot[f + 1], root_rot[f + 1] = joint_rot[f], root_rot[f]
    tiny = rot.quat_from_rotvec(torch.tensor([1e-6, 0.0, 0.0], dtype=torch.float64))
    joint_rot[21] = rot.quat_mul(joint_rot[20], tiny.expand_as(joint_rot[20]))
    random_clips = [
        MotionClip(name=f"random_{loop}", source="", loop=loop, frame_times=frame_times,
                   root_pos=torch.randn(nf, 3, generator=g, dtype=torch.float64).numpy(),
                   root_rot=root_rot.numpy(), joint_names=walk.joint_names, joint_types=walk.joint_types,
                   joint_rot=joint_rot.numpy(),
                   hinge_angle=torch.randn(nf, len(walk.hinge_names), generator=g, dtype=torch.float64).numpy())
        for loop in (True, False)
    ]
    lib = MotionLibrary(random_clips, skeleton, CLIP_JOINTS)
    assert lib._lookup_steps > 1
    n = 4000
    ids = torch.randint(0, 2, (n,), generator=g)
    T = random_clips[0].duration
    times = torch.rand(n, generator=g, dtype=torch.float64) * 3.0 * T - 0.2 * T
    near = torch.tensor(frame_times).repeat(2)[:, None] + torch.tensor([0.0, 1e-9, -1e-9, 5e-6])
    ids = torch.cat([ids, torch.arange(2).repeat_interleave(nf)[:, None].expand_as(near).reshape(-1)])
    times = torch.cat([times, near.reshape(-1).clamp(min=0.0)])
    assert_matches_reference(lib, random_clips, skeleton, ids, times, pose_atol=1e-4, vel_rtol=1e-3)


def test_nan_time_gives_nan_pose_not_an_index_error(lib):
    nan = float("nan")
    s = lib.sample(torch.tensor([0, 1]), torch.tensor([nan, 0.1], dtype=torch.float64))
    assert bool(s.joint_q[0].isnan().all()) and bool(s.joint_q[1].isfinite().all())


# ---------------------------------------------------------------- every shipped clip: the reference is one pose
@pytest.fixture(scope="module", params=["humanoid", "atlas", "dragon", "trex"])
def shipped(request):
    """(library of every clip in the character's skill table, those clips), built as the environments build it."""
    character = load_character(request.param)
    files = [str(character.skill_clip_path(s)) for s in sorted(character.skills)]
    clips = [load_clip(f, layout=CLIP_LAYOUTS[character.clip_layout]) for f in files]
    return build_library(character, files, "cpu"), clips


def _inside_intervals(clip, fractions):
    t = torch.tensor(clip.frame_times)
    return torch.cat([t[:-1] + a * (t[1:] - t[:-1]) for a in fractions])


def test_shipped_body_poses_are_fk_of_the_sampled_joints(shipped):
    """Body positions, rotations and the COM equal Skeleton FK of the sampled joint_q within 1 mm and 1e-3 rad,
    between frames (where a lerp of per-frame bodies was 16 cm off on backflip) and at any time, looping cycles
    included: the FK is of the shifted root, and the shift is the clip's last-minus-first ground-plane step."""
    lib, clips = shipped
    sk = lib.skeleton
    g = torch.Generator().manual_seed(0)
    for c, clip in enumerate(clips):
        T = clip.duration
        inside = _inside_intervals(clip, (0.5, 0.25, 0.9))
        times = torch.cat([inside, torch.tensor(clip.frame_times),
                           (torch.rand(400, generator=g, dtype=torch.float64) * 3.7 - 0.2) * T])
        if clip.loop:
            times = torch.cat([times, inside[: len(inside) // 3] + 5 * T])
        s = lib.sample(torch.full_like(times, c, dtype=torch.long), times)
        pos, wrot = sk.forward_kinematics(s.joint_q)
        err_pos = float((s.body_pos - pos).norm(dim=-1).max())
        err_rot = float(rot.quat_diff_angle(s.body_rot, wrot).max())
        err_com = float((s.com_pos - sk.center_of_mass(pos, wrot)).norm(dim=-1).max())
        assert err_pos < 1e-3 and err_com < 1e-3 and err_rot < 1e-3, (clip.name, err_pos, err_com, err_rot)
        norms = s.body_rot.norm(dim=-1)
        torch.testing.assert_close(norms, torch.ones_like(norms), atol=1e-5, rtol=0)
        if clip.loop:
            k = torch.tensor([0.0, 1.0, 2.0, 5.0], dtype=torch.float64)
            t = (0.37 * T + k * T)
            cyc = lib.sample(torch.full((4,), c), t)
            step = torch.tensor(clip.root_pos[-1, 0:2] - clip.root_pos[0, 0:2], dtype=torch.float32)
            shift = torch.nn.functional.pad(k.float()[:, None] * step, (0, 1))
            torch.testing.assert_close(cyc.joint_q[:, 0:3], cyc.joint_q[:1, 0:3] + shift, atol=1e-4, rtol=0)
            torch.testing.assert_close(cyc.joint_q[:, 3:], cyc.joint_q[:1, 3:].expand(4, -1), atol=1e-5, rtol=0)
            torch.testing.assert_close(cyc.body_pos, cyc.body_pos[:1] + shift[:, None], atol=1e-4, rtol=0)


def test_shipped_velocities_are_derivatives_of_the_sampled_poses(shipped):
    """Body COM velocities, the COM velocity and body angular velocities against a central finite difference
    (h = 1 ms) of the sampled body COM positions, COM and body rotations: per 3-vector, |v - fd| <= max(2 % |v|,
    0.02 m/s or rad/s) in the Euclidean norm. Joint rates jump at frames, and so do these velocities, so the times
    are 0.3, 0.5 and 0.7 of the way through every frame interval: the difference's +-0.5 ms never reaches a frame
    (the shortest interval of a shipped clip is 1/60 s), while the nodes the library interpolates between (which
    may lie anywhere inside an interval) are not avoided."""
    lib, clips = shipped
    sk = lib.skeleton
    h = 1e-3
    for c, clip in enumerate(clips):
        assert 0.3 * float(np.diff(clip.frame_times).min()) > h
        t = _inside_intervals(clip, (0.3, 0.5, 0.7))
        ids = torch.full_like(t, c, dtype=torch.long)
        s, lo, hi = lib.sample(ids, t), lib.sample(ids, t - h / 2), lib.sample(ids, t + h / 2)
        turn = rot.quat_canonical(rot.quat_mul(hi.body_rot, rot.quat_conj(lo.body_rot)))
        fd = {
            "body_lin_vel": (sk.body_com_world(hi.body_pos, hi.body_rot) - sk.body_com_world(lo.body_pos, lo.body_rot))
            / h,
            "com_vel": (hi.com_pos - lo.com_pos) / h,
            "body_ang_vel": rot.quat_to_rotvec(turn) / h,
        }
        for k, d in fd.items():
            v = getattr(s, k)
            err = (v - d).norm(dim=-1)
            bound = torch.clamp(0.02 * v.norm(dim=-1), min=0.02)
            assert bool((err <= bound).all()), (clip.name, k, float((err / bound).max()))
