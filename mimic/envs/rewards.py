"""DeepMimic's imitation reward as pure batched functions of two ``CharacterState`` s (simulated vs reference
at the same time). Every term is an error ``err >= 0`` turned into a reward by ``exp(-scale * err)``.

The terms come from the registry :data:`REWARD_TERMS` (name -> term function); :class:`ImitationReward` combines
the ones a reward config names under ``terms:``. Adding a term is one function here, one entry in the registry and
one in ``conf/reward/*.yaml``. MimicEnv reports every term's value per step (its ``reward_terms`` entry), which
the logs and the evaluation record as ``reward_<term>``.

Two configurations live in ``conf/reward/``: ``paper.yaml`` (Peng et al. 2018, eq. 5-9) and
``deepmimic_release.yaml`` (the released code's constants). The released pose and velocity terms weigh each joint
by its character's numbers (``joint_weights_from: character``: ``reward_joint_weights`` in
``conf/character/<name>.yaml``), so one reward config fits every character. Deliberate departures from the released
code and its pybullet port:

* every rotation difference, the root's included, is the shortest arc (the port's root term treats q and -q
  as 2*pi apart);
* the reference's velocities are the motion library's, never zeros (the port reads its kinematic character's
  joint velocities back as 0 after stepping, so its velocity term penalises |qd_sim|^2 instead).
"""

from __future__ import annotations

import dataclasses
import inspect
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import torch

from mimic.config import RewardCfg, RewardTermCfg, typed_section
from mimic.errors import ConfigError
from mimic.motion.joint_layout import JointLayout
from mimic.motion.rotations import heading_quat_inv, quat_diff_angle, quat_rotate
from mimic.motion.state import CharacterState

if TYPE_CHECKING:
    from mimic.envs.character import Character

__all__ = [
    "exp_reward",
    "joint_rotation_angles",
    "joint_velocity_sq_errors",
    "pose_error",
    "velocity_error",
    "end_effector_positions",
    "end_effector_error",
    "com_error",
    "root_error",
    "TermInputs",
    "REWARD_TERMS",
    "reward_term",
    "term_options",
    "ImitationReward",
    "task_mix",
]


def exp_reward(err: torch.Tensor, scale: float) -> torch.Tensor:
    return torch.exp(-scale * err)


# ---------------------------------------------------------------------------------------------- per joint


def joint_rotation_angles(q0: torch.Tensor, q1: torch.Tensor, layout: JointLayout) -> torch.Tensor:
    """[N, J] rotation difference per joint between two joint_q batches: the shortest-arc angle of the
    quaternion difference for ball joints (q and -q are the same rotation), |delta angle| for hinges (their
    limits lie inside (-pi, pi), so the plain difference is the arc)."""
    ball = quat_diff_angle(q0[:, layout.ball_q_idx], q1[:, layout.ball_q_idx])
    hinge = (q1[:, layout.hinge_q_idx] - q0[:, layout.hinge_q_idx]).abs()
    return layout.scatter(ball, hinge)


def joint_velocity_sq_errors(qd0: torch.Tensor, qd1: torch.Tensor, layout: JointLayout) -> torch.Tensor:
    """[N, J] squared velocity difference per joint: |delta w|^2 of a ball's 3-vector, (delta rate)^2 of a
    hinge. Both batches must use the same convention (ball velocities in the parent frame)."""
    diff = qd1 - qd0
    ball = diff[:, layout.ball_qd_idx].square().sum(-1)
    hinge = diff[:, layout.hinge_qd_idx].square()
    return layout.scatter(ball, hinge)


def _weighted_joint_sum(per_joint: torch.Tensor, joint_weights: torch.Tensor | None) -> torch.Tensor:
    if joint_weights is None:
        return per_joint.sum(-1)
    return (per_joint * joint_weights).sum(-1)


# ---------------------------------------------------------------------------------------------- errors


def pose_error(
    sim: CharacterState,
    ref: CharacterState,
    layout: JointLayout,
    joint_weights: torch.Tensor | None = None,
    root_weight: float = 0.0,
) -> torch.Tensor:
    """[N] sum_j w_j theta_j^2 over the local joint rotations (+ root_weight * theta_root^2 of the world
    root orientation). ``joint_weights`` [J], None = all 1 (the paper)."""
    err = _weighted_joint_sum(joint_rotation_angles(sim.joint_q, ref.joint_q, layout).square(), joint_weights)
    root = quat_diff_angle(sim.root_rot, ref.root_rot)
    return err + root_weight * root.square()


def velocity_error(
    sim: CharacterState,
    ref: CharacterState,
    layout: JointLayout,
    joint_weights: torch.Tensor | None = None,
    root_weight: float = 0.0,
) -> torch.Tensor:
    """[N] sum_j w_j |qd_sim_j - qd_ref_j|^2 (+ root_weight * |delta w_root|^2, world frame)."""
    err = _weighted_joint_sum(joint_velocity_sq_errors(sim.joint_qd, ref.joint_qd, layout), joint_weights)
    root = (sim.root_ang_vel - ref.root_ang_vel).square().sum(-1)
    return err + root_weight * root


def end_effector_positions(
    state: CharacterState,
    ee_ids: torch.Tensor,
    frame: str,
    ground_height: torch.Tensor | float = 0.0,
) -> torch.Tensor:
    """[N, E, 3] end-effector body origins.

    ``frame="world"``: env-local world positions (the paper). ``frame="heading"`` (the released code):
    horizontal offset from the root, height above ``ground_height`` ([N], [N, E] or a float), rotated into the
    character's own heading frame, so the term ignores where the character stands and which way it faces.
    """
    p = state.body_pos[:, ee_ids]
    if frame == "world":
        return p
    if frame != "heading":
        raise ValueError(f"end-effector frame must be 'world' or 'heading', got {frame!r}")
    return _heading_frame_points(state, p, ground_height)


def _heading_frame_points(state: CharacterState, p: torch.Tensor, ground_height) -> torch.Tensor:
    """[N, K, 3] world points -> their horizontal offset from the root and height above ``ground_height`` ([N],
    [N, K] or a float), rotated into the character's heading frame."""
    ground = torch.as_tensor(ground_height, dtype=p.dtype, device=p.device)
    if ground.dim() == 1:
        ground = ground.unsqueeze(-1)
    horizontal = p[..., :2] - state.root_pos[:, None, :2]
    height = p[..., 2] - ground
    rel = torch.cat([horizontal, height.unsqueeze(-1)], dim=-1)
    return quat_rotate(heading_quat_inv(state.root_rot).unsqueeze(1), rel)


def end_effector_error(
    sim: CharacterState,
    ref: CharacterState,
    ee_ids: torch.Tensor,
    frame: str,
    reduce: str,
    sim_ground_height: torch.Tensor | float = 0.0,
) -> torch.Tensor:
    """[N] sum (paper) or mean (released code) over end effectors of |p_sim - p_ref|^2. The reference
    stands on z = 0; ``sim_ground_height`` is the terrain height under the simulated character (heading
    frame only)."""
    p_sim = end_effector_positions(sim, ee_ids, frame, sim_ground_height)
    p_ref = end_effector_positions(ref, ee_ids, frame, 0.0)
    sq = (p_sim - p_ref).square().sum(-1)
    if reduce == "sum":
        return sq.sum(-1)
    if reduce == "mean":
        return sq.mean(-1)
    raise ValueError(f"end-effector reduce must be 'sum' or 'mean', got {reduce!r}")


def com_error(
    sim: CharacterState,
    ref: CharacterState,
    position_weight: float,
    velocity_weight: float,
    frame: str,
    sim_ground_height: torch.Tensor | float = 0.0,
) -> torch.Tensor:
    """[N] position_weight |delta p_com|^2 + velocity_weight |delta v_com|^2. The paper uses the position (1, 0);
    the released code the velocity (0, 0.1).

    ``frame="world"`` (the paper): env-local world position and velocity. ``frame="heading"``: the COM's
    horizontal offset from the root and its height above the ground, and its velocity, rotated into each
    character's own heading frame (as ``end_effector_positions`` does), so that a character that walks the clip
    in another direction than the clip's, as a heading task asks, is not penalised for it.
    """
    if frame == "world":
        p_sim, p_ref, v_sim, v_ref = sim.com_pos, ref.com_pos, sim.com_vel, ref.com_vel
    elif frame == "heading":
        p_sim = _heading_frame_points(sim, sim.com_pos.unsqueeze(1), sim_ground_height).squeeze(1)
        p_ref = _heading_frame_points(ref, ref.com_pos.unsqueeze(1), 0.0).squeeze(1)
        v_sim = quat_rotate(heading_quat_inv(sim.root_rot), sim.com_vel)
        v_ref = quat_rotate(heading_quat_inv(ref.root_rot), ref.com_vel)
    else:
        raise ValueError(f"com frame must be 'world' or 'heading', got {frame!r}")
    dp = (p_sim - p_ref).square().sum(-1)
    dv = (v_sim - v_ref).square().sum(-1)
    return position_weight * dp + velocity_weight * dv


def root_error(
    sim: CharacterState,
    ref: CharacterState,
    position_weight: float,
    rotation_weight: float,
    lin_vel_weight: float,
    ang_vel_weight: float,
) -> torch.Tensor:
    """[N] the released code's root term: |dp|^2 + 0.1 theta^2 + 0.01 |dv|^2 + 0.001 |dw|^2 (world frame,
    theta the shortest-arc angle between the root orientations)."""
    dp = (sim.root_pos - ref.root_pos).square().sum(-1)
    theta = quat_diff_angle(sim.root_rot, ref.root_rot)
    dv = (sim.root_lin_vel - ref.root_lin_vel).square().sum(-1)
    dw = (sim.root_ang_vel - ref.root_ang_vel).square().sum(-1)
    return position_weight * dp + rotation_weight * theta.square() + lin_vel_weight * dv + ang_vel_weight * dw


# ---------------------------------------------------------------------------------------------- terms
# A reward term: ``term(sim, ref, inputs, sim_ground_height, **options) -> err [N] >= 0``, rewarded as
# exp(-scale * err). Its keyword-only parameters are its options, which its entry in conf/reward/*.yaml must set
# (besides weight and scale); an option name no term had before also gets a field in mimic.config.RewardTermCfg.


@dataclass(frozen=True)
class TermInputs:
    """What the terms need besides the two states, resolved once per character (on the env's device)."""

    layout: JointLayout
    end_effector_ids: torch.Tensor  # [E] body indices
    joint_weights: torch.Tensor | None  # [J] in the layout's order; None: every joint weighs 1
    root_weight: float  # weight of the root's rotation in the pose and velocity terms


def pose_term(sim, ref, inputs: TermInputs, sim_ground_height) -> torch.Tensor:
    return pose_error(sim, ref, inputs.layout, inputs.joint_weights, inputs.root_weight)


def velocity_term(sim, ref, inputs: TermInputs, sim_ground_height) -> torch.Tensor:
    return velocity_error(sim, ref, inputs.layout, inputs.joint_weights, inputs.root_weight)


def end_effector_term(sim, ref, inputs: TermInputs, sim_ground_height, *, frame: str, reduce: str) -> torch.Tensor:
    return end_effector_error(sim, ref, inputs.end_effector_ids, frame, reduce, sim_ground_height)


def com_term(sim, ref, inputs: TermInputs, sim_ground_height, *, position_weight: float, velocity_weight: float,
             frame: str) -> torch.Tensor:
    return com_error(sim, ref, position_weight, velocity_weight, frame, sim_ground_height)


def root_term(sim, ref, inputs: TermInputs, sim_ground_height, *, position_weight: float, rotation_weight: float,
              lin_vel_weight: float, ang_vel_weight: float) -> torch.Tensor:
    return root_error(sim, ref, position_weight, rotation_weight, lin_vel_weight, ang_vel_weight)


RewardTerm = Callable[..., torch.Tensor]

# Term name (its key under ``terms:`` in conf/reward/*.yaml) -> its function.
REWARD_TERMS: dict[str, RewardTerm] = {
    "pose": pose_term,
    "velocity": velocity_term,
    "end_effector": end_effector_term,
    "com": com_term,
    "root": root_term,
}


def reward_term(name: str) -> RewardTerm:
    """The term called ``name``; a ConfigError listing the known terms if there is none."""
    if name not in REWARD_TERMS:
        raise ConfigError(f"reward.terms.{name}: unknown reward term '{name}' (known terms: {sorted(REWARD_TERMS)})")
    return REWARD_TERMS[name]


def term_options(term: RewardTerm) -> tuple[str, ...]:
    """The options a term takes: its keyword-only parameters."""
    return tuple(p.name for p in inspect.signature(term).parameters.values() if p.kind is p.KEYWORD_ONLY)


def _options_of(name: str, term_cfg: RewardTermCfg) -> dict[str, Any]:
    """The options ``term_cfg`` sets for term ``name``: exactly the ones the term takes (a ConfigError otherwise)."""
    takes = term_options(reward_term(name))
    given = {k: v for k, v in dataclasses.asdict(term_cfg).items() if k not in ("weight", "scale") and v is not None}
    extra = sorted(set(given) - set(takes))
    missing = [k for k in takes if k not in given]
    if extra or missing:
        problems = ([f"takes no option {extra}"] if extra else []) + ([f"needs option {missing}"] if missing else [])
        raise ConfigError(f"reward.terms.{name}: the {name} term {' and '.join(problems)} (its options: "
                          f"{list(takes) or 'none besides weight and scale'})")
    return given


# ---------------------------------------------------------------------------------------------- combined


def _resolve_joint_weights(
    cfg: RewardCfg, layout: JointLayout, character_weights: Mapping[str, float] | None, device
) -> tuple[torch.Tensor | None, float]:
    """The pose and velocity terms' per-joint weights as a [J] tensor in the layout's order (None: every joint 1),
    and the root's weight: from the character (``joint_weights_from: character``) or the reward's own mapping."""
    if cfg.joint_weights_from != "character":
        if cfg.joint_weights is not None and "root" in cfg.joint_weights and not cfg.include_root_rotation:
            raise ConfigError("reward.joint_weights lists 'root' but reward.include_root_rotation is false")
        return _weights_by_name(cfg.joint_weights, cfg.include_root_rotation, layout, "reward.joint_weights", device)
    if cfg.joint_weights is not None:
        raise ConfigError("reward.joint_weights: reward.joint_weights_from=character takes the character's weights, "
                          "so set one of the two (the other null)")
    if character_weights is None:
        raise ValueError("reward.joint_weights_from=character: pass the character's reward_joint_weights")
    # The character's weights serve every reward form: one without the root's rotation leaves out its weight.
    return _weights_by_name(character_weights, cfg.include_root_rotation, layout, "character.reward_joint_weights",
                            device)


def _weights_by_name(joint_weights: Mapping[str, float] | None, include_root: bool, layout: JointLayout, key: str,
                     device) -> tuple[torch.Tensor | None, float]:
    """Weights by joint NAME (``key`` names them in errors) -> a [J] tensor in the layout's order, and the root's
    weight (``joint_weights['root']``, 1 if it has none; 0 without ``include_root``)."""
    if joint_weights is None:
        return None, (1.0 if include_root else 0.0)
    by_name = {str(k): float(v) for k, v in dict(joint_weights).items()}
    root = by_name.pop("root", 1.0)
    unknown = sorted(set(by_name) - set(layout.names))
    missing = [n for n in layout.names if n not in by_name]
    if unknown or missing:
        raise ConfigError(
            f"{key} do not match the character's joints: unknown {unknown}, missing {missing} "
            f"(character joints: {list(layout.names)})"
        )
    weights = torch.tensor([by_name[n] for n in layout.names], dtype=torch.float32, device=device)
    return weights, (root if include_root else 0.0)


@dataclass
class ImitationReward:
    """The imitation reward of one config, resolved once for one character (build it at env construction).

    ``weights`` are the YAML weights divided by their sum, so the total of a perfect imitation is exactly 1
    whatever the YAML's weights add up to (the port's 0.5/0.05/0.15/0.2 with com off becomes /0.9, as it
    does). Terms with weight 0 are not computed and not reported.
    """

    weights: dict[str, float]
    scales: dict[str, float]
    terms: dict[str, tuple[RewardTerm, dict[str, Any]]]  # name -> (its function, its options)
    inputs: TermInputs

    @staticmethod
    def from_config(cfg: RewardCfg | Mapping, layout: JointLayout, ee_ids: torch.Tensor, device=None,
                    character_weights: Mapping[str, float] | None = None) -> ImitationReward:
        """From ``conf/reward/<name>.yaml`` (a RewardCfg, or a mapping checked against it). ``character_weights``:
        the character's ``reward_joint_weights`` (by joint name, 'root' included), which a reward with
        ``joint_weights_from: character`` needs."""
        cfg = cfg if isinstance(cfg, RewardCfg) else typed_section(cfg, RewardCfg, "reward")
        device = device if device is not None else layout.device
        layout = layout.to(device)
        joint_w, root_w = _resolve_joint_weights(cfg, layout, character_weights, device)
        inputs = TermInputs(layout, torch.as_tensor(ee_ids, dtype=torch.long, device=device), joint_w, root_w)
        weights, scales, terms = {}, {}, {}
        for name, term_cfg in cfg.terms.items():
            options = _options_of(name, term_cfg)
            if term_cfg.weight == 0.0:
                continue
            weights[name], scales[name] = float(term_cfg.weight), float(term_cfg.scale)
            terms[name] = (reward_term(name), options)
        total = sum(weights.values())
        if total <= 0.0:
            raise ConfigError("reward.terms: the imitation reward needs at least one term with a positive weight")
        return ImitationReward({k: w / total for k, w in weights.items()}, scales, terms, inputs)

    @staticmethod
    def of_character(cfg: RewardCfg | Mapping, character: Character, device=None) -> ImitationReward:
        """The reward of ``cfg`` for ``character`` (its joint layout, end effectors and joint weights)."""
        return ImitationReward.from_config(cfg, character.layout, torch.tensor(character.end_effector_ids),
                                           device=device, character_weights=character.reward_joint_weights)

    def __call__(
        self, sim: CharacterState, ref: CharacterState, sim_ground_height: torch.Tensor | float = 0.0
    ) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """(total [N] in [0, 1], {term name: its reward exp(-scale*err) [N], before weighting})."""
        terms = {
            name: exp_reward(term(sim, ref, self.inputs, sim_ground_height, **options), self.scales[name])
            for name, (term, options) in self.terms.items()
        }
        total = sum(self.weights[name] * r for name, r in terms.items())
        return total, terms


def task_mix(r_imitation: torch.Tensor, r_task: torch.Tensor, w_imitation: float, w_task: float):
    """r = w_I r_I + w_G r_G (paper eq. 4), the weights divided by their sum so that the maximum stays 1."""
    total = w_imitation + w_task
    return (w_imitation * r_imitation + w_task * r_task) / total
