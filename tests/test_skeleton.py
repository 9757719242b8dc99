"""Batched torch FK against Newton's own eval_fk on the humanoid."""

import numpy as np
import pytest
import torch

from mimic import ASSETS_DIR
from mimic.motion import rotations as rot
from mimic.motion.clip import load_clip
from mimic.motion.skeleton import BALL, FIXED, FREE, HINGE, Skeleton, SkeletonError

HUMANOID = ASSETS_DIR / "characters" / "humanoid.xml"
CLIP_JOINTS = ["chest", "neck", "right_hip", "right_knee", "right_ankle", "right_shoulder", "right_elbow",
               "left_hip", "left_knee", "left_ankle", "left_shoulder", "left_elbow"]


@pytest.fixture(scope="module")
def skeleton():
    return Skeleton.from_mjcf(HUMANOID)


@pytest.fixture(scope="module")
def newton_model():
    newton = pytest.importorskip("newton")
    import warp as wp

    wp.config.quiet = True
    b = newton.ModelBuilder()
    newton.solvers.SolverMuJoCo.register_custom_attributes(b)
    b.add_mjcf(str(HUMANOID))
    return b.finalize(device="cpu")


def newton_fk(model, joint_q: torch.Tensor) -> np.ndarray:
    import newton

    state = model.state()
    state.joint_q.assign(joint_q.double().numpy().astype(np.float32))
    newton.eval_fk(model, state.joint_q, state.joint_qd, state)
    return state.body_q.numpy()


def random_joint_q(sk: Skeleton, gen: torch.Generator) -> torch.Tensor:
    q = torch.zeros(sk.num_coords)
    q[0:3] = torch.randn(3, generator=gen)
    q[3:7] = rot.quat_normalize(torch.randn(4, generator=gen))
    for b, t in enumerate(sk.joint_types):
        s = sk.coord_start[b]
        if t == BALL:
            q[s : s + 4] = rot.quat_normalize(torch.randn(4, generator=gen))
        elif t == HINGE:
            q[s] = torch.rand(1, generator=gen) * 6 - 3
    return q


def test_structure(skeleton):
    assert skeleton.num_bodies == 15
    assert skeleton.joint_types.count(BALL) == 8
    assert skeleton.joint_types.count(HINGE) == 4
    assert skeleton.joint_types.count(FIXED) == 2
    assert skeleton.joint_types[0] == FREE and skeleton.parents[0] == -1
    assert skeleton.num_coords == 43 and skeleton.num_dofs == 34
    assert skeleton.total_mass == pytest.approx(45.0, abs=1e-3)
    assert all(p < b for b, p in enumerate(skeleton.parents))


def test_zero_pose_by_hand(skeleton):
    """T-pose: the neck sits .236151 + .223894 m above the root; the right knee .084887 m to the right (-y) of
    the root and .421546 m below it (DeepMimic offsets, y-up converted to z-up)."""
    q = torch.zeros(1, skeleton.num_coords)
    q[0, 6] = 1.0
    for b, t in enumerate(skeleton.joint_types):
        if t == BALL:
            q[0, skeleton.coord_start[b] + 3] = 1.0
    pos, _ = skeleton.forward_kinematics(q)
    neck = pos[0, skeleton.body_index("neck")]
    knee = pos[0, skeleton.body_index("right_knee")]
    torch.testing.assert_close(neck, torch.tensor([0.0, 0.0, 0.236151 + 0.223894]), atol=1e-5, rtol=0)
    torch.testing.assert_close(knee, torch.tensor([0.0, -0.084887, -0.421546]), atol=1e-5, rtol=0)


def test_fk_matches_newton_random(skeleton, newton_model):
    gen = torch.Generator().manual_seed(0)
    qs = torch.stack([random_joint_q(skeleton, gen) for _ in range(8)])
    pos, wrot = skeleton.forward_kinematics(qs)
    for i in range(qs.shape[0]):
        ref = newton_fk(newton_model, qs[i])
        np.testing.assert_allclose(pos[i].numpy(), ref[:, 0:3], atol=1e-5)
        ang = rot.quat_diff_angle(torch.tensor(ref[:, 3:7]), wrot[i])
        assert float(ang.max()) < 1e-5


def test_fk_matches_newton_on_clip_frames(skeleton, newton_model):
    from mimic.motion.library import frames_joint_q

    for name in ("walk", "backflip", "cartwheel"):
        clip = load_clip(name)
        q = torch.tensor(frames_joint_q(clip, skeleton, {j: j for j in CLIP_JOINTS}), dtype=torch.float32)
        frames = q[:: max(1, clip.num_frames // 5)]
        pos, _ = skeleton.forward_kinematics(frames)
        for i in range(frames.shape[0]):
            ref = newton_fk(newton_model, frames[i])
            np.testing.assert_allclose(pos[i].numpy(), ref[:, 0:3], atol=1e-5)


def test_center_of_mass_by_hand(skeleton):
    """COM of the T-pose from the notes' masses and COM offsets, summed by hand along z."""
    q = torch.zeros(1, skeleton.num_coords)
    q[0, 6] = 1.0
    for b, t in enumerate(skeleton.joint_types):
        if t == BALL:
            q[0, skeleton.coord_start[b] + 3] = 1.0
    pos, wrot = skeleton.forward_kinematics(q)
    com = skeleton.center_of_mass(pos, wrot)[0]
    chest, neck = 0.236151, 0.236151 + 0.223894
    shoulder_z = chest + 0.2435
    hip, knee, ankle = 0.0, -0.421546, -0.421546 - 0.40987
    z = (6 * 0.07 + 14 * (chest + 0.12) + 2 * (neck + 0.175)
         + 2 * (4.5 * (hip - 0.21) + 3 * (knee - 0.20) + 1 * (ankle - 0.0225))
         + 2 * (1.5 * (shoulder_z - 0.14) + 1 * (shoulder_z - 0.274788 - 0.12)
                + 0.5 * (shoulder_z - 0.274788 - 0.258947))) / 45.0
    assert float(com[2]) == pytest.approx(z, abs=1e-5)
    assert abs(float(com[1])) < 1e-6


def test_bad_mjcf(tmp_path):
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco><worldbody><body name='a'><joint type='slide'/><geom size='.1'/></body>"
                   "</worldbody></mujoco>")
    with pytest.raises(SkeletonError, match="slide"):
        Skeleton.from_mjcf(bad)
    broken = tmp_path / "broken.xml"
    broken.write_text("<mujoco><worldbody>")
    with pytest.raises(SkeletonError, match="broken.xml"):
        Skeleton.from_mjcf(broken)
