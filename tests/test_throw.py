"""Throw task: the flight functions, goal observation and reward against hand-computed values, and the task in a
real MimicEnv built from ``skill=throw task=throw``: the ball in the hand, its release, flight and landing, the
metrics, resets past the release and the resume state. The humanoid's throw clip: joints within limits, feet on
the floor."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from mimic.envs.tasks.throw import (
    ballistic_landing,
    flight_closest_approach,
    hold_point,
    throw_goal_observation,
    throw_reward,
)
from mimic.motion.rotations import quat_mul
from tests.character_states import axis_angle, humanoid_layout, random_state

G = 9.81
GRAVITY = torch.tensor([0.0, 0.0, -G])
STEP_S, SUBSTEP_S = 1.0 / 30.0, 1.0 / 240.0


# ---------------------------------------------------------------------------------------------- flight math
def test_ballistic_landing_hand_values():
    pos = torch.tensor([[0.0, 0.0, 0.5 * 9.81 + 0.1], [1.0, 2.0, 0.1], [0.0, 0.0, 0.05]])
    vel = torch.tensor([[3.0, 0.0, 0.0], [2.0, -1.0, 9.81], [5.0, 0.0, -1.0]])
    time, point = ballistic_landing(pos, vel, G, height=0.1)
    # dropped from 4.905 m above: 1 s; thrown up at g from the landing height: 2 s; already below it: at once
    torch.testing.assert_close(time, torch.tensor([1.0, 2.0, 0.0]))
    torch.testing.assert_close(point, torch.tensor([[3.0, 0.0, 0.1], [5.0, 0.0, 0.1], [0.0, 0.0, 0.05]]),
                               atol=1e-5, rtol=0)
    with pytest.raises(ValueError, match="gravity"):
        ballistic_landing(pos, vel, -9.81, 0.1)


def test_closest_approach_matches_a_dense_search():
    gen = torch.Generator().manual_seed(0)
    n = 64
    pos = torch.rand(n, 3, generator=gen) + torch.tensor([0.0, 0.0, 1.0])
    vel = torch.randn(n, 3, generator=gen) * torch.tensor([6.0, 2.0, 3.0])
    target = torch.rand(n, 3, generator=gen) * torch.tensor([10.0, 4.0, 1.5])
    duration, _ = ballistic_landing(pos, vel, G, 0.037)
    got = flight_closest_approach(pos, vel, target, G, duration)
    t = duration[:, None] * torch.linspace(0.0, 1.0, 20001, dtype=torch.float64)
    path = pos.double()[:, None] + vel.double()[:, None] * t[..., None] + 0.5 * GRAVITY.double() * t[..., None] ** 2
    dense = (path - target.double()[:, None]).norm(dim=-1).min(-1).values
    torch.testing.assert_close(got.double(), dense, atol=2e-4, rtol=0)
    # A target on the path is met exactly; one behind the thrower is closest at the release point.
    on_path = pos + vel * 0.3 + 0.5 * GRAVITY * 0.09
    assert float(flight_closest_approach(pos, vel, on_path, G, duration.clamp_min(0.3)).max()) < 1e-4
    start = torch.tensor([[0.0, 0.0, 1.5]])
    behind = flight_closest_approach(start, torch.tensor([[5.0, 0.0, 0.0]]), torch.tensor([[-1.0, 0.0, 1.5]]),
                                     G, torch.tensor([0.5]))
    torch.testing.assert_close(behind, torch.tensor([1.0]))


def test_hold_point_moves_with_the_hand():
    s = random_state(humanoid_layout(), n=2, seed=3)
    hand = 8
    s.body_pos[:, hand] = torch.tensor([[1.0, 0.0, 1.0], [0.0, 0.0, 0.5]])
    s.body_rot[:, hand] = torch.stack([axis_angle([0, 0, 1], math.pi / 2), axis_angle([1, 0, 0], 0.0)])
    s.body_lin_vel[:, hand] = torch.tensor([[1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    s.body_ang_vel[:, hand] = torch.tensor([[0.0, 0.0, 2.0], [0.0, 3.0, 0.0]])
    offset, com = torch.tensor([0.1, 0.0, 0.0]), torch.tensor([0.0, 0.0, 0.0])
    pos, vel = hold_point(s, hand, offset, com)
    # hand turned 90 deg about z: its +x is world +y; w = 2 z: w x (0, 0.1, 0) = (-0.2, 0, 0)
    torch.testing.assert_close(pos, torch.tensor([[1.0, 0.1, 1.0], [0.1, 0.0, 0.5]]), atol=1e-6, rtol=0)
    torch.testing.assert_close(vel, torch.tensor([[0.8, 0.0, 0.0], [0.0, 0.0, -0.3]]), atol=1e-6, rtol=0)
    # The body's COM velocity is given: a COM away from the origin moves the lever arm.
    _, vel_com = hold_point(s, hand, offset, torch.tensor([0.1, 0.0, 0.0]))
    torch.testing.assert_close(vel_com[1], torch.zeros(3), atol=1e-6, rtol=0)


def test_goal_observation_is_in_the_heading_frame():
    # Facing 30 deg left of +x and leaning: a target 10 m straight ahead on the ground reads (10, 0, -root height)
    # whatever the lean; the flag follows the release.
    s = random_state(humanoid_layout(), n=1, seed=1)
    s.root_pos = torch.tensor([[2.0, -1.0, 0.9]])
    s.root_rot = quat_mul(axis_angle([0, 0, 1], math.radians(30.0)), axis_angle([0, 1, 0], 0.4))[None]
    ahead = s.root_pos[:, :2] + 10.0 * torch.tensor([[math.cos(math.radians(30.0)), math.sin(math.radians(30.0))]])
    target = torch.cat([ahead, torch.tensor([[0.0]])], dim=1)
    for released in (False, True):
        obs = throw_goal_observation(s, target, torch.tensor([released]))
        torch.testing.assert_close(obs, torch.tensor([[10.0, 0.0, -0.9, float(released)]]), atol=1e-4, rtol=0)


def test_reward_hand_values():
    released = torch.tensor([True, True, False])
    approach = torch.tensor([0.0, 2.0, 0.0])
    forward = torch.tensor([10.0, -3.0, 10.0])
    target = throw_reward("target", released, approach, forward, distance_scale=0.25, forward_scale=10.0)
    torch.testing.assert_close(target, torch.tensor([1.0, math.exp(-1.0), 0.0]))
    ahead = throw_reward("forward", released, approach, forward, distance_scale=0.25, forward_scale=10.0)
    torch.testing.assert_close(ahead, torch.tensor([1.0 - math.exp(-1.0), 0.0, 0.0]))
    with pytest.raises(ValueError, match="reward_form"):
        throw_reward("far", released, approach, forward, 0.25, 10.0)


# ---------------------------------------------------------------------------------------------- in the env
def _throw_env(*overrides, num_envs=4, eval_mode=False):
    from mimic.envs.factory import make_env
    from tests.env_config import compose_config

    return make_env(compose_config("skill=throw", "task=throw", *overrides), num_envs=num_envs, eval_mode=eval_mode)


@pytest.fixture(scope="module")
def played():
    """Four envs from the clip start under the reference actions (no RSI), stepped until the clip ends: per step
    the simulator's state, the ball and the task's bookkeeping."""
    env = _throw_env("env.rsi=false", "env.et=false")
    td = env.reset()
    assert torch.equal(env.task.held, torch.ones(4, dtype=torch.bool))
    record = []
    gen = torch.Generator().manual_seed(0)
    while True:
        td["action"] = torch.rand(4, env.action_map.action_dim, generator=gen) * 0.1 - 0.05
        out = env.step(td)["next"]
        state = env.sim.get_state().clone()
        pos, vel = (x.clone() for x in env.sim.ball_state())
        task = env.task
        record.append(dict(time=float(env.motion_time[0]), state=state, ball_pos=pos, ball_vel=vel,
                           held=task.held.clone(), released=task.released.clone(), landed=task.landed.clone(),
                           obs=out["observation"].clone(), reward=out["reward"].view(-1).clone(),
                           r_task=out["reward_terms", "task"].view(-1).clone(),
                           metrics={k: out[k].view(-1).clone() for k in task.metric_names},
                           approach=task.approach.clone(), landing_pos=task.landing_pos.clone(),
                           done=bool(out["done"].any())))
        if record[-1]["done"]:
            break
        td = out.clone()
    return env, record


def test_the_ball_stays_in_the_hand_until_the_release(played):
    env, record = played
    task = env.task
    release_step = math.ceil(task.release_time_s * 30 - 1e-6)  # 1.233 s -> the step ending at 37/30 s
    held_steps = [r for r in record if bool(r["held"].all())]
    assert len(held_steps) == release_step - 1
    for r in held_steps:
        hand, _ = hold_point(r["state"], task.hand, task.hold_offset, task.hand_com)
        assert float((r["ball_pos"] - hand).norm(dim=-1).max()) <= 1e-5  # tolerance: float32 round-off
        assert float(r["r_task"].abs().max()) == 0.0 and float(r["obs"][:, -1].max()) == 0.0
    released = record[release_step - 1]
    assert bool(released["released"].all()) and released["time"] == pytest.approx(release_step / 30)
    pos, vel = hold_point(released["state"], task.hand, task.hold_offset, task.hand_com)
    torch.testing.assert_close(released["ball_pos"], pos, atol=1e-5, rtol=0)
    torch.testing.assert_close(released["ball_vel"], vel, atol=1e-5, rtol=0)
    torch.testing.assert_close(task.release_pos, pos, atol=1e-5, rtol=0)


def test_the_released_ball_flies_ballistically_and_lands(played):
    env, record = played
    k0 = next(i for i, r in enumerate(record) if bool(r["released"].all()))
    p0, v0 = record[k0]["ball_pos"], record[k0]["ball_vel"]
    compared = 0
    for k in range(1, 8):
        t = k * STEP_S
        parabola = p0 + v0 * t + 0.5 * GRAVITY * t * t
        in_air = parabola[:, 2] > env.task.ball.radius + 0.05  # the random actions throw some balls low
        slack = 0.5 * 9.81 * SUBSTEP_S * t + 2e-4  # MuJoCo's semi-implicit Euler, see tests/test_ball.py
        error = (record[k0 + k]["ball_pos"] - parabola).norm(dim=-1)[in_air]
        assert all(float(e) < slack for e in error)
        compared += int(in_air.sum())
    assert compared >= 12
    last = record[-1]
    assert bool(last["landed"].all()), "the ball should be down before the clip ends"
    # The landing point is where the release's parabola comes down to the ball's radius (within the integrator's
    # drift over the flight).
    time, expected = ballistic_landing(p0, v0, G, env.task.ball.radius)
    assert float((last["landing_pos"] - expected).norm(dim=-1).max()) < 0.5 * 9.81 * SUBSTEP_S * float(time.max())
    assert torch.allclose(last["landing_pos"][:, 2], torch.full((4,), env.task.ball.radius))


def test_reward_observation_and_metrics_in_the_env(played):
    from mimic.envs.rewards import task_mix

    env, record = played
    task = env.task
    paid_before = torch.zeros(4, dtype=torch.bool)
    for r in record:
        obs = throw_goal_observation(r["state"], task.target_pos, r["released"])
        torch.testing.assert_close(r["obs"][:, -4:], obs)
        # A step's reward is paid for balls released by the end of the step before (the release step writes
        # the flight after the reward).
        expected = torch.where(paid_before, torch.exp(-0.25 * r["approach"].square()), torch.zeros(4))
        torch.testing.assert_close(r["r_task"], expected, atol=1e-7, rtol=1e-5)
        paid_before = r["released"]
    assert float(record[-1]["r_task"].min()) > 0.0
    r_imitation, _ = env.imitation_reward(record[-1]["state"], env.library.sample(env.clip_ids, env.motion_time))
    torch.testing.assert_close(record[-1]["reward"], task_mix(r_imitation, record[-1]["r_task"], 0.7, 0.3))
    m = record[-1]["metrics"]
    ground = (record[-1]["landing_pos"] - task.target_pos)[:, :2].norm(dim=-1)
    torch.testing.assert_close(m["landing_error"], ground)
    torch.testing.assert_close(m["target_hit"], (ground < 0.5).float())
    torch.testing.assert_close(m["throw_distance"], (record[-1]["landing_pos"] - task.release_pos)[:, :2].norm(dim=-1))
    assert float(record[-1]["approach"].max()) <= float(ground.max()) + 1e-5  # the landing is on the flight


def test_the_reference_throw_and_the_targets():
    env = _throw_env(num_envs=256)
    task = env.task
    p_rel, v_rel = task.reference_release
    speed = float(v_rel.norm())
    elevation = math.degrees(math.atan2(float(v_rel[2]), float(v_rel[:2].norm())))
    assert 10.0 < speed < 14.0 and 5.0 < elevation < 25.0 and abs(math.degrees(task.throw_yaw)) < 10.0
    time, landing = ballistic_landing(p_rel[None], v_rel[None], G, task.ball.radius)
    reach = float((landing[0] - p_rel)[:2].norm())
    assert 8.0 < reach < 12.5  # the clip's own throw lands inside the targets' range (conf/task/throw.yaml)
    env.reset()
    offset = (task.target_pos - p_rel)[:, :2]
    distance = offset.norm(dim=-1)
    angle = torch.rad2deg(torch.atan2(offset[:, 1], offset[:, 0])) - math.degrees(task.throw_yaw)
    assert 8.0 - 1e-4 <= float(distance.min()) and float(distance.max()) <= 12.0 + 1e-4
    assert float(angle.abs().max()) <= 10.0 + 1e-3 and float(distance.std()) > 0.5
    torch.testing.assert_close(task.target_pos[:, 2], torch.full((256,), task.ball.radius))


def test_a_reset_past_the_release_starts_with_the_reference_ball():
    env = _throw_env()
    env.reset()
    task = env.task
    ids = torch.tensor([1, 2])
    env.start_time[ids] = torch.tensor([1.5, 2.45], dtype=torch.float64)
    env.step_count[ids] = 0
    ref = env.library.sample(env.clip_ids[ids], env.start_time[ids])
    env.sim.reset_envs(ids, ref.joint_q, ref.joint_qd)
    task.reset(ids, ref, env.rng)
    p_rel, v_rel = task.reference_release
    t = 1.5 - task.release_time_s
    pos, vel = env.sim.ball_state()
    torch.testing.assert_close(pos[1], p_rel + v_rel * t + 0.5 * GRAVITY * t * t, atol=1e-5, rtol=0)
    torch.testing.assert_close(vel[1], v_rel + GRAVITY * t, atol=1e-5, rtol=0)
    assert bool(task.released[1]) and not bool(task.landed[1]) and not bool(task.held[1])
    _, landing = ballistic_landing(p_rel[None], v_rel[None], G, task.ball.radius)
    torch.testing.assert_close(pos[2], landing[0], atol=1e-5, rtol=0)  # past its landing: resting where it fell
    assert bool(task.landed[2]) and torch.equal(vel[2], torch.zeros(3))
    torch.testing.assert_close(task.landing_pos[1:3], landing.expand(2, 3), atol=1e-3, rtol=0)


def test_resume_state_round_trip():
    env = _throw_env("env.rsi=false")
    td = env.reset()
    zero = torch.zeros(4, env.action_map.action_dim)
    for _ in range(40):  # past the release
        td["action"] = zero
        td = env.step(td)["next"].clone()
    saved = env.get_resume_state()
    kept = {k: v.clone() for k, v in env.task.get_resume_state().items()}
    for _ in range(5):
        td["action"] = zero
        td = env.step(td)["next"].clone()
    env.task.target_pos.zero_()
    env.set_resume_state(saved)
    now = env.task.get_resume_state()
    for key, value in kept.items():
        torch.testing.assert_close(now[key], value, msg=key)
    bad = {k: v for k, v in saved.items() if k != "task.ball_pos"}
    with pytest.raises(ValueError, match="ball_pos"):
        env.set_resume_state(bad)


def test_the_character_moves_as_without_a_ball():
    """The same actions with and without the throw task (so with and without the ball): the characters' states
    agree (the ball never touches them)."""
    with_ball = _throw_env("env.rsi=false", "env.et=false", num_envs=2)
    from mimic.envs.factory import make_env
    from tests.env_config import compose_config

    without = make_env(compose_config("skill=throw", "env.rsi=false", "env.et=false"), num_envs=2)
    tds = [with_ball.reset(), without.reset()]
    gen = torch.Generator().manual_seed(1)
    for _ in range(50):
        action = torch.rand(2, with_ball.action_map.action_dim, generator=gen) * 0.2 - 0.1
        for i, env in enumerate((with_ball, without)):
            tds[i]["action"] = action
            tds[i] = env.step(tds[i])["next"].clone()
    a, b = with_ball.sim.get_state(), without.sim.get_state()
    for name in ("joint_q", "joint_qd", "body_pos"):
        assert float((getattr(a, name) - getattr(b, name)).abs().max()) < 1e-5, name


def test_evaluation_reads_the_throw_at_the_episode_end():
    from mimic.algos.evaluate import evaluate

    env = _throw_env(num_envs=2, eval_mode=True)
    assert env.final_metric_names == ("landing_error", "target_hit", "throw_distance")

    def policy(td):
        td["action"] = torch.zeros(td.batch_size + (env.action_map.action_dim,))
        return td

    metrics = evaluate(policy, env, horizon=45)  # past the release, the ball still in the air
    assert metrics["throw_distance"] > 0.0 and np.isfinite(metrics["landing_error"])
    assert metrics["target_hit"] in (0.0, 0.5, 1.0)


def test_the_task_needs_a_throwing_skill():
    from mimic.config import TaskCfg, typed_section
    from mimic.errors import ConfigError

    with pytest.raises(ConfigError, match="throwing skill"):
        _throw_env("skill=walk")

    with pytest.raises(ConfigError, match=r"task\.reward_form='far' is not allowed"):
        typed_section({"name": "throw", "imitation_weight": 0.7, "task_weight": 0.3, "reward_form": "far",
                       "distance_scale": 0.25, "forward_scale": 10.0, "target_distance_min": 8.0,
                       "target_distance_max": 12.0, "target_angle_deg": 10.0, "hit_radius": 0.5,
                       "ball_radius": 0.037, "ball_mass": 0.145}, TaskCfg, "task")


def test_the_task_refuses_a_terrain():
    """Targets and landings are computed on the plane z = 0: on stairs the task says so in one line (the
    simulator itself holds a ball over a terrain: tests/test_ball.py)."""
    from mimic.errors import ConfigError

    small = ("terrain.cell=0.1", "terrain.strips=2", "terrain.strip_length=14.0", "terrain.strip_width=2.0")
    with pytest.raises(ConfigError, match=r"task throw runs on flat ground \(terrain=flat\).*terrain=stairs"):
        _throw_env("terrain=stairs", *small, num_envs=2)


def test_task_only_and_the_004_reward_compose():
    env = _throw_env("task.imitation_weight=0", "env.residual_action=false", "env.reference_action_obs=false",
                     "env.rsi=false", "task.reward_form=forward", num_envs=2)
    td = env.reset()
    assert env.task_weights == (0.0, 0.3) and env.task.reward_form == "forward"
    td["action"] = torch.zeros(2, env.action_map.action_dim)
    out = env.step(td)["next"]
    torch.testing.assert_close(out["reward"].view(-1), out["reward_terms", "task"].view(-1))  # r = r_G alone


# ---------------------------------------------------------------------------------------------- the clip
@pytest.fixture(scope="module")
def throw_clip():
    from mimic.envs.character import load_character
    from mimic.envs.factory import build_library

    character = load_character("humanoid")
    library = build_library(character, [str(character.skill_clip_path("throw"))], "cpu")
    times = torch.arange(0, int(float(library.durations[0]) * 60) + 1, dtype=torch.float64) / 60
    return character, library, library.sample(torch.zeros(len(times), dtype=torch.long), times)


def test_throw_clip_joints_are_within_their_limits(throw_clip):
    """Hinges inside their MJCF range; ball joints turned no further than the character config's limits allow
    (the larger of |lo|, |hi|, the angle DeepMimic's action bounds are built from)."""
    from mimic.motion.rotations import quat_angle

    character, library, ref = throw_clip
    assert not bool(library.loop[0])
    layout = character.layout
    for j, name in enumerate(character.joint_names):
        lo, hi = character.joint_limits[j].tolist()
        s = layout.coord_start[j]
        if layout.types[j] == "ball":
            assert float(quat_angle(ref.joint_q[:, s : s + 4]).max()) <= max(abs(lo), abs(hi)) + 1e-4, name
        else:
            assert lo - 1e-4 <= float(ref.joint_q[:, s].min()) and float(ref.joint_q[:, s].max()) <= hi + 1e-4, name


def test_throw_clip_keeps_its_feet_on_the_floor(throw_clip):
    """Sole heights from the foot boxes' corners: no foot sinks; the right foot stays planted, the left lifts,
    strides 0.6 m toward the throw and plants; nothing but the feet comes near the ground."""
    from mimic.authoring.keyframes import CreatureModel
    from mimic.motion.rotations import quat_rotate

    character, _, ref = throw_clip
    model = CreatureModel.from_mjcf(character.mjcf_path)
    soles = {}
    for foot in ("right_ankle", "left_ankle"):
        b = character.body_index(foot)
        corners = torch.tensor(model.box_corners[foot], dtype=torch.float32)
        points = ref.body_pos[:, b, None] + quat_rotate(ref.body_rot[:, b, None], corners[None])
        soles[foot] = points[..., 2].min(-1).values
    assert min(float(s.min()) for s in soles.values()) > -0.005
    right = ref.body_pos[:, character.body_index("right_ankle")]
    assert float(soles["right_ankle"].max()) < 0.005 and float((right - right[0]).norm(dim=-1).max()) < 0.005
    left = ref.body_pos[:, character.body_index("left_ankle")]
    assert float(soles["left_ankle"].max()) > 0.1  # the leg lift
    assert float(soles["left_ankle"][-30:].max()) < 0.005 and 0.5 < float(left[-1, 0] - left[0, 0]) < 0.7
    others = [b for b in range(character.num_bodies) if character.body_names[b] not in ("right_ankle", "left_ankle")]
    assert float(ref.body_pos[:, others, 2].min()) > 0.3


def test_the_gpu_layout_throws_alike():
    """The GPU backend's code path (MuJoCo-Warp worlds, here on Warp's CPU device) holds, releases and flies the
    ball as the CPU shards do: 45 steps, past the release, agree to float32 round-off."""
    balls, metrics = [], []
    for layout in ("one_world", "worlds"):
        env = _throw_env("env.rsi=false", f"env.layout={layout}", num_envs=2)
        td = env.reset()
        for _ in range(45):
            td["action"] = torch.zeros(2, env.action_map.action_dim)
            td = env.step(td)["next"].clone()
        assert bool(env.task.released.all())
        balls.append(env.sim.ball_state()[0].clone())
        metrics.append(td["throw_distance"].view(-1))
    torch.testing.assert_close(balls[0], balls[1], atol=1e-4, rtol=0)
    torch.testing.assert_close(metrics[0], metrics[1], atol=1e-3, rtol=0)
