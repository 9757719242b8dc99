"""Root sync (mimic.envs.root_sync): the planar motion of a reference, the cycle boundary, and the env's reference
following its character at each new cycle of a looping clip, in training and evaluation envs alike."""

import math

import pytest
import torch

from mimic.envs.factory import make_env
from mimic.envs.root_sync import ReferenceRootSync, new_cycle, planar_moved, yaw_quat
from mimic.motion.rotations import heading_angle, quat_mul
from tests.character_states import humanoid_layout, random_state
from tests.env_config import compose_config


# ------------------------------------------------------------------------------------------- pure functions
def states(n, seed=0):
    return random_state(humanoid_layout(), n, seed=seed)


def test_yaw_quat_is_a_turn_about_z():
    q = yaw_quat(torch.tensor([0.0, math.pi / 2]))
    assert torch.allclose(q, torch.tensor([[0.0, 0.0, 0.0, 1.0], [0.0, 0.0, math.sin(math.pi / 4),
                                                                  math.cos(math.pi / 4)]]), atol=1e-7)


def test_a_shift_moves_positions_only():
    state = states(3)
    offset = torch.tensor([[1.0, -2.0, 0.0], [0.5, 0.25, 0.0], [0.0, 0.0, 0.0]])
    moved = planar_moved(state, offset)
    assert torch.allclose(moved.root_pos, state.root_pos + offset)
    assert torch.allclose(moved.joint_q[:, 0:3], state.root_pos + offset)
    assert torch.allclose(moved.body_pos, state.body_pos + offset[:, None])
    assert torch.allclose(moved.com_pos, state.com_pos + offset)
    for same in ("root_rot", "body_rot", "root_lin_vel", "root_ang_vel", "body_lin_vel", "body_ang_vel", "com_vel",
                 "joint_qd"):
        assert torch.equal(getattr(moved, same), getattr(state, same)), same
    assert torch.equal(moved.joint_q[:, 3:], state.joint_q[:, 3:])
    assert torch.equal(state.joint_q[:, 0:3], state.root_pos)  # the input is left as it was


def test_a_quarter_turn_by_hand():
    """p -> R_z(90 deg) p + offset: (1, 0, 0.9) -> (0, 1, 0.9) + offset; a velocity (1, 0, 0) -> (0, 1, 0); the root
    rotation (identity) -> the turn; joint-local coordinates unchanged."""
    state = states(1)
    state.joint_q[:, 0:3] = torch.tensor([1.0, 0.0, 0.9])
    state.joint_q[:, 3:7] = torch.tensor([0.0, 0.0, 0.0, 1.0])
    state.root_pos, state.root_rot = state.joint_q[:, 0:3], state.joint_q[:, 3:7]
    state.joint_qd[:, 0:3] = torch.tensor([1.0, 0.0, 0.0])
    state.root_lin_vel = state.joint_qd[:, 0:3]
    state.com_vel = torch.tensor([[0.0, 2.0, 0.5]])
    moved = planar_moved(state, torch.tensor([[10.0, 20.0, 0.0]]), torch.tensor([math.pi / 2]))
    assert torch.allclose(moved.root_pos, torch.tensor([[10.0, 21.0, 0.9]]), atol=1e-6)
    assert torch.allclose(moved.root_lin_vel, torch.tensor([[0.0, 1.0, 0.0]]), atol=1e-6)
    assert torch.allclose(moved.joint_qd[:, 0:3], moved.root_lin_vel)
    assert torch.allclose(moved.com_vel, torch.tensor([[-2.0, 0.0, 0.5]]), atol=1e-6)
    assert torch.allclose(moved.root_rot, yaw_quat(torch.tensor([math.pi / 2])), atol=1e-6)
    turn = yaw_quat(torch.tensor([math.pi / 2]))
    assert torch.allclose(moved.body_rot, quat_mul(turn[:, None], state.body_rot), atol=1e-6)
    assert torch.allclose(moved.body_pos[0, 1], torch.stack([-state.body_pos[0, 1, 1], state.body_pos[0, 1, 0],
                                                             state.body_pos[0, 1, 2]]) + torch.tensor([10.0, 20.0, 0]),
                          atol=1e-5)
    assert torch.equal(moved.joint_q[:, 7:], state.joint_q[:, 7:])
    assert torch.equal(moved.joint_qd[:, 6:], state.joint_qd[:, 6:])


def test_new_cycle_only_for_looping_clips_at_their_boundary():
    durations = torch.tensor([1.0, 1.0, 1.0, 2.0], dtype=torch.float64)
    loop = torch.tensor([True, True, False, True])
    before = torch.tensor([0.98, 0.5, 0.98, 3.99], dtype=torch.float64)
    after = before + 1 / 30
    assert new_cycle(durations, loop, before, after).tolist() == [True, False, False, True]


def test_sync_puts_the_reference_root_on_the_character_and_composes():
    sync = ReferenceRootSync(2, "cpu", position=True, rotation=False)
    ref, character = states(2), states(2, seed=1)
    sync.sync(torch.tensor([True, False]), character, ref)
    moved = sync.apply(ref)
    assert torch.allclose(moved.root_pos[0, :2], character.root_pos[0, :2])
    assert moved.root_pos[0, 2] == ref.root_pos[0, 2]  # the height is the reference's
    assert torch.equal(moved.root_pos[1], ref.root_pos[1])  # not due: untouched
    # A second sync against the same character is already there: nothing moves.
    before = sync.offset.clone()
    sync.sync(torch.tensor([True, True]), character, ref.clone())
    assert torch.allclose(sync.apply(ref).root_pos[:, :2], character.root_pos[:, :2], atol=1e-6)
    assert torch.allclose(sync.offset[0], before[0], atol=1e-6)
    sync.reset(torch.tensor([0]))
    assert torch.equal(sync.apply(ref).root_pos[0], ref.root_pos[0])


def test_sync_with_rotation_turns_the_heading_about_the_reference_root():
    sync = ReferenceRootSync(3, "cpu", position=True, rotation=True)
    ref, character = states(3), states(3, seed=1)
    sync.sync(torch.ones(3, dtype=torch.bool), character, ref)
    moved = sync.apply(ref)
    assert torch.allclose(moved.root_pos[:, :2], character.root_pos[:, :2], atol=1e-5)
    turn = torch.remainder(heading_angle(moved.root_rot) - heading_angle(character.root_rot) + math.pi, 2 * math.pi)
    assert torch.allclose(turn, torch.full((3,), math.pi), atol=1e-4)
    # Rigid: distances between bodies are kept.
    d0 = (ref.body_pos[:, 1] - ref.body_pos[:, 2]).norm(dim=-1)
    d1 = (moved.body_pos[:, 1] - moved.body_pos[:, 2]).norm(dim=-1)
    assert torch.allclose(d0, d1, atol=1e-5)


# ------------------------------------------------------------------------------------------------ the env
def walk_env(*overrides, num_envs=2, eval_mode=False):
    cfg = compose_config("env.rsi=false", "env.et=false", *overrides)
    return make_env(cfg, num_envs=num_envs, eval_mode=eval_mode)


def shift_character(env, env_ids, dx):
    """Move the characters of ``env_ids`` by dx along x, pose and velocities kept."""
    state = env.sim.get_state()
    q, qd = state.joint_q[env_ids].clone(), state.joint_qd[env_ids].clone()
    q[:, 0] += dx
    env.sim.reset_envs(env_ids, q, qd)


def steps_to_first_boundary(env):
    duration = float(env.library.durations[0])
    return int(math.floor(duration * env.settings.policy_hz + 1e-9)) + 1


@pytest.mark.parametrize("eval_mode", [False, True])
def test_the_reference_follows_the_character_at_a_new_cycle(eval_mode):
    env = walk_env("env.sync_root_position=true", eval_mode=eval_mode)
    td = env.reset()
    k = steps_to_first_boundary(env)
    for i in range(k):
        if i == 5:
            shift_character(env, torch.tensor([0]), 0.6)  # env 0 strays from its reference
        td["action"] = torch.zeros(2, env.action_spec.shape[-1])
        td = env.step(td)["next"].clone()
        raw = env.library.sample(env.clip_ids, env.motion_time)
        ref = env.reference_state()
        if i < k - 1:  # before the boundary the reference is the library's
            assert torch.equal(ref.root_pos, raw.root_pos), i
    state = env.sim.get_state()
    assert torch.allclose(ref.root_pos[:, :2], state.root_pos[:, :2], atol=1e-5)
    # Nothing else of the reference changes: joint rotations, heights, phase.
    assert torch.equal(ref.joint_q[:, 3:], raw.joint_q[:, 3:])
    assert torch.equal(ref.root_pos[:, 2], raw.root_pos[:, 2])
    assert torch.allclose(ref.body_pos[..., 2], raw.body_pos[..., 2])
    assert torch.equal(ref.body_rot, raw.body_rot)
    # env 0's reference moved with its character, 0.6 m farther than env 1's
    assert float(env.root_sync.offset[0, 0] - env.root_sync.offset[1, 0]) > 0.3
    # An env that restarts mid-cycle starts clean; the other keeps its sync.
    kept = env.root_sync.offset[1].clone()
    env.reset(td.update({"_reset": torch.tensor([[True], [False]])}))
    assert torch.equal(env.root_sync.offset[0], torch.zeros(3))
    assert torch.equal(env.root_sync.offset[1], kept)
    assert torch.equal(env.reference_state().root_pos[0], env.library.sample(env.clip_ids, env.motion_time).root_pos[0])


def test_on_by_default_and_switchable():
    assert walk_env(num_envs=1).root_sync.enabled
    env = walk_env("env.sync_root_position=false", num_envs=1)
    assert not env.root_sync.enabled
    td = env.reset()
    shift_character(env, torch.tensor([0]), 0.6)
    for _ in range(steps_to_first_boundary(env)):
        td["action"] = torch.zeros(1, env.action_spec.shape[-1])
        td = env.step(td)["next"].clone()
    ref = env.reference_state()
    assert torch.equal(ref.root_pos, env.library.sample(env.clip_ids, env.motion_time).root_pos)


def test_non_looping_clips_are_untouched():
    env = walk_env("skill=kick", "env.sync_root_position=true", "env.sync_root_rotation=true", num_envs=1)
    assert not bool(env.library.loop[0])
    td = env.reset()
    shift_character(env, torch.tensor([0]), 0.6)
    for _ in range(steps_to_first_boundary(env) - 2):  # up to the clip's end
        td["action"] = torch.zeros(1, env.action_spec.shape[-1])
        td = env.step(td)["next"].clone()
    assert torch.equal(env.root_sync.offset, torch.zeros(1, 3))
    assert torch.equal(env.root_sync.yaw, torch.zeros(1))


def test_the_sync_is_part_of_the_resume_state():
    env = walk_env("env.sync_root_position=true", "env.sync_root_rotation=true")
    env.reset()
    env.root_sync.offset[:] = torch.tensor([0.3, -0.2, 0.0])
    env.root_sync.yaw[:] = 0.25
    state = env.get_resume_state()
    other = walk_env("env.sync_root_position=true", "env.sync_root_rotation=true")
    other.reset()
    other.set_resume_state(state)
    assert torch.equal(other.root_sync.offset, env.root_sync.offset)
    assert torch.equal(other.root_sync.yaw, env.root_sync.yaw)
    # A checkpoint from before the sync existed holds none: the identity.
    legacy = {k: v for k, v in state.items() if not k.startswith("root_sync.")}
    other.set_resume_state(legacy)
    assert torch.equal(other.root_sync.offset, torch.zeros(2, 3))


def test_tracking_termination_ends_an_episode_that_strays():
    overrides = ("env.et=true", "skill.fall_contact_bodies=[]")
    for distance, ends in ((None, False), (1.0, True), (5.0, False)):
        extra = () if distance is None else (f"env.tracking_termination_m={distance}",)
        env = make_env(compose_config("env.rsi=false", *overrides, *extra), num_envs=2)
        td = env.reset()
        shift_character(env, torch.tensor([1]), 2.0)  # env 1 is 2 m from its reference
        td["action"] = torch.zeros(2, env.action_spec.shape[-1])
        out = env.step(td)["next"]
        assert out["terminated"].reshape(-1).tolist() == [False, ends], distance
        assert out["fell"].reshape(-1).tolist() == [False, ends], distance
