"""Composite policy (DeepMimic sec. 8): Boltzmann weights and action selection against hand-computed numbers, the
experts' clocks, each expert's observation exactly as its own training env builds it, a push, and a composite of
two tiny freshly saved runs (walk, getup) built from a conf/composite-style yaml, stepped, replayed and refused when
its experts do not fit together."""

import copy
import math

import pytest
import torch
from tensordict import TensorDict
from torchrl.envs.utils import ExplorationType, set_exploration_type

from mimic.algos.composite import (
    boltzmann_weights,
    check_experts,
    combine_actions,
    expert_paths,
    load_composite_config,
    read_expert,
)
from mimic.algos.recovery import CompositeRollout, acting_shares, recovery_outcome
from mimic.commands.replay import replay
from mimic.composite_runner import build_composite, play_composite
from mimic.config import compose_config
from mimic.envs.expert_references import ExpertReferences, ExpertView, advance_clocks
from mimic.envs.factory import build_library, make_env
from mimic.envs.observations import mimic_observation
from mimic.envs.push import horizontal_pushes, push_root
from mimic.errors import ConfigError
from tests.tiny_run import write_run


# --------------------------------------------------------------------------------------------- pure functions
def test_boltzmann_weights_hand_values():
    values = torch.tensor([[1.0, 2.0, 3.0], [10.0, 10.0, 10.0], [1000.0, 1001.0, 0.0]])
    e = math.e
    z1 = e + e**2 + e**3
    torch.testing.assert_close(boltzmann_weights(values, 1.0)[0], torch.tensor([e / z1, e**2 / z1, e**3 / z1]))
    # T = 2: exp(V / 2) = e^0.5, e, e^1.5
    z2 = e**0.5 + e + e**1.5
    torch.testing.assert_close(boltzmann_weights(values, 2.0)[0], torch.tensor([e**0.5 / z2, e / z2, e**1.5 / z2]))
    torch.testing.assert_close(boltzmann_weights(values, 1.0)[1], torch.full((3,), 1 / 3))  # equal values: uniform
    torch.testing.assert_close(boltzmann_weights(values, 1.0)[2], torch.tensor([1 / (1 + e), e / (1 + e), 0.0]))
    assert boltzmann_weights(values, 1e3)[0].max() - boltzmann_weights(values, 1e3)[0].min() < 1e-3  # hot: uniform
    with pytest.raises(ValueError, match="> 0"):
        boltzmann_weights(values, 0.0)


def test_combine_actions_hand_values():
    actions = torch.tensor([[[1.0, 0.0], [0.0, 1.0]], [[0.5, 0.5], [-1.0, 1.0]]])  # [N=2, E=2, A=2]
    weights = torch.tensor([[0.25, 0.75], [0.9, 0.1]])
    action, acting = combine_actions(actions, weights, "argmax")
    torch.testing.assert_close(action, torch.tensor([[0.0, 1.0], [0.5, 0.5]]))
    assert acting.tolist() == [1, 0]
    action, acting = combine_actions(actions, weights, "mix")
    torch.testing.assert_close(action, torch.tensor([[0.25, 0.75], [0.35, 0.55]]))  # 0.9 * .5 - .1, .45 + .1
    assert acting.tolist() == [1, 0]
    generator = torch.Generator().manual_seed(0)
    many = torch.tensor([[0.25, 0.75]]).expand(4000, 2)
    _, drawn = combine_actions(actions[:1].expand(4000, 2, 2), many, "sample", generator)
    assert abs(float(drawn.float().mean()) - 0.75) < 0.03
    with pytest.raises(ValueError, match="selection"):
        combine_actions(actions, weights, "vote")


def test_clocks_hand_values():
    """Expert 0 loops (1 s), 1 and 2 do not (0.5 s, 2 s); dt 0.1: looping and acting clocks run, the others wait at
    0, one that reaches its clip's end goes back to 0."""
    loop = torch.tensor([True, False, False])
    durations = torch.tensor([1.0, 0.5, 2.0], dtype=torch.float64)
    time = torch.tensor([[0.3, 0.2, 0.7], [0.95, 0.45, 0.0], [0.0, 0.0, 1.0]], dtype=torch.float64)
    acting = torch.tensor([1, 1, 0])
    expected = torch.tensor([[0.4, 0.3, 0.0],  # 1 acts: runs; 2 waits at 0
                             [1.05, 0.0, 0.0],  # 1 acts but reaches its end (0.55 > 0.5): back to 0
                             [0.1, 0.0, 0.0]], dtype=torch.float64)  # 0 acts: 2 stops acting, back to 0
    torch.testing.assert_close(advance_clocks(time, acting, loop, durations, 0.1), expected)


def test_push_changes_only_the_root_velocity_of_the_pushed_envs():
    env = make_env(compose_config(), num_envs=3, eval_mode=True)
    try:
        env.reset()
        before = env.sim.get_state()
        q0, qd0 = before.joint_q.clone(), before.joint_qd.clone()
        push_root(env.sim, torch.tensor([1]), torch.tensor([3.0, -1.0, 0.0]))
        after = env.sim.get_state()
        torch.testing.assert_close(after.joint_q, q0)
        expected = qd0.clone()
        expected[1, 0:3] += torch.tensor([3.0, -1.0, 0.0])
        torch.testing.assert_close(after.joint_qd, expected)
        # Every body moves with the root: the centre of mass got the same velocity change.
        torch.testing.assert_close(after.com_vel[1] - before.com_vel[1], torch.tensor([3.0, -1.0, 0.0]), atol=1e-4,
                                   rtol=0)
    finally:
        env.close()
    pushes = horizontal_pushes(500, 2.0, torch.Generator().manual_seed(0))
    torch.testing.assert_close(pushes[:, :2].norm(dim=-1), torch.full((500,), 2.0))
    assert float(pushes[:, 2].abs().max()) == 0.0 and float(pushes[:, 0].min()) < -1.9 < 1.9 < float(pushes[:, 0].max())


def test_recovery_outcome_hand_values():
    # 3 trials, 4 steps at 2 Hz, pushed before step 1: one stays up and walks, one falls and gets up walking,
    # one falls and lies.
    root_height = torch.tensor([[0.9, 0.9, 0.9], [0.85, 0.4, 0.3], [0.8, 0.6, 0.2], [0.85, 0.8, 0.2], [0.9, 0.85, 0.2]])
    com_xy = torch.zeros(5, 3, 2)
    com_xy[:, 0, 0] = torch.arange(5.0)  # 2 m/s at 2 Hz
    com_xy[3:, 1, 1] = torch.tensor([0.0, 0.5])  # 1 m/s over the last step
    rollout = CompositeRollout(root_height, com_xy, torch.zeros(4, 3, dtype=torch.long), None)
    out = recovery_outcome(rollout, 1, 2.0, down_height=0.5, upright_height=0.7, walk_speed=0.5, walk_window_s=0.5)
    assert out["fell"].tolist() == [False, True, True]
    assert out["upright"].tolist() == [True, True, False]
    assert out["walking"].tolist() == [True, True, False]
    assert out["recovered"].tolist() == [True, True, False]
    assert acting_shares(torch.tensor([[0, 1], [1, 1]]), ["walk", "getup"]) == {"walk": 0.25, "getup": 0.75}


# --------------------------------------------------------------------------------------------- expert views
def test_each_expert_sees_the_observation_of_its_own_training_env():
    """Two experts over one walk character: a walker (reference action observed, residual, as the defaults) and a
    getup (neither). The walker's view equals the walk env's observation at every step; the getup's is the paper's
    state with its clip's phase, which stays 0 while it does not act."""
    env = make_env(compose_config(), num_envs=2, eval_mode=True)
    try:
        getup_file = str(env.character.skill_clip_path("getup_faceup"))
        walk_file = str(env.character.skill_clip_path("walk"))
        library = build_library(env.character, [walk_file, getup_file], "cpu")
        views = [ExpertView(0, True, True), ExpertView(1, False, False)]
        refs = ExpertReferences(library, env.action_map, env.policy_dt, views, num_envs=2)
        td = env.reset()
        refs.reset(torch.arange(2))
        for _ in range(4):
            state = env.sim.get_state()
            ref_actions = refs.reference_actions()
            walker, getup = refs.observations(state, ref_actions)
            torch.testing.assert_close(walker, td["observation"], atol=1e-6, rtol=0)
            torch.testing.assert_close(getup, mimic_observation(state, torch.zeros(2)))
            # Zero from the walker is its reference action (residual); zero from the getup is a zero PD action.
            actions = refs.env_actions(torch.zeros(2, 2, env.action_spec.shape[-1]), ref_actions)
            torch.testing.assert_close(actions[:, 0], ref_actions[:, 0].clamp(-1, 1))
            assert float(actions[:, 1].abs().max()) == 0.0
            td["action"] = torch.zeros(2, env.action_spec.shape[-1])
            td = env.step(td)["next"]
            refs.advance(torch.zeros(2, dtype=torch.long))  # the walker acted
        torch.testing.assert_close(refs.time[:, 0], torch.full((2,), 4 * env.policy_dt, dtype=torch.float64))
        assert float(refs.time[:, 1].abs().max()) == 0.0
    finally:
        env.close()


# --------------------------------------------------------------------------------------------- two tiny experts
TINY = ["env.num_envs=2", "train.steps_per_env=4", "train.eval_every=0", "train.log_every=0",
        "algo.actor_hidden=[16]", "algo.critic_hidden=[16]", "algo.actor_out_init=0.3",
        "algo.hidden_precision=float32"]


def save_tiny_run(run_dir, *overrides):
    """A run directory with one checkpoint of untrained (random last layer) networks, as scripts/train.py saves."""
    return write_run(run_dir, *TINY, *overrides)


@pytest.fixture(scope="module")
def experts_root(tmp_path_factory):
    root = tmp_path_factory.mktemp("experts")
    save_tiny_run(root / "walk", "skill=walk", "seed=1")
    save_tiny_run(root / "getup_faceup", "skill=getup_faceup", "seed=2")
    (root / "walk_getup.yaml").write_text(f"experts: [walk, getup_faceup]\nroot: {root}\ntemperature: 1.0\n"
                                          "selection: argmax\n")
    return root


def test_composite_of_two_fresh_checkpoints_acts_with_the_expert_of_the_largest_value(experts_root):
    cfg = load_composite_config(experts_root / "walk_getup.yaml")
    assert expert_paths(cfg) == [experts_root / "walk", experts_root / "getup_faceup"]
    env, composite = build_composite(cfg, num_envs=3)
    try:
        assert composite.names == ["walk", "getup_faceup"] and not env.settings.et and not env.settings.residual_action
        env.reset()
        composite.reset(torch.arange(3))
        refs = composite.references
        for step in range(6):
            if step == 2:
                push_root(env.sim, torch.arange(3), horizontal_pushes(3, 2.0, torch.Generator().manual_seed(1)))
            state = env.sim.get_state()
            decision = composite.act(state)
            # By hand: each expert's own observation, its value and its action (residual: + its reference action).
            ref_actions = refs.reference_actions()
            observations = refs.observations(state, ref_actions)
            with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
                values = torch.stack([e.critic(TensorDict(observation=o, batch_size=[3]))["state_value"].squeeze(-1)
                                      for e, o in zip(composite.experts, observations)], 1)
                own = [e.actor(TensorDict(observation=o, batch_size=[3]))["action"]
                       for e, o in zip(composite.experts, observations)]
            torch.testing.assert_close(decision.values, values)
            torch.testing.assert_close(decision.weights, torch.softmax(values, dim=-1))
            assert decision.acting.tolist() == values.argmax(dim=-1).tolist()
            for i, a in enumerate(decision.acting.tolist()):
                torch.testing.assert_close(decision.action[i], (own[a][i] + ref_actions[i, a]).clamp(-1, 1))
            env.step(TensorDict(action=decision.action, batch_size=[3]))
            composite.advance(decision)
        # The experts' normalisers are their own (distinct statistics, each of its run).
        walk_norm, getup_norm = (e.actor.module[0].module[0] for e in composite.experts)
        assert walk_norm is not getup_norm and walk_norm.size == 197 + 36 and getup_norm.size == 197 + 36
    finally:
        env.close()


def test_composite_rollout_mix_and_replay(experts_root, tmp_path):
    cfg = load_composite_config(experts_root / "walk_getup.yaml", ["selection=mix", "temperature=5"])
    env, composite = build_composite(cfg, num_envs=2)
    try:
        rollout = play_composite(env, composite, 8, push_step=3, pushes=torch.tensor([[2.0, 0, 0], [0, 2.0, 0]]),
                                 record_env=1)
        assert rollout.root_height.shape == (9, 2) and rollout.com_xy.shape == (9, 2, 2)
        assert rollout.acting.shape == (8, 2) and rollout.joint_q.shape == (9, env.sim.num_coords)
        # The push moved the COM: 2 m/s for a step is ~6.7 cm more than walking would.
        assert float((rollout.com_xy[4] - rollout.com_xy[3]).norm(dim=-1).min()) > 0.05
    finally:
        env.close()
    out = tmp_path / "composite.mp4"
    result = replay([f"composite={experts_root / 'walk_getup.yaml'}", f"out={out}", "seconds=0.2",
                     "push=2", "push_at=0.1", "backend=matplotlib"])
    assert out.is_file() and result["frames"] == 7 and set(result["acting_share"]) == {"walk", "getup_faceup"}


def test_experts_must_fit_together(experts_root):
    walk, getup = read_expert(experts_root / "walk"), read_expert(experts_root / "getup_faceup")
    check_experts([walk, getup])

    def changed(run, key, value):
        other = copy.deepcopy(run)
        node, *path = key.split(".")
        target = other.cfg[node]
        for part in path[:-1]:
            target = target[part]
        target[path[-1]] = value
        return other

    with pytest.raises(ConfigError, match="is a atlas.*one character"):
        check_experts([walk, changed(getup, "character.name", "atlas")])
    with pytest.raises(ConfigError, match=r"another humanoid config.*character.joints.neck.kp"):
        check_experts([walk, changed(getup, "character.joints.neck.kp", 1.0)])
    with pytest.raises(ConfigError, match="env.policy_hz=60"):
        check_experts([walk, changed(getup, "env.policy_hz", 60)])
    with pytest.raises(ConfigError, match="task=none"):
        check_experts([walk, changed(getup, "task.name", "heading")])
    with pytest.raises(ConfigError, match="at least two"):
        check_experts([walk])
    with pytest.raises(ConfigError, match="different skills"):
        check_experts([walk, walk])
    with pytest.raises(ConfigError, match="known: \\['walk_getup'\\]"):
        load_composite_config("no_such_composite")
    with pytest.raises(ConfigError, match="selection"):
        load_composite_config(experts_root / "walk_getup.yaml", ["selection=vote"])


def test_every_shipped_composite_config_is_typed():
    from mimic.algos.composite import COMPOSITE_CONF_DIR

    names = sorted(p.stem for p in COMPOSITE_CONF_DIR.glob("*.yaml"))
    assert names
    for name in names:
        cfg = load_composite_config(name)
        assert len(cfg.experts) >= 2 and cfg.temperature > 0
