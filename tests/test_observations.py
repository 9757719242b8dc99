import math

import torch

from mimic.envs.observations import (
    mimic_observation,
    mimic_observation_dim,
    points_to_heading_frame,
    rotations_to_heading_frame,
    vectors_to_heading_frame,
)
from mimic.motion.rotations import quat_diff_angle, quat_identity
from tests.character_states import HUMANOID_BODIES, axis_angle, humanoid_layout, move_whole_character, random_state

LAYOUT = humanoid_layout()
B = HUMANOID_BODIES
# Column ranges of the documented layout.
POS, ROT = slice(2, 2 + 3 * B), slice(2 + 3 * B, 2 + 7 * B)
LIN, ANG = slice(2 + 7 * B, 2 + 10 * B), slice(2 + 10 * B, 2 + 13 * B)


def obs_of(state, phase=None):
    phase = torch.linspace(0.0, 0.9, state.batch_size) if phase is None else phase
    return mimic_observation(state, phase)


def test_humanoid_dimension_and_layout():
    state = random_state(LAYOUT, n=5, seed=0)
    phase = torch.tensor([0.0, 0.25, 0.5, 0.75, 0.99])
    obs = obs_of(state, phase)
    assert obs.shape == (5, 197) == (5, mimic_observation_dim(B))
    torch.testing.assert_close(obs[:, 0], phase)
    torch.testing.assert_close(obs[:, 1], state.root_pos[:, 2])
    torch.testing.assert_close(obs[:, POS][:, :3], torch.zeros(5, 3))  # the root relative to itself
    quats = obs[:, ROT].reshape(5, B, 4)
    assert torch.all(quats[..., 3] >= 0)
    torch.testing.assert_close(quats.norm(dim=-1), torch.ones(5, B))
    # Canonicalization changes the sign only: each entry is the same rotation as heading^-1 * body_rot.
    assert torch.all(quat_diff_angle(quats, rotations_to_heading_frame(state.body_rot, state.root_rot)) < 1e-3)


def test_unrotated_root_gives_plain_offsets():
    state = random_state(LAYOUT, n=3, seed=1)
    state.root_rot = quat_identity(3)
    obs = obs_of(state)
    torch.testing.assert_close(obs[:, POS].reshape(3, B, 3), state.body_pos - state.root_pos[:, None])
    torch.testing.assert_close(obs[:, LIN].reshape(3, B, 3), state.body_lin_vel)
    torch.testing.assert_close(obs[:, ANG].reshape(3, B, 3), state.body_ang_vel)


def test_hand_computed_quarter_turn():
    # Root facing +y (heading +90 deg): a point 1 m along world +y lies 1 m ahead (+x) in the heading frame.
    root_rot = axis_angle([0.0, 0.0, 1.0], math.pi / 2).expand(1, 4)
    root_pos = torch.tensor([[5.0, 5.0, 1.0]])
    p = points_to_heading_frame(torch.tensor([[[5.0, 6.0, 1.5]]]), root_pos, root_rot)
    torch.testing.assert_close(p, torch.tensor([[[1.0, 0.0, 0.5]]]))
    v = vectors_to_heading_frame(torch.tensor([[1.0, 0.0, 0.0]]), root_rot)
    torch.testing.assert_close(v, torch.tensor([[0.0, -1.0, 0.0]]))


def test_invariant_to_ground_translation_and_yaw():
    state = random_state(LAYOUT, n=6, seed=2)
    base = obs_of(state)
    for yaw, shift in [(0.0, [3.0, -2.0, 0.0]), (1.3, [0.0, 0.0, 0.0]), (-2.7, [-10.0, 4.0, 0.0])]:
        moved = move_whole_character(state, axis_angle([0.0, 0.0, 1.0], yaw), torch.tensor(shift))
        torch.testing.assert_close(obs_of(moved), base, atol=1e-5, rtol=0)


def test_changes_under_pitch_roll_and_height():
    state = random_state(LAYOUT, n=6, seed=3)
    base = obs_of(state)
    for axis in ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]):
        tilted = move_whole_character(state, axis_angle(axis, 0.3), torch.zeros(3))
        diff = (obs_of(tilted) - base).abs()
        assert torch.all(diff[:, ROT].amax(-1) > 1e-2)  # every env sees the tilt
    lifted = obs_of(move_whole_character(state, quat_identity(), torch.tensor([0.0, 0.0, 0.4])))
    torch.testing.assert_close(lifted[:, 1], base[:, 1] + 0.4)
    torch.testing.assert_close(lifted[:, 2:], base[:, 2:], atol=1e-5, rtol=0)
