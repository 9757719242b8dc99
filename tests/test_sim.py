"""The Newton simulator (mimic.envs.sim) and both its backends on the DeepMimic humanoid, CPU only.

"one_world" (MuJoCo C) tests are cheap; "worlds" (MuJoCo-Warp on CPU) costs ~0.1 s per policy step at N <= 4
once Warp's kernel cache is warm (its first use compiles for ~30 s).
"""

from __future__ import annotations

import dataclasses
import math

import pytest
import torch

from mimic.config import EnvCfg
from mimic.envs.character import load_character
from mimic.envs.factory import build_library
from mimic.envs.sim import Simulator
from mimic.envs.sim.backend import SimBackend
from mimic.envs.sim.newton_adapter import newton_ctrl_into
from mimic.motion.rotations import (
    quat_conj,
    quat_diff_angle,
    quat_from_rotvec,
    quat_mul,
    quat_rotate,
    quat_to_rotvec,
)

CH = load_character("humanoid")
ANKLES = [CH.body_index("right_ankle"), CH.body_index("left_ankle")]
# On its back: root rotated -90 deg about y, so the body's up axis points to -x and its front (+x) up.
ON_BACK = torch.tensor([0.0, -math.sin(math.pi / 4), 0.0, math.cos(math.pi / 4)])


# Simulator's own keywords; make() puts every other one into the EnvCfg.
SIM_OPTIONS = ("contact_bodies", "ground", "env_origins", "ball", "env_spacing", "friction", "graph")


def make(n, character=CH, **kw) -> Simulator:
    options = {k: kw.pop(k) for k in SIM_OPTIONS if k in kw}
    return Simulator(character, EnvCfg(num_envs=n, **kw), **options)


def coord(joint: str) -> int:
    """First coordinate of an actuated joint in the target layout (joint_q without the root's 7)."""
    return CH.layout.coord_start[CH.joint_index(joint)] - 7


def rest_pose(sim: Simulator) -> torch.Tensor:
    return sim.get_state().joint_q.clone()


def states_equal(a, b) -> bool:
    return all(torch.equal(getattr(a, f), getattr(b, f)) for f in ("joint_q", "joint_qd", "body_pos", "body_rot",
                                                                     "body_lin_vel", "body_ang_vel"))


def swaying_targets(rest: torch.Tensor, k: int) -> torch.Tensor:
    """Rest pose with the chest swaying about x and both knees bending: a moving but standing character."""
    t = rest[:, 7:].clone()
    c = coord("chest")
    t[:, c : c + 4] = quat_from_rotvec(torch.tensor([0.3 * math.sin(k / 4), 0.0, 0.0]))
    t[:, coord("right_knee")] = -0.3 * (1 + math.sin(k / 3))
    t[:, coord("left_knee")] = -0.3 * (1 + math.cos(k / 3))
    return t


# ------------------------------------------------------------------ construction


@pytest.mark.parametrize("layout", ["one_world", "worlds"])
@pytest.mark.parametrize("n", [1, 4])
def test_construction(layout, n):
    sim = make(n, layout=layout, shard_size=2)
    assert isinstance(sim.backend, SimBackend)
    assert (sim.num_envs, sim.num_bodies, sim.num_coords, sim.num_dofs) == (n, 15, 43, 34)
    assert sim.body_names == list(CH.body_names)
    assert sim.skeleton.total_mass == pytest.approx(45.0)
    s = sim.get_state()
    assert s.joint_q.shape == (n, 43) and s.joint_qd.shape == (n, 34) and s.body_pos.shape == (n, 15, 3)
    # Env-local positions: every character stands at the origin at the MJCF's root height.
    torch.testing.assert_close(s.root_pos, torch.tensor([[0.0, 0.0, 0.881416]]).expand(n, 3))
    torch.testing.assert_close(s.joint_q[:, :3], s.root_pos)
    # The whole-body COM of the rest pose, by hand from the MJCF: sum of m_b * (origin_b + com_b) / 45 kg.
    z = 0.881416
    com_z = (6 * (z + 0.07) + 14 * (z + 0.236151 + 0.12) + 2 * (z + 0.236151 + 0.223894 + 0.175)
             + 2 * 1.5 * (z + 0.236151 + 0.2435 - 0.14) + 2 * 1.0 * (z + 0.236151 + 0.2435 - 0.274788 - 0.12)
             + 2 * 0.5 * (z + 0.236151 + 0.2435 - 0.274788 - 0.258947) + 2 * 4.5 * (z - 0.21)
             + 2 * 3 * (z - 0.421546 - 0.2) + 2 * 1 * (z - 0.421546 - 0.40987 - 0.0225)) / 45
    assert s.com_pos[:, 2] == pytest.approx(torch.full((n,), com_z), abs=1e-5)
    sim.set_targets(s.joint_q[:, 7:].clone())
    sim.step()
    after = sim.get_state()
    assert after.is_finite().all()
    assert (after.root_pos[:, 2] > 0.8).all()  # still standing after one policy step


# ------------------------------------------------------------------ conventions


def test_pd_targets_follow_joint_q_convention():
    """In free fall gravity does not act on the posture, so the PD drives alone set the joint coordinates: after
    1 s each joint's joint_q is at its target, and the hip body's rotation relative to the root equals it."""
    sim = make(1)
    q = rest_pose(sim)
    q[:, 2] = 10.0
    sim.reset_envs(torch.tensor([0]), q, torch.zeros(1, 34))
    targets = q[:, 7:].clone()
    balls = {"right_hip": [0.5, 0.0, 0.0], "left_hip": [0.0, 0.5, 0.0], "chest": [0.0, 0.0, 0.3],
             "right_shoulder": [0.3, 0.0, 0.4]}
    for joint, rotvec in balls.items():
        targets[:, coord(joint) : coord(joint) + 4] = quat_from_rotvec(torch.tensor(rotvec))
    hinges = {"right_knee": -0.5, "left_elbow": 0.5}
    for joint, angle in hinges.items():
        targets[:, coord(joint)] = angle
    sim.set_targets(targets)
    for _ in range(30):
        sim.step()
    s = sim.get_state()
    assert s.root_pos[0, 2] > 4.0  # still in the air
    for joint in balls:
        c = coord(joint) + 7
        assert quat_diff_angle(s.joint_q[0, c : c + 4], targets[0, c - 7 : c - 3]) < 0.05, joint
    for joint, angle in hinges.items():
        assert s.joint_q[0, coord(joint) + 7].item() == pytest.approx(angle, abs=0.05), joint
    hip, root = CH.body_index("right_hip"), CH.body_index("root")
    relative = quat_mul(quat_conj(s.body_rot[0, root]), s.body_rot[0, hip])
    assert quat_diff_angle(relative, targets[0, coord("right_hip") : coord("right_hip") + 4]) < 0.05


def test_velocities_are_com_linear_and_world_angular():
    """body_lin_vel is the velocity of each body's COM (world), body_ang_vel the world angular velocity: both
    match central differences of the simulated poses; com_vel follows free fall exactly. Passive (no PD), so
    the motion is smooth at the difference's scale (the stiff ankle damping would not be)."""
    dt = 1 / 2000
    zero = torch.zeros(28)
    passive = dataclasses.replace(CH, kp=zero, kd=zero, torque_limit=zero + 1.0)
    sim = make(1, passive, substeps=1, policy_hz=round(1 / dt))
    q = rest_pose(sim)
    q[:, 2] = 5.0
    for joint, angle in {"right_knee": -1.0, "left_knee": -1.0, "right_elbow": 1.0, "left_elbow": 1.0}.items():
        q[:, coord(joint) + 7] = angle  # away from the hinge limits, whose impulses are not smooth
    qd = torch.zeros(1, 34)
    qd[0, :6] = torch.tensor([0.5, -0.3, 1.0, 2.0, -1.0, 3.0])  # root COM velocity and spin
    qd[0, 6:] = 0.5 * torch.sin(torch.arange(28.0))  # joints moving too
    sim.reset_envs(torch.tensor([0]), q, qd)
    sim.set_targets(q[:, 7:])
    frames, vel0 = [], sim.get_state().com_vel.clone()
    for _ in range(3):
        sim.step()
        frames.append(sim.get_state().clone())
    prev, mid, nxt = frames

    def com_of(s):
        return s.body_pos + quat_rotate(s.body_rot, CH.body_coms)

    fd_lin = (com_of(nxt) - com_of(prev)) / (2 * dt)
    torch.testing.assert_close(mid.body_lin_vel, fd_lin, atol=5e-3, rtol=0)
    fd_ang = quat_to_rotvec(quat_mul(nxt.body_rot, quat_conj(prev.body_rot))) / (2 * dt)
    torch.testing.assert_close(mid.body_ang_vel, fd_ang, atol=5e-3, rtol=0)
    # The joints' internal forces cancel: the COM keeps its horizontal velocity and falls at g.
    expected = vel0 + torch.tensor([0.0, 0.0, -9.81 * 2 * dt])
    torch.testing.assert_close(mid.com_vel, expected, atol=2e-3, rtol=0)
    torch.testing.assert_close(mid.root_lin_vel, mid.body_lin_vel[:, 0])


# ------------------------------------------------------------------ resets


def test_partial_reset_changes_only_those_envs():
    a, b = make(4, shard_size=2), make(4, shard_size=2)  # envs 1 and 2 sit in different shards
    rest = rest_pose(a)
    for k in range(5):
        for sim in (a, b):
            sim.set_targets(swaying_targets(rest, k))
            sim.step()
    q = rest[:2].clone()
    q[:, :3] += torch.tensor([0.5, -0.2, 0.3])
    qd = torch.zeros(2, 34)
    qd[:, 2] = 1.0
    before = a.get_state().clone()
    a.reset_envs(torch.tensor([1, 2]), q, qd)
    s = a.get_state()
    torch.testing.assert_close(s.joint_q[1:3], q)
    torch.testing.assert_close(s.joint_qd[1:3], qd)
    # Forward kinematics ran at once: the rest pose, shifted.
    rest_bodies = make(1).get_state().body_pos
    torch.testing.assert_close(s.body_pos[1:3], (rest_bodies + torch.tensor([0.5, -0.2, 0.3])).expand(2, -1, -1),
                               atol=1e-5, rtol=0)
    torch.testing.assert_close(s.body_lin_vel[1:3, :, 2], torch.ones(2, 15))
    for e in (0, 3):
        assert states_equal(s.index(e), before.index(e))
    for k in range(5, 10):
        for sim in (a, b):
            sim.set_targets(swaying_targets(rest, k))
            sim.step()
    sa, sb = a.get_state(), b.get_state()
    for e in (0, 3):
        assert states_equal(sa.index(e), sb.index(e))
    assert not torch.equal(sa.joint_q[1], sb.joint_q[1])


def test_reset_recovers_a_nan_env():
    """A NaN character stays the only non-finite one (MuJoCo's auto-reset of the shared world is off), its
    shard-mate keeps stepping, and resetting the envs gives exactly the trajectory of a fresh simulator."""
    sim, fresh = make(3, shard_size=2), make(3, shard_size=2)
    rest = rest_pose(sim)
    bad = torch.zeros(1, 34)
    bad[0, 10] = float("nan")
    sim.reset_envs(torch.tensor([0]), rest[:1], bad)
    sim.set_targets(swaying_targets(rest, 0))
    sim.step()
    finite = sim.get_state().is_finite()
    assert finite.tolist() == [False, True, True]  # env 1 shares env 0's MuJoCo world and is untouched
    for s in (sim, fresh):
        s.reset_envs(torch.arange(3), rest, torch.zeros(3, 34))
    for k in range(8):
        for s in (sim, fresh):
            s.set_targets(swaying_targets(rest, k))
            s.step()
    got, want = sim.get_state(), fresh.get_state()
    assert got.is_finite().all()
    for e in (0, 1):
        assert states_equal(got.index(e), want.index(e))


# ------------------------------------------------------------------ collisions and contacts


def test_characters_do_not_collide_with_each_other():
    """Two characters on the same spot of one MuJoCo world evolve bit-identically to one character alone."""
    together, alone = make(2, shard_size=2, env_spacing=0.0), make(1)
    rest = rest_pose(alone)
    for k in range(30):
        together.set_targets(swaying_targets(rest.expand(2, -1), k))
        alone.set_targets(swaying_targets(rest, k))
        together.step()
        alone.step()
    t, a = together.get_state(), alone.get_state()
    assert states_equal(t.index(0), a.index(0)) and states_equal(t.index(1), a.index(0))
    assert torch.equal(together.ground_contacts()[0], alone.ground_contacts()[0])
    assert (t.root_pos[:, 2] > 0.6).all() and together.ground_contacts()[:, ANKLES].any(1).all()  # on the floor
    # and the compiled MuJoCo masks rule every cross-character geom pair out
    shard = together.backend.shards[0]
    char, contype, conaff = shard.geom_char, shard.mj_model.geom_contype, shard.mj_model.geom_conaffinity
    for g0 in range(len(char)):
        for g1 in range(len(char)):
            if char[g0] >= 0 and char[g1] >= 0 and char[g0] != char[g1]:
                assert (contype[g0] & conaff[g1]) == 0 and (contype[g1] & conaff[g0]) == 0


def lying_and_standing(sim: Simulator) -> torch.Tensor:
    """Env 0 stands, env 1 is dropped on its back from 1 cm; 0.5 s later return the contacts."""
    q = rest_pose(sim)
    q[1, 2] = 0.12
    q[1, 3:7] = ON_BACK
    sim.reset_envs(torch.arange(2), q, torch.zeros(2, 34))
    sim.set_targets(q[:, 7:])
    for _ in range(15):
        sim.step()
    return sim.ground_contacts()


def contact_names(contacts: torch.Tensor) -> set[str]:
    return {CH.body_names[b] for b in torch.nonzero(contacts).flatten().tolist()}


@pytest.mark.parametrize("layout", ["one_world", "worlds"])
def test_ground_contacts(layout):
    contacts = lying_and_standing(make(2, layout=layout))
    assert contact_names(contacts[0]) == {"right_ankle", "left_ankle"}
    lying = contact_names(contacts[1])
    assert {"root", "chest"} <= lying and not lying & {"right_ankle", "left_ankle", "neck"}


def test_contact_bodies_restricts_the_report():
    contacts = lying_and_standing(make(2, contact_bodies=[0, ANKLES[0]]))
    assert contact_names(contacts[0]) == {"right_ankle"}
    assert contact_names(contacts[1]) == {"root"}


# ------------------------------------------------------------------ determinism and layouts


def random_targets(rest: torch.Tensor, gen: torch.Generator) -> torch.Tensor:
    t = rest[:, 7:].clone()
    for j, kind in enumerate(CH.joint_types):
        c = CH.layout.coord_start[j] - 7
        if kind == "ball":
            t[:, c : c + 4] = quat_from_rotvec(0.3 * torch.randn(len(t), 3, generator=gen))
        else:
            t[:, c] = -0.3 * torch.rand(len(t), generator=gen) * (1 if "knee" in CH.joint_names[j] else -1)
    return t


def run(sim: Simulator, steps: int, seed: int = 0):
    gen = torch.Generator().manual_seed(seed)
    rest = rest_pose(sim)
    for _ in range(steps):
        sim.set_targets(random_targets(rest, gen))
        sim.step()
    return sim.get_state()


def test_same_inputs_give_identical_results():
    a, b = run(make(4, shard_size=2, sim_threads=1), 10), run(make(4, shard_size=2, sim_threads=1), 10)
    threaded = run(make(4, shard_size=2, sim_threads=2), 10)
    assert states_equal(a, b) and states_equal(a, threaded)


def test_shards_of_one_size_share_the_model_and_step_independently():
    """The second shard of a size reuses the first's MjModel (built once) with its own MjData: stepping it gives
    bit for bit what a simulator holding just that shard gives, and the shards do not see each other's targets."""
    shared, alone = make(4, shard_size=2), make(2, shard_size=2)
    first, second = shared.backend.shards
    assert second.mj_model is first.mj_model and second.mj_data is not first.mj_data
    gen = torch.Generator().manual_seed(3)
    rest = rest_pose(shared)
    for _ in range(10):
        targets = random_targets(rest, gen)
        shared.set_targets(targets)
        alone.set_targets(targets[2:])
        shared.step()
        alone.step()
    a, b = shared.get_state(), alone.get_state()
    for field in ("joint_q", "joint_qd", "body_pos", "body_rot", "body_lin_vel", "body_ang_vel"):
        assert torch.equal(getattr(a, field)[2:], getattr(b, field)), field
    assert not torch.equal(a.joint_q[:2], a.joint_q[2:])


def test_worlds_deterministic_and_partial_reset():
    a, b = make(3, layout="worlds"), make(3, layout="worlds")
    rest = rest_pose(a)
    for sim in (a, b):
        sim.set_targets(swaying_targets(rest, 0))
        sim.step()
    q = rest[:1].clone()
    q[0, 2] = 1.2
    a.reset_envs(torch.tensor([1]), q, torch.zeros(1, 34))
    torch.testing.assert_close(a.get_state().root_pos[1], torch.tensor([0.0, 0.0, 1.2]))
    for k in range(1, 4):
        for sim in (a, b):
            sim.set_targets(swaying_targets(rest, k))
            sim.step()
    sa, sb = a.get_state(), b.get_state()
    for e in (0, 2):
        assert states_equal(sa.index(e), sb.index(e))
    assert not torch.equal(sa.root_pos[1], sb.root_pos[1])


@pytest.mark.parametrize("layout", ["one_world", "worlds"])
def test_simulated_and_reference_com_of_one_pose_agree(layout):
    """One mass source: the simulator set to reference poses (random times of three clips) reports the reference's
    COM to 1e-6 m (observed: 4e-7, float32 FK) and its COM velocity to 1e-5 m/s (observed: 3e-6)."""
    library = build_library(CH, [CH.skill_clip_path(s) for s in ("walk", "backflip", "cartwheel")], "cpu")
    n = 12
    clips = torch.arange(n) % library.num_clips
    times = torch.rand(n, generator=torch.Generator().manual_seed(0), dtype=torch.float64) * library.durations[clips]
    ref = library.sample(clips, times)
    sim = make(n, layout=layout, shard_size=5)
    sim.reset_envs(torch.arange(n), ref.joint_q, ref.joint_qd)
    state = sim.get_state()
    assert (state.com_pos - ref.com_pos).norm(dim=-1).max() < 1e-6
    assert (state.com_vel - ref.com_vel).norm(dim=-1).max() < 1e-5
    body_pos, body_rot = CH.structure.forward_kinematics(state.joint_q)
    assert (state.com_pos - CH.structure.center_of_mass(body_pos, body_rot)).norm(dim=-1).max() < 1e-6


def test_simulator_refuses_a_skeleton_whose_masses_newton_does_not_share():
    # The simulated COM uses the skeleton's masses: physics with other masses would make it a different body's COM.
    heavier = CH.structure.body_mass.clone()
    heavier[CH.body_index("left_knee")] += 0.01
    with pytest.raises(ValueError, match="body 'left_knee'.*explicit <inertial>"):
        make(1, dataclasses.replace(CH, structure=dataclasses.replace(CH.structure, body_mass=heavier)))
    renamed = dataclasses.replace(CH.structure, body_names=CH.structure.body_names[:-1] + ("hand",))
    with pytest.raises(ValueError, match="Newton reads the bodies"):
        make(1, dataclasses.replace(CH, structure=renamed))


def test_layouts_match():
    """Same MuJoCo physics in double (C, one world) and single precision (Warp, separate worlds): 0.5 s of a
    swaying, standing character agree to ~3e-6 m (observed). Random targets at rest instead whip the light feet
    (90 N m on ~0.003 kg m^2) and float32 rounding then grows chaotically: there only statistics agree."""
    one, worlds = make(4, shard_size=2), make(4, layout="worlds")
    rest = rest_pose(one)
    for k in range(15):
        for sim in (one, worlds):
            sim.set_targets(swaying_targets(rest, k))
            sim.step()
    a, b = one.get_state(), worlds.get_state()
    torch.testing.assert_close(b.body_pos, a.body_pos, atol=1e-4, rtol=0)
    torch.testing.assert_close(b.joint_q, a.joint_q, atol=1e-4, rtol=0)
    torch.testing.assert_close(b.body_lin_vel, a.body_lin_vel, atol=1e-3, rtol=0)
    torch.testing.assert_close(b.com_pos, a.com_pos, atol=1e-4, rtol=0)
    assert torch.equal(one.ground_contacts(), worlds.ground_contacts())


def test_ctrl_matches_newtons_conversion():
    """The one_world layout writes MuJoCo's ctrl itself; Newton's own conversion gives the same values."""
    sim = make(3, shard_size=3)
    sim.set_targets(random_targets(rest_pose(sim), torch.Generator().manual_seed(1)))
    sim.step()
    shard = sim.backend.shards[0]
    ours = shard.mj_data.ctrl.copy()
    newton_ctrl_into(shard.solver, shard.model, shard.state, shard.control, shard.mj_data)
    assert abs(ours).max() > 0.1
    assert abs(shard.mj_data.ctrl - ours).max() < 1e-6


def test_worlds_graph_replay_equals_eager_steps():
    """The captured substep loop (the CUDA path, replayed by Warp on CPU here) gives the eager result bit for
    bit, also across a partial reset, which writes into the captured arrays."""
    graph, eager = make(2, layout="worlds"), make(2, layout="worlds", graph=False)
    assert graph.backend.graph is not None and eager.backend.graph is None
    rest = rest_pose(eager)
    q = rest[:1].clone()
    q[0, 2] = 1.3
    for k in range(4):
        if k == 2:
            for sim in (graph, eager):
                sim.reset_envs(torch.tensor([1]), q, torch.zeros(1, 34))
        for sim in (graph, eager):
            sim.set_targets(swaying_targets(rest, k))
            sim.step()
        assert states_equal(graph.get_state(), eager.get_state())
        assert torch.equal(graph.ground_contacts(), eager.ground_contacts())
    assert graph.get_state().root_pos[1, 2] > 1.1  # the reset env is falling from 1.3 m


def test_bare_stepping_steps_mujoco_alone():
    """mimic.envs.sim.bare_stepping (the benchmarks' ceiling) advances every shard's MuJoCo time and nothing of mimic:
    the Newton state the env reads stays where it was."""
    from mimic.envs.sim import bare_stepping as module

    sim = make(3, shard_size=2)
    before = sim.get_state().clone()
    rate, name = module.bare_stepping_rate(sim, 4)
    assert rate > 0 and name == "raw mujoco.mj_step"
    for shard in sim.backend.shards:
        assert shard.mj_data.time == pytest.approx(4 * sim.substeps * sim.sim_dt)
    assert states_equal(sim.get_state(), before)
