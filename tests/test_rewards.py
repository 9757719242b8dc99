import math
from pathlib import Path

import pytest
import torch
from omegaconf import OmegaConf
from tensordict import TensorDict

from mimic.algos.step_info import reward_term_means, step_info
from mimic.envs import rewards
from mimic.envs.rewards import REWARD_TERMS, ImitationReward, reward_term, task_mix, term_options
from mimic.errors import ConfigError
from mimic.motion.rotations import quat_mul
from tests.character_states import (
    HUMANOID_EE,
    axis_angle,
    humanoid_joint_weights,
    humanoid_layout,
    move_whole_character,
    random_state,
)

CONF = Path(__file__).resolve().parents[1] / "conf" / "reward"
PAPER = OmegaConf.load(CONF / "paper.yaml")
RELEASE = OmegaConf.load(CONF / "deepmimic_release.yaml")
LAYOUT = humanoid_layout()
EE = torch.tensor(HUMANOID_EE)
# Release weights of the joints used below: DiffWeights / 4.8.
W_ROOT, W_CHEST, W_KNEE = 1.0 / 4.8, 0.5 / 4.8, 0.3 / 4.8


def pair(seed=0, n=4):
    ref = random_state(LAYOUT, n=n, seed=seed)
    return ref.clone(), ref


def terms_of(cfg, sim, ref, **kw):
    return ImitationReward.from_config(cfg, LAYOUT, EE, character_weights=humanoid_joint_weights())(sim, ref, **kw)


def rotate_joint(state, name, angle):
    """Compose joint `name` with a rotation of `angle` about a fixed oblique axis (or add to a hinge)."""
    j = LAYOUT.index_of(name)
    s = state.clone()
    if LAYOUT.types[j] == "ball":
        cols = LAYOUT.ball_q_idx[(LAYOUT.ball_ids == j).nonzero().item()]
        s.joint_q[:, cols] = quat_mul(s.joint_q[:, cols], axis_angle([0.3, -0.5, 0.8], angle))
    else:
        col = LAYOUT.hinge_q_idx[(LAYOUT.hinge_ids == j).nonzero().item()]
        s.joint_q[:, col] += angle
    return s


@pytest.mark.parametrize("cfg", [PAPER, RELEASE], ids=["paper", "release"])
def test_perfect_imitation_scores_one(cfg):
    sim, ref = pair()
    total, terms = terms_of(cfg, sim, ref)
    assert set(terms) == set(cfg.terms)
    for name, r in terms.items():
        assert r.shape == (4,)
        assert torch.all(r >= 0.99999), name
    torch.testing.assert_close(total, torch.ones(4), atol=1e-5, rtol=0)


def test_pose_term_one_ball_joint_paper_and_release():
    sim, ref = pair()
    sim = rotate_joint(sim, "chest", 0.3)
    _, paper = terms_of(PAPER, sim, ref)
    _, release = terms_of(RELEASE, sim, ref)
    torch.testing.assert_close(paper["pose"], torch.full((4,), math.exp(-2 * 0.09)))
    torch.testing.assert_close(release["pose"], torch.full((4,), math.exp(-2 * W_CHEST * 0.09)), rtol=1e-4, atol=0)
    assert torch.all(paper["velocity"] >= 0.99999)  # the pose change alone leaves the other terms at 1


def test_pose_term_hinge_and_sum_over_joints():
    sim, ref = pair()
    sim = rotate_joint(rotate_joint(sim, "right_knee", 0.3), "neck", 0.4)
    r = rewards.exp_reward(rewards.pose_error(sim, ref, LAYOUT), 2.0)
    torch.testing.assert_close(r, torch.full((4,), math.exp(-2 * (0.09 + 0.16))))
    _, release = terms_of(RELEASE, rotate_joint(ref, "right_knee", 0.3), ref)
    torch.testing.assert_close(release["pose"], torch.full((4,), math.exp(-2 * W_KNEE * 0.09)), rtol=1e-4, atol=0)


def test_pose_term_is_shortest_arc_for_negated_quaternions():
    sim, ref = pair()
    sim.joint_q[:, LAYOUT.ball_q_idx] *= -1.0
    sim.root_rot = -sim.root_rot
    for cfg in (PAPER, RELEASE):
        _, terms = terms_of(cfg, sim, ref)
        assert torch.all(terms["pose"] >= 0.99999)
    _, release = terms_of(RELEASE, sim, ref)
    assert torch.all(release["root"] >= 0.99999)
    # Past pi the arc folds back: a 2*pi - 0.3 rotation is 0.3 away.
    far = rotate_joint(ref, "chest", 2 * math.pi - 0.3)
    torch.testing.assert_close(rewards.pose_error(far, ref, LAYOUT), torch.full((4,), 0.09), rtol=1e-4, atol=0)


def test_root_rotation_counts_only_in_release():
    sim, ref = pair()
    sim.root_rot = quat_mul(sim.root_rot, axis_angle([0.0, 1.0, 0.0], 0.3))
    _, paper = terms_of(PAPER, sim, ref)
    _, release = terms_of(RELEASE, sim, ref)
    assert torch.all(paper["pose"] >= 0.99999)
    torch.testing.assert_close(release["pose"], torch.full((4,), math.exp(-2 * W_ROOT * 0.09)), rtol=1e-4, atol=0)
    torch.testing.assert_close(release["root"], torch.full((4,), math.exp(-5 * 0.1 * 0.09)), rtol=1e-4, atol=0)


def test_velocity_term():
    sim, ref = pair()
    chest = LAYOUT.ball_qd_idx[0]
    knee = LAYOUT.hinge_qd_idx[LAYOUT.hinge_ids.tolist().index(LAYOUT.index_of("right_knee"))]
    sim.joint_qd[:, chest] += torch.tensor([0.3, 0.4, 0.0])  # |dw|^2 = 0.25
    sim.joint_qd[:, knee] -= 2.0  # 4
    _, paper = terms_of(PAPER, sim, ref)
    torch.testing.assert_close(paper["velocity"], torch.full((4,), math.exp(-0.1 * 4.25)))
    _, release = terms_of(RELEASE, sim, ref)
    expect = math.exp(-0.1 * (W_CHEST * 0.25 + W_KNEE * 4.0))
    torch.testing.assert_close(release["velocity"], torch.full((4,), expect), rtol=1e-4, atol=0)
    # The root's angular velocity enters the release's velocity and root terms only.
    sim, ref = pair()
    sim.root_ang_vel = sim.root_ang_vel + torch.tensor([0.0, 0.0, 1.0])
    _, paper = terms_of(PAPER, sim, ref)
    _, release = terms_of(RELEASE, sim, ref)
    assert torch.all(paper["velocity"] >= 0.99999)
    torch.testing.assert_close(release["velocity"], torch.full((4,), math.exp(-0.1 * W_ROOT)), rtol=1e-4, atol=0)
    torch.testing.assert_close(release["root"], torch.full((4,), math.exp(-5 * 0.001)), rtol=1e-5, atol=0)


def test_end_effector_term_world_sum_and_heading_mean():
    sim, ref = pair()
    sim.body_pos[:, HUMANOID_EE[1]] += torch.tensor([0.03, 0.04, 0.0])  # 5 cm
    _, paper = terms_of(PAPER, sim, ref)
    _, release = terms_of(RELEASE, sim, ref)
    torch.testing.assert_close(paper["end_effector"], torch.full((4,), math.exp(-40 * 0.0025)))
    torch.testing.assert_close(release["end_effector"], torch.full((4,), math.exp(-40 * 0.0025 / 4)))
    # A body that is not an end effector does not count.
    sim, ref = pair()
    sim.body_pos[:, 3] += 0.5
    _, paper = terms_of(PAPER, sim, ref)
    assert torch.all(paper["end_effector"] >= 0.99999)


def test_heading_frame_end_effectors_ignore_placement_and_facing():
    ref = random_state(LAYOUT, seed=3)
    sim = move_whole_character(ref, axis_angle([0.0, 0.0, 1.0], 1.1), torch.tensor([2.0, -1.0, 0.0]))
    _, paper = terms_of(PAPER, sim, ref)
    _, release = terms_of(RELEASE, sim, ref)
    torch.testing.assert_close(release["end_effector"], torch.ones(4))
    assert torch.all(paper["end_effector"] < 0.5)
    # Height is measured from the ground under each character: raise the sim with its ground.
    lifted = move_whole_character(ref, axis_angle([0.0, 0.0, 1.0], 0.0), torch.tensor([0.0, 0.0, 0.3]))
    _, on_step = terms_of(RELEASE, lifted, ref, sim_ground_height=torch.full((4,), 0.3))
    _, floating = terms_of(RELEASE, lifted, ref)
    torch.testing.assert_close(on_step["end_effector"], torch.ones(4))
    torch.testing.assert_close(floating["end_effector"], torch.full((4,), math.exp(-40 * 0.09)))


def test_com_term_position_paper_velocity_release():
    sim, ref = pair()
    sim.com_pos = sim.com_pos + torch.tensor([0.0, 0.1, 0.0])
    _, paper = terms_of(PAPER, sim, ref)
    _, release = terms_of(RELEASE, sim, ref)
    torch.testing.assert_close(paper["com"], torch.full((4,), math.exp(-10 * 0.01)))
    assert torch.all(release["com"] >= 0.99999)
    sim, ref = pair()
    sim.com_vel = sim.com_vel + torch.tensor([1.0, 0.0, 0.0])
    _, release = terms_of(RELEASE, sim, ref)
    torch.testing.assert_close(release["com"], torch.full((4,), math.exp(-10 * 0.1)))


def _with_com(cfg, **opts):
    cfg = OmegaConf.to_container(cfg)
    cfg["terms"]["com"].update(opts)
    return cfg


def test_heading_frame_com_ignores_placement_and_facing():
    """A perfect imitation walked in another direction (a heading task's goal): the world-frame COM term of
    the paper collapses, the heading-frame one stays 1, for the position and the velocity alike."""
    ref = random_state(LAYOUT, seed=5)
    sim = move_whole_character(ref, axis_angle([0.0, 0.0, 1.0], 0.8), torch.tensor([1.5, 2.0, 0.0]))
    both = {"position_weight": 1.0, "velocity_weight": 0.1}
    _, world = terms_of(_with_com(PAPER, **both), sim, ref)
    _, heading = terms_of(_with_com(PAPER, frame="heading", **both), sim, ref)
    assert torch.all(world["com"] < 1e-3)
    torch.testing.assert_close(heading["com"], torch.ones(4))


def test_heading_frame_com_hand_computed():
    """Root at the origin facing +x in both; the sim's COM 0.1 m further ahead and 0.2 m lower (as seen from
    its root), its velocity 0.5 m/s slower forward: err = 0.1^2 + 0.2^2 + 0.1 * 0.5^2 = 0.075. Then the
    sim turned by 90 deg about its root (the ref not): in the heading frame nothing changes."""
    ref = random_state(LAYOUT, n=1, seed=7)
    ref.root_pos = torch.tensor([[0.0, 0.0, 0.9]])
    ref.root_rot = torch.tensor([[0.0, 0.0, 0.0, 1.0]])
    ref.com_pos = torch.tensor([[0.05, 0.0, 1.0]])
    ref.com_vel = torch.tensor([[1.0, 0.0, 0.0]])
    sim = ref.clone()
    sim.com_pos = torch.tensor([[0.15, 0.0, 0.8]])
    sim.com_vel = torch.tensor([[0.5, 0.0, 0.0]])
    err = rewards.com_error(sim, ref, 1.0, 0.1, frame="heading")
    torch.testing.assert_close(err, torch.tensor([0.075]))
    turned = move_whole_character(sim, axis_angle([0.0, 0.0, 1.0], math.pi / 2), torch.zeros(3))
    torch.testing.assert_close(rewards.com_error(turned, ref, 1.0, 0.1, frame="heading"), torch.tensor([0.075]))
    # World frame, same numbers before the turn; after it the COM is at (0, 0.15) moving along +y.
    torch.testing.assert_close(rewards.com_error(sim, ref, 1.0, 0.1, "world"), torch.tensor([0.075]))
    world = 0.05**2 + 0.15**2 + 0.2**2 + 0.1 * (1.0**2 + 0.5**2)
    torch.testing.assert_close(rewards.com_error(turned, ref, 1.0, 0.1, "world"), torch.tensor([world]))
    # Height is measured from the ground under the sim: with that ground 0.2 m lower, the COM heights agree.
    torch.testing.assert_close(
        rewards.com_error(sim, ref, 1.0, 0.0, frame="heading", sim_ground_height=torch.tensor([-0.2])),
        torch.tensor([0.01]),
    )
    with pytest.raises(ValueError, match="com frame"):
        rewards.com_error(sim, ref, 1.0, 0.0, frame="root")


def test_root_term_position():
    sim, ref = pair()
    sim.root_pos = sim.root_pos + torch.tensor([0.1, 0.0, 0.0])
    sim.root_lin_vel = sim.root_lin_vel + torch.tensor([0.0, 0.0, 1.0])
    _, release = terms_of(RELEASE, sim, ref)
    torch.testing.assert_close(release["root"], torch.full((4,), math.exp(-5 * (0.01 + 0.01))))


def test_total_is_normalized_weighted_sum():
    sim, ref = pair()
    sim = rotate_joint(sim, "chest", 0.3)
    total, terms = terms_of(PAPER, sim, ref)
    torch.testing.assert_close(total, 0.65 * terms["pose"] + 0.35)
    # The port's weights: com off, the rest divided by 0.9.
    port = OmegaConf.merge(RELEASE, {"terms": {"com": {"weight": 0.0}}})
    total, terms = terms_of(port, sim, ref)
    assert "com" not in terms
    torch.testing.assert_close(total, (0.5 * terms["pose"] + 0.4) / 0.9)
    total_same, _ = terms_of(port, ref, ref)
    torch.testing.assert_close(total_same, torch.ones(4), atol=1e-5, rtol=0)


def test_batched_per_env_values():
    ref = random_state(LAYOUT, n=4, seed=1)
    sim = ref.clone()
    angles = torch.tensor([0.0, 0.1, 0.2, 0.3])
    knee = LAYOUT.hinge_q_idx[LAYOUT.hinge_ids.tolist().index(LAYOUT.index_of("left_knee"))]
    sim.joint_q[:, knee] += angles
    sim.body_pos[:, HUMANOID_EE[0], 2] += angles
    total, terms = terms_of(PAPER, sim, ref)
    torch.testing.assert_close(terms["pose"], torch.exp(-2 * angles**2))
    torch.testing.assert_close(terms["end_effector"], torch.exp(-40 * angles**2))
    torch.testing.assert_close(total, 0.65 * terms["pose"] + 0.15 * terms["end_effector"] + 0.2)


def reward_cfg(**terms):
    return {"terms": terms, "include_root_rotation": False}


def test_config_errors_are_explicit():
    with pytest.raises(ConfigError, match=r"reward.terms.posee: unknown reward term 'posee' \(known terms: \["):
        ImitationReward.from_config(reward_cfg(posee={"weight": 1.0, "scale": 1.0}), LAYOUT, EE)
    with pytest.raises(ConfigError, match=r"reward.terms.pose: the pose term takes no option \['frame'\]"):
        ImitationReward.from_config(reward_cfg(pose={"weight": 1.0, "scale": 1.0, "frame": "world"}), LAYOUT, EE)
    with pytest.raises(ConfigError, match=r"reward.terms.com: the com term needs option \['velocity_weight', 'fr"):
        ImitationReward.from_config(reward_cfg(com={"weight": 1.0, "scale": 1.0, "position_weight": 1.0}), LAYOUT, EE)
    with pytest.raises(ConfigError, match=r"reward.terms.pose.scale: .*Float"):  # the schema's types
        ImitationReward.from_config(reward_cfg(pose={"weight": 1.0, "scale": "big"}), LAYOUT, EE)
    with pytest.raises(ConfigError, match=r"reward.terms.com.frame='root' is not allowed"):  # and its bounds
        ImitationReward.from_config(reward_cfg(com={"weight": 1.0, "scale": 1.0, "position_weight": 1.0,
                                                    "velocity_weight": 0.0, "frame": "root"}), LAYOUT, EE)
    bad_names = OmegaConf.merge(RELEASE, {"joint_weights_from": None, "joint_weights": {"right_wrist": 0.0}})
    with pytest.raises(ConfigError, match=r"reward.joint_weights do not match .*unknown \['right_wrist'\]"):
        ImitationReward.from_config(bad_names, LAYOUT, EE)
    both = OmegaConf.merge(RELEASE, {"joint_weights": {"chest": 1.0}})
    with pytest.raises(ConfigError, match=r"reward.joint_weights: reward.joint_weights_from=character takes"):
        ImitationReward.from_config(both, LAYOUT, EE, character_weights=humanoid_joint_weights())
    with pytest.raises(ConfigError, match=r"reward.joint_weights_from='body' is not allowed"):
        ImitationReward.from_config(OmegaConf.merge(RELEASE, {"joint_weights_from": "body"}), LAYOUT, EE)
    with pytest.raises(ValueError, match="pass the character's reward_joint_weights"):
        ImitationReward.from_config(RELEASE, LAYOUT, EE)
    with pytest.raises(ValueError, match="positive weight"):
        ImitationReward.from_config(reward_cfg(pose={"weight": 0.0, "scale": 1.0}), LAYOUT, EE)


def test_registry_lookup_names_the_known_terms():
    assert reward_term("pose") is REWARD_TERMS["pose"]
    with pytest.raises(ConfigError) as info:
        reward_term("elbow_height")
    assert "unknown reward term 'elbow_height'" in str(info.value)
    assert all(name in str(info.value) for name in REWARD_TERMS)
    assert term_options(REWARD_TERMS["pose"]) == ()
    assert term_options(REWARD_TERMS["end_effector"]) == ("frame", "reduce")


def test_logged_term_values_are_the_term_functions_values():
    """A hand-made pair (chest turned by 0.3 rad, one end effector 5 cm off): what the logs and the evaluation
    read from a step (mimic.algos.step_info) is what the term functions give."""
    sim, ref = pair()
    sim = rotate_joint(sim, "chest", 0.3)
    sim.body_pos[:, HUMANOID_EE[1]] += torch.tensor([0.03, 0.04, 0.0])
    total, terms = terms_of(PAPER, sim, ref)
    inputs = ImitationReward.from_config(PAPER, LAYOUT, EE).inputs
    pose = rewards.exp_reward(REWARD_TERMS["pose"](sim, ref, inputs, 0.0), 2.0)
    end_effector = rewards.exp_reward(
        REWARD_TERMS["end_effector"](sim, ref, inputs, 0.0, frame="world", reduce="sum"), 40.0)
    torch.testing.assert_close(pose, torch.full((4,), math.exp(-2 * 0.09)))
    torch.testing.assert_close(end_effector, torch.full((4,), math.exp(-40 * 0.0025)))
    # A step as MimicEnv writes it (terms under "reward_terms", [N, 1]), in a batch of 3 such steps.
    step = TensorDict(reward=total.unsqueeze(-1), reward_terms=TensorDict(
        {**{k: v.unsqueeze(-1) for k, v in terms.items()}, "imitation": total.unsqueeze(-1)}, batch_size=[4]),
        batch_size=[4])
    info = step_info(step, 4)
    torch.testing.assert_close(info["reward_pose"], pose)
    torch.testing.assert_close(info["reward_end_effector"], end_effector)
    torch.testing.assert_close(info["reward_imitation"], total)
    batch = TensorDict(next=torch.stack([step, step, step], dim=1), batch_size=[4, 3])
    means = reward_term_means(batch)
    assert set(means) == {"reward_pose", "reward_velocity", "reward_end_effector", "reward_com", "reward_imitation"}
    assert means["reward_pose"] == pytest.approx(math.exp(-2 * 0.09), rel=1e-6)
    assert means["reward_end_effector"] == pytest.approx(math.exp(-40 * 0.0025), rel=1e-6)
    assert means["reward_imitation"] == pytest.approx(float(total.mean()), rel=1e-6)


def test_release_joint_weights_sum_to_one_and_map_by_name():
    w = humanoid_joint_weights()
    assert RELEASE.joint_weights_from == "character"
    assert sum(w.values()) == pytest.approx(1.0, abs=1e-5)
    assert w["right_hip"] == w["left_hip"] == pytest.approx(0.5 / 4.8, abs=1e-6)
    inputs = ImitationReward.from_config(RELEASE, LAYOUT, EE, character_weights=w).inputs
    assert inputs.root_weight == w["root"]
    assert inputs.joint_weights.tolist() == torch.tensor([w[n] for n in LAYOUT.names]).tolist()


# The humanoid's weights as conf/reward/deepmimic_release.yaml listed them before they moved to its character config.
RELEASE_WEIGHTS_IN_THE_REWARD = {
    "root": 0.208333, "chest": 0.104167, "neck": 0.0625, "right_shoulder": 0.0625, "right_elbow": 0.041667,
    "left_shoulder": 0.0625, "left_elbow": 0.041667, "right_hip": 0.104167, "right_knee": 0.0625,
    "right_ankle": 0.041667, "left_hip": 0.104167, "left_knee": 0.0625, "left_ankle": 0.041667,
}


def test_humanoid_release_reward_is_bit_identical_to_its_reward_config_weights():
    """The character's weights give the humanoid exactly the released reward it had with them in the reward."""
    explicit = OmegaConf.merge(RELEASE, {"joint_weights_from": None, "joint_weights": RELEASE_WEIGHTS_IN_THE_REWARD})
    for seed in range(3):
        sim, ref = random_state(LAYOUT, n=64, seed=2 * seed), random_state(LAYOUT, n=64, seed=2 * seed + 1)
        total, terms = terms_of(RELEASE, sim, ref)
        total_before, terms_before = ImitationReward.from_config(explicit, LAYOUT, EE)(sim, ref)
        assert torch.equal(total, total_before)
        assert terms.keys() == terms_before.keys()
        assert all(torch.equal(terms[k], terms_before[k]) for k in terms)


def test_character_weights_without_the_root_rotation_leave_out_the_root():
    no_root = OmegaConf.merge(RELEASE, {"include_root_rotation": False})
    inputs = ImitationReward.from_config(no_root, LAYOUT, EE, character_weights=humanoid_joint_weights()).inputs
    assert inputs.root_weight == 0.0
    assert inputs.joint_weights[LAYOUT.index_of("chest")].item() == pytest.approx(0.104167)


def test_task_mix():
    r_i, r_g = torch.tensor([1.0, 0.5, 0.0]), torch.tensor([0.0, 1.0, 1.0])
    torch.testing.assert_close(task_mix(r_i, r_g, 0.7, 0.3), torch.tensor([0.7, 0.65, 0.3]))
    torch.testing.assert_close(task_mix(r_i, r_g, 1.0, 1.0), torch.tensor([0.5, 0.75, 0.5]))
