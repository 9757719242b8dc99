import pytest
import torch

from mimic.envs.joint_layout import JointLayout
from tests.character_states import humanoid_layout


def test_humanoid_offsets():
    layout = humanoid_layout()
    assert layout.num_joints == 12
    assert layout.num_coords == 7 + 8 * 4 + 4 == 43
    assert layout.num_dofs == 6 + 8 * 3 + 4 == 34
    # chest, neck, right_shoulder are balls at coords 7, 11, 15; right_elbow is the hinge at 19.
    assert layout.ball_q_idx[:3, 0].tolist() == [7, 11, 15]
    assert layout.hinge_q_idx.tolist() == [19, 24, 29, 38]
    assert layout.ball_qd_idx[:3, 0].tolist() == [6, 9, 12]
    assert layout.hinge_qd_idx.tolist() == [15, 19, 23, 30]
    assert layout.ball_q_idx[-1].tolist() == [39, 40, 41, 42]
    assert layout.index_of("left_knee") == 10


def test_scatter_puts_values_in_joint_order():
    layout = JointLayout.from_types(["hinge", "ball", "hinge"])
    out = layout.scatter(torch.tensor([[5.0]]), torch.tensor([[1.0, 2.0]]))
    assert out.tolist() == [[1.0, 5.0, 2.0]]


def test_rejects_unknown_types_and_name_count():
    with pytest.raises(ValueError, match="unknown joint types"):
        JointLayout.from_types(["ball", "slide"])
    with pytest.raises(ValueError, match="names"):
        JointLayout.from_types(["ball"], ["a", "b"])
