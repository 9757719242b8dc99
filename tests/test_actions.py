import math

import pytest
import roma
import torch

from mimic.envs.actions import ActionMap
from mimic.motion.rotations import quat_diff_angle
from tests.character_states import HUMANOID_JOINTS, humanoid_layout

LAYOUT = humanoid_layout()
# Limits with the humanoid's spans (DeepMimic's theta scale 0.5/span): chest 2.4, neck 2, shoulders 6.25 / 4.63,
# hips 4.13, ankles 3.14, knees [-3.14, 0], elbows [0, 3.14].
LIMITS = {
    "chest": (-1.2, 1.2), "neck": (-1.0, 1.0),
    "right_shoulder": (-3.14, 3.11), "right_elbow": (0.0, 3.14),
    "left_shoulder": (-2.0, 2.63), "left_elbow": (0.0, 3.14),
    "right_hip": (-2.57, 1.56), "right_knee": (-3.14, 0.0), "right_ankle": (-1.57, 1.57),
    "left_hip": (-2.57, 1.56), "left_knee": (-3.14, 0.0), "left_ankle": (-1.57, 1.57),
}
AMAP = ActionMap(LAYOUT, [LIMITS[n] for n in HUMANOID_JOINTS])
BALL = AMAP.ball_idx  # [8, 4] columns of (theta, axis) / the target quaternion
HINGE = AMAP.hinge_idx


def test_dimensions_and_bounds():
    assert AMAP.action_dim == 36
    assert torch.equal(AMAP.low, -torch.ones(36)) and torch.equal(AMAP.high, torch.ones(36))
    lo, hi = AMAP.physical_bounds()
    assert lo[BALL[0, 0]].item() == pytest.approx(-4.8) and hi[BALL[0, 0]].item() == pytest.approx(4.8)
    knee = HINGE[2]  # right_knee
    assert (lo[knee].item(), hi[knee].item()) == (pytest.approx(-7.85), pytest.approx(4.71))
    assert hi[BALL[0, 3]].item() == pytest.approx(1.2)  # axis z: offset 0.2


def test_zero_action_is_identity_and_mid_range():
    targets = AMAP(torch.zeros(3, 36))
    torch.testing.assert_close(targets[:, BALL], torch.tensor([0.0, 0.0, 0.0, 1.0]).expand(3, 8, 4))
    torch.testing.assert_close(targets[:, HINGE], torch.tensor([1.57, 1.57, -1.57, -1.57]).expand(3, 4))


def test_zero_axis_is_nan_free():
    a = torch.zeros(2, 36)
    a[:, BALL[:, 0]] = 0.5
    a[:, BALL[:, 3]] = -0.2  # cancels the offset: a zero axis with a non-zero angle
    targets = AMAP(a)
    assert torch.isfinite(targets).all()
    torch.testing.assert_close(targets[:, BALL], torch.tensor([0.0, 0.0, 0.0, 1.0]).expand(2, 8, 4))
    tiny = a.clone()
    tiny[:, BALL[:, 3]] = -0.2 + 1e-7
    assert torch.isfinite(AMAP(tiny)).all()


def test_one_joint_by_hand():
    a = torch.zeros(1, 36)
    a[0, BALL[0]] = torch.tensor([0.25, 3.0, 0.0, -0.2])  # chest: theta = 0.25 * 4.8 = 1.2 about +x
    a[0, HINGE[2]] = 0.5  # right knee: -1.57 + 0.5 * 6.28 = 1.57
    t = AMAP(a)
    torch.testing.assert_close(t[0, BALL[0]], torch.tensor([math.sin(0.6), 0.0, 0.0, math.cos(0.6)]))
    torch.testing.assert_close(t[0, HINGE[2]], torch.tensor(1.57))


@pytest.mark.parametrize("axis_length", [0.8, 1.0])
def test_action_round_trip(axis_length):
    g = torch.Generator().manual_seed(0)
    n = 64
    axis = torch.nn.functional.normalize(torch.randn(n, 8, 3, generator=g), dim=-1)
    theta = 0.05 + (math.pi - 0.1) * torch.rand(n, 8, generator=g)
    a = torch.empty(n, 36)
    a[:, BALL[:, 0]] = theta / AMAP.ball_angle_range
    a[:, BALL[:, 1:]] = axis_length * axis - AMAP.axis_offset
    a[:, HINGE] = torch.rand(n, 4, generator=g) * 2.0 - 1.0
    back = AMAP.targets_to_action(AMAP(a), axis_length=axis_length)
    torch.testing.assert_close(back, a, atol=1e-4, rtol=0)


def test_reference_pose_as_action():
    g = torch.Generator().manual_seed(1)
    n = 64
    targets = torch.empty(n, 36)
    targets[:, BALL] = roma.random_unitquat((n, 8), generator=g)
    lo, hi = AMAP.limits[LAYOUT.hinge_ids].T
    targets[:, HINGE] = lo + (hi - lo) * torch.rand(n, 4, generator=g)
    a = AMAP.targets_to_action(targets)
    # Every pose within the limits is reachable inside the normalized bounds, so clipping changes nothing.
    assert torch.all(a.abs() <= 1.0)
    again = AMAP(a.clamp(-1.0, 1.0))
    assert torch.all(quat_diff_angle(again[:, BALL], targets[:, BALL]) < 1e-3)
    torch.testing.assert_close(again[:, HINGE], targets[:, HINGE])


def test_rejects_bad_limits():
    with pytest.raises(ValueError, match="limits"):
        ActionMap(LAYOUT, [(0.0, 1.0)] * 11)
    with pytest.raises(ValueError, match="hi > lo"):
        ActionMap(LAYOUT, [(1.0, 0.0)] * 12)
