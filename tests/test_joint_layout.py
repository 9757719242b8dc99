import torch

from tests.character_states import HUMANOID_JOINTS, humanoid_layout


def test_humanoid_offsets():
    layout = humanoid_layout()
    assert layout.names == tuple(HUMANOID_JOINTS)
    assert layout.num_joints == 12
    assert layout.num_coords == 7 + 8 * 4 + 4 == 43
    assert layout.num_dofs == 6 + 8 * 3 + 4 == 34
    assert (layout.num_actuated_coords, layout.num_actuated_dofs) == (36, 28)
    # chest, neck, right_shoulder are balls at coords 7, 11, 15; right_elbow is the hinge at 19.
    assert layout.ball_q_idx[:3, 0].tolist() == [7, 11, 15]
    assert layout.hinge_q_idx.tolist() == [19, 24, 29, 38]
    assert layout.ball_qd_idx[:3, 0].tolist() == [6, 9, 12]
    assert layout.hinge_qd_idx.tolist() == [15, 19, 23, 30]
    assert layout.ball_q_idx[-1].tolist() == [39, 40, 41, 42]
    assert layout.index_of("left_knee") == 10
    # The welded wrists take no coordinates: the right elbow (body 4) is followed by the left shoulder (body 6).
    assert layout.body_ids[3:5] == (4, 6) and layout.coord_start[3:5] == (19, 20)
    assert layout.dofs_per_joint == tuple(3 if t == "ball" else 1 for t in layout.types)


def test_scatter_puts_values_in_joint_order():
    layout = humanoid_layout()
    balls = torch.arange(8.0)[None]
    hinges = -torch.arange(1.0, 5.0)[None]
    out = layout.scatter(balls, hinges)
    assert out[0, layout.ball_ids].tolist() == balls[0].tolist()
    assert out[0, layout.hinge_ids].tolist() == hinges[0].tolist()
    assert out[0, layout.index_of("right_elbow")] == -1.0 and out[0, layout.index_of("chest")] == 0.0


def test_layout_follows_the_skeleton_to_its_device():
    from mimic import ASSETS_DIR
    from mimic.motion.skeleton import Skeleton

    skeleton = Skeleton.from_mjcf(ASSETS_DIR / "characters" / "humanoid.xml").to("meta")
    assert skeleton.layout.ball_q_idx.device.type == "meta"
    assert skeleton.layout.coord_start == humanoid_layout().coord_start
