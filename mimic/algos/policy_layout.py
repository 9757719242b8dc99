"""What each entry of a policy's input (the observation) and output (the action) means, read off the env the
policy was trained in and the run's config: the document that goes beside an exported model.

The observation is ``[paper state | reference action | task goal | heightmap]`` (``MimicEnv._observe``), the
paper state laid out as in ``mimic.envs.observations.mimic_observation``; the action is per actuated joint in the
character's order (``mimic.envs.actions``). The env is only read here (duck-typed: ``character``, ``task``,
``heightmap_layout``, the specs), so the learner's package still imports nothing of ``mimic.envs``. The slices are
checked to cover the env's observation and action exactly, so a layout that drifts from the env fails the export
instead of mislabelling it.
"""

from __future__ import annotations

from mimic.motion.joint_layout import ROOT_COORDS

HEADING_FRAME = ("heading frame: origin at the root's ground projection, rotated about +z by the root's heading "
                 "(yaw of the root's +x axis); z up, SI units")
# Per joint type: what its action entries are (mimic/envs/actions.py).
ACTION_ENTRIES = {"ball": ("angle", "axis_x", "axis_y", "axis_z"), "hinge": ("angle",)}


def _slices(parts: list[tuple[str, int, dict]]) -> list[dict]:
    """Consecutive ``{"name", "start", "stop", ...}`` entries from (name, width, details) parts."""
    out, start = [], 0
    for name, width, details in parts:
        out.append({"name": name, "start": start, "stop": start + width, **details})
        start += width
    return out


def _checked(slices: list[dict], dim: int, what: str) -> list[dict]:
    covered = slices[-1]["stop"] if slices else 0
    if covered != dim:
        raise RuntimeError(f"the {what} layout covers {covered} entries but the env's {what} has {dim}: "
                           f"mimic/algos/policy_layout.py is out of date with the env")
    return slices


def action_layout(character, action_dim: int) -> list[dict]:
    """One slice per actuated joint: its name, type, entries and joint limits [lo, hi] (rad)."""
    # An action shares joint_q's layout without the root (4 entries per ball, 1 per hinge).
    starts = [start - ROOT_COORDS for start in character.layout.coord_start] + [action_dim]
    parts = []
    for j, (name, kind) in enumerate(zip(character.joint_names, character.joint_types)):
        width = starts[j + 1] - starts[j]
        entries = ACTION_ENTRIES[kind]
        if len(entries) != width:
            raise RuntimeError(f"joint {name!r} ({kind}) takes {width} action entries, expected {len(entries)}")
        parts.append((name, width, {"type": kind, "entries": list(entries),
                                    "limits": [round(float(v), 6) for v in character.joint_limits[j]]}))
    return _checked(_slices(parts), action_dim, "action")


def observation_layout(env, cfg) -> list[dict]:
    """The observation's slices, in order, for ``env`` built from the run config ``cfg``."""
    bodies = len(env.character.body_names)
    descriptions = {
        "phase": "phase of the reference clip in [0, 1)",
        "root_height": "root height above the ground (m)",
        "body_positions": "body origins relative to the root, heading frame (m); the root's own entry is zero",
        "body_rotations": "body orientations in the heading frame, quaternion (x, y, z, w) with w >= 0",
        "body_linear_velocities": "heading frame (m/s)",
        "body_angular_velocities": "heading frame (rad/s)",
    }
    parts = []
    for name, fixed, per_body in env.observation_parts:  # the env's own table (mimic.envs.observations)
        details = {"per_body": per_body, "bodies": "see 'bodies' (root first)"} if per_body else {}
        parts.append((name, fixed + per_body * bodies, {**details, "description": descriptions[name]}))
    action_dim = env.action_spec.shape[-1]
    if cfg.env.reference_action_obs:
        parts.append(("reference_action", action_dim, {
            "per_joint": "as 'action.joints'",
            "description": "the normalised action whose PD targets are the reference pose one policy step ahead"}))
    if env.task is not None:
        parts.append(("task_goal", int(env.task.goal_dim), {
            "task": str(cfg.task.name),
            "description": f"goal of the '{cfg.task.name}' task in the heading frame "
                           f"(mimic/envs/tasks/{cfg.task.name}.py)"}))
    heightmap = getattr(env, "heightmap_layout", None)
    if heightmap is not None:
        rows, cols = heightmap["shape"]
        parts.append(("heightmap", rows * cols, {
            "shape": [rows, cols],
            "description": "ground height minus root height (m) on a grid in the heading frame, row-major: "
                           f"{rows} rows ahead of the root x {cols} across it (mimic/envs/heightmap.py)"}))
    return _checked(_slices(parts), env.observation_spec["observation"].shape[-1], "observation")


def env_action_steps(cfg) -> list[str]:
    """What the env does with the policy's action before the PD controllers see it (``MimicEnv._step``)."""
    steps = []
    if cfg.env.residual_action:
        added = ("the observation's 'reference_action' slice" if cfg.env.reference_action_obs
                 else "the normalised action of the reference pose one policy step ahead")
        steps.append(f"adds the reference action ({added}): the policy outputs an offset (env.residual_action)")
    steps += ["clamps every entry to [-1, 1]",
              "maps it to PD targets per joint (mimic/envs/actions.py): ball: angle = a_angle * 2 (hi - lo) about "
              "the axis (a_x, a_y, a_z) + axis offset; hinge: angle = (lo + hi) / 2 + a * 2 (hi - lo)"]
    return steps


def policy_layout(env, cfg) -> dict:
    """The observation and action layouts of the policy trained on ``env`` (built from the run config ``cfg``)."""
    character = env.character
    action_dim = env.action_spec.shape[-1]
    return {
        "character": character.name,
        "skill": str(cfg.skill.name),
        "task": str(cfg.task.name),
        "policy_hz": float(cfg.env.policy_hz),
        "frames": HEADING_FRAME,
        "bodies": list(character.body_names),
        "observation": {"dim": env.observation_spec["observation"].shape[-1],
                        "slices": observation_layout(env, cfg)},
        "action": {"dim": action_dim, "env_applies": env_action_steps(cfg),
                   "joints": action_layout(character, action_dim)},
    }
