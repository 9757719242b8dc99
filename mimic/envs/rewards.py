"""DeepMimic's imitation reward as pure batched functions of two ``CharacterState`` s (simulated vs reference
at the same time). Every term is an error ``err >= 0`` turned into a reward by ``exp(-scale * err)``.

Two configurations live in ``conf/reward/``: ``paper.yaml`` (Peng et al. 2018, eq. 5-9) and
``deepmimic_release.yaml`` (the released code's constants). Deliberate departures from the released code and
its pybullet port:

* every rotation difference, the root's included, is the shortest arc (the port's root term treats q and -q
  as 2*pi apart);
* the reference's velocities are the motion library's, never zeros (the port reads its kinematic character's
  joint velocities back as 0 after stepping, so its velocity term penalises |qd_sim|^2 instead).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import torch

from mimic.motion.joint_layout import JointLayout
from mimic.motion.rotations import heading_quat_inv, quat_diff_angle, quat_rotate
from mimic.motion.state import CharacterState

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
    "pose_reward",
    "velocity_reward",
    "end_effector_reward",
    "com_reward",
    "root_reward",
    "ImitationReward",
    "imitation_reward",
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
    frame: str = "world",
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
    frame: str = "world",
    reduce: str = "sum",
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
    position_weight: float = 1.0,
    velocity_weight: float = 0.0,
    frame: str = "world",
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
    position_weight: float = 1.0,
    rotation_weight: float = 0.1,
    lin_vel_weight: float = 0.01,
    ang_vel_weight: float = 0.001,
) -> torch.Tensor:
    """[N] the released code's root term: |dp|^2 + 0.1 theta^2 + 0.01 |dv|^2 + 0.001 |dw|^2 (world frame,
    theta the shortest-arc angle between the root orientations)."""
    dp = (sim.root_pos - ref.root_pos).square().sum(-1)
    theta = quat_diff_angle(sim.root_rot, ref.root_rot)
    dv = (sim.root_lin_vel - ref.root_lin_vel).square().sum(-1)
    dw = (sim.root_ang_vel - ref.root_ang_vel).square().sum(-1)
    return position_weight * dp + rotation_weight * theta.square() + lin_vel_weight * dv + ang_vel_weight * dw


# ---------------------------------------------------------------------------------------------- rewards


def pose_reward(sim, ref, layout, scale: float = 2.0, joint_weights=None, root_weight: float = 0.0):
    return exp_reward(pose_error(sim, ref, layout, joint_weights, root_weight), scale)


def velocity_reward(sim, ref, layout, scale: float = 0.1, joint_weights=None, root_weight: float = 0.0):
    return exp_reward(velocity_error(sim, ref, layout, joint_weights, root_weight), scale)


def end_effector_reward(sim, ref, ee_ids, scale: float = 40.0, frame="world", reduce="sum", sim_ground_height=0.0):
    return exp_reward(end_effector_error(sim, ref, ee_ids, frame, reduce, sim_ground_height), scale)


def com_reward(sim, ref, scale: float = 10.0, position_weight: float = 1.0, velocity_weight: float = 0.0):
    return exp_reward(com_error(sim, ref, position_weight, velocity_weight), scale)


def root_reward(sim, ref, scale: float = 5.0, **weights):
    return exp_reward(root_error(sim, ref, **weights), scale)


# ---------------------------------------------------------------------------------------------- combined

# Keys a term accepts in the YAML besides weight and scale.
_TERM_OPTIONS = {
    "pose": set(),
    "velocity": set(),
    "end_effector": {"frame", "reduce"},
    "com": {"position_weight", "velocity_weight", "frame"},
    "root": {"position_weight", "rotation_weight", "lin_vel_weight", "ang_vel_weight"},
}

ErrorFn = Callable[[CharacterState, CharacterState, "torch.Tensor | float"], torch.Tensor]


def _resolve_joint_weights(
    joint_weights: Mapping[str, float] | None, include_root: bool, layout: JointLayout, device
) -> tuple[torch.Tensor | None, float]:
    """Per-joint weights by joint NAME -> a [J] tensor in the layout's order, and the root's weight."""
    if joint_weights is None:
        return None, (1.0 if include_root else 0.0)
    by_name = {str(k): float(v) for k, v in dict(joint_weights).items()}
    if "root" in by_name and not include_root:
        raise ValueError("joint_weights lists 'root' but include_root_rotation is false")
    root = by_name.pop("root", 1.0) if include_root else 0.0
    unknown = sorted(set(by_name) - set(layout.names))
    missing = [n for n in layout.names if n not in by_name]
    if unknown or missing:
        raise ValueError(
            f"joint_weights do not match the character's joints: unknown {unknown}, missing {missing} "
            f"(character joints: {list(layout.names)})"
        )
    return torch.tensor([by_name[n] for n in layout.names], dtype=torch.float32, device=device), root


@dataclass
class ImitationReward:
    """The imitation reward of one config, resolved once for one character (build it at env construction).

    ``weights`` are the YAML weights divided by their sum, so the total of a perfect imitation is exactly 1
    whatever the YAML's weights add up to (the port's 0.5/0.05/0.15/0.2 with com off becomes /0.9, as it
    does). Terms with weight 0 are not computed and not reported.
    """

    weights: dict[str, float]
    scales: dict[str, float]
    errors: dict[str, ErrorFn]

    @staticmethod
    def from_config(cfg: Mapping, layout: JointLayout, ee_ids: torch.Tensor, device=None) -> "ImitationReward":
        terms = cfg["terms"]
        unknown = sorted(set(terms) - set(_TERM_OPTIONS))
        if unknown:
            raise ValueError(f"unknown reward terms {unknown}; known: {sorted(_TERM_OPTIONS)}")
        device = device if device is not None else layout.device
        layout = layout.to(device)
        ee_ids = torch.as_tensor(ee_ids, dtype=torch.long, device=device)
        joint_w, root_w = _resolve_joint_weights(
            cfg.get("joint_weights"), bool(cfg.get("include_root_rotation", False)), layout, device
        )

        def term_fn(name: str, opts: dict) -> ErrorFn:
            if name == "pose":
                return lambda s, r, g: pose_error(s, r, layout, joint_w, root_w)
            if name == "velocity":
                return lambda s, r, g: velocity_error(s, r, layout, joint_w, root_w)
            if name == "end_effector":
                return lambda s, r, g: end_effector_error(s, r, ee_ids, sim_ground_height=g, **opts)
            if name == "com":
                return lambda s, r, g: com_error(s, r, sim_ground_height=g, **opts)
            return lambda s, r, g: root_error(s, r, **opts)

        weights, scales, errors = {}, {}, {}
        for name, term in terms.items():
            term = dict(term)
            weight, scale = float(term.pop("weight")), float(term.pop("scale"))
            bad = sorted(set(term) - _TERM_OPTIONS[name])
            if bad:
                raise ValueError(f"reward term {name!r}: unknown options {bad}")
            if weight == 0.0:
                continue
            weights[name], scales[name], errors[name] = weight, scale, term_fn(name, term)
        total = sum(weights.values())
        if total <= 0.0:
            raise ValueError("the imitation reward needs at least one term with a positive weight")
        return ImitationReward({k: w / total for k, w in weights.items()}, scales, errors)

    def __call__(
        self, sim: CharacterState, ref: CharacterState, sim_ground_height: torch.Tensor | float = 0.0
    ) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """(total [N] in [0, 1], {term name: its reward exp(-scale*err) [N], before weighting})."""
        terms = {
            name: exp_reward(fn(sim, ref, sim_ground_height), self.scales[name]) for name, fn in self.errors.items()
        }
        total = sum(self.weights[name] * r for name, r in terms.items())
        return total, terms


def imitation_reward(
    sim: CharacterState,
    ref: CharacterState,
    cfg: Mapping,
    layout: JointLayout,
    ee_ids: torch.Tensor,
    sim_ground_height: torch.Tensor | float = 0.0,
) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
    """One-off form of ``ImitationReward.from_config(cfg, layout, ee_ids)(sim, ref)``; an env should build
    the ``ImitationReward`` once instead of resolving the config every step."""
    fn = ImitationReward.from_config(cfg, layout, ee_ids, device=sim.root_pos.device)
    return fn(sim, ref, sim_ground_height)


def task_mix(r_imitation: torch.Tensor, r_task: torch.Tensor, w_imitation: float = 0.7, w_task: float = 0.3):
    """r = w_I r_I + w_G r_G (paper eq. 4), the weights divided by their sum so that the maximum stays 1."""
    total = w_imitation + w_task
    return (w_imitation * r_imitation + w_task * r_task) / total
