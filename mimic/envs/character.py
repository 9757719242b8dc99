"""A simulated character: its MJCF asset plus its config (PD gains, torque limits, joint limits that scale
actions, end effectors, bodies whose ground contact ends an episode, the clip-joint map and its skills).

The MJCF is the single source of the structure (bodies, parents, joint types, hinge axes, masses, COMs); it is
parsed with ``mujoco``, whose body and joint order (depth-first, XML order) is also the order Newton's
``add_mjcf`` produces. Everything else comes from ``conf/character/<name>.yaml``.

Layouts (all in the MJCF joint order, root first):

* coordinates (``joint_q``, Newton's layout): free root ``[p(3), q_xyzw(4)]``, then 4 per ball, 1 per hinge;
* DoFs (``joint_qd``): root ``[v(3), w(3)]``, then 3 per ball, 1 per hinge; ``kp``, ``kd``, ``torque_limit``
  cover the actuated DoFs only, i.e. ``joint_qd[..., 6:]``;
* actions: per actuated joint, a ball's axis-angle ``(theta, axis xyz)`` (4), a hinge's angle (1).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
from omegaconf import OmegaConf

from mimic import ASSETS_DIR, CONF_DIR, PROJECT_ROOT
from mimic.config import CharacterCfg, JointCfg, typed_section
from mimic.errors import ConfigError
from mimic.motion.clip import CLIP_LAYOUTS
from mimic.motion.skeleton import JOINT_COORDS, JOINT_DOFS, Skeleton

CHARACTER_CONF_DIR = CONF_DIR / "character"

JOINT_ACTIONS = {"ball": 4, "hinge": 1}  # the paper's axis-angle targets for balls



def parse_mjcf(path: Path) -> Skeleton:
    """The kinematic tree of an MJCF (MuJoCo's own compiler resolves defaults and includes); bad trees raise
    ``SkeletonError`` (a ValueError) naming the body or joint."""
    return Skeleton.from_mjcf(path)


@dataclass(frozen=True)
class Character:
    """A character's structure (from its MJCF) and control config (from its YAML). See the module docstring
    for the coordinate, DoF and action layouts."""

    name: str
    mjcf_path: Path
    clip_layout: str
    structure: Skeleton  # bodies, parents, joint types, hinge axes, masses, COMs: all from the MJCF
    joint_names: tuple[str, ...]  # actuated joints, MJCF order
    joint_types: tuple[str, ...]  # 'ball' | 'hinge'
    joint_body_ids: tuple[int, ...]  # body driven by each actuated joint
    joint_axes: torch.Tensor  # [J, 3] hinge axis in its body frame; zeros for balls
    joint_coord_starts: tuple[int, ...]  # first coordinate of each actuated joint in joint_q (root takes 0..6)
    joint_dof_starts: tuple[int, ...]  # first DoF of each actuated joint in joint_qd (root takes 0..5)
    joint_action_starts: tuple[int, ...]  # first action entry of each actuated joint
    joint_limits: torch.Tensor  # [J, 2] (lo, hi) rad: DeepMimic limits that scale the actions
    kp: torch.Tensor  # [num_dofs - 6] per actuated DoF
    kd: torch.Tensor  # [num_dofs - 6]
    torque_limit: torch.Tensor  # [num_dofs - 6] N m, per component
    armature: torch.Tensor  # [num_dofs - 6] kg m^2 added to each actuated DoF's inertia (stabilises light links)
    end_effector_ids: tuple[int, ...]  # body indices
    fall_contact_body_ids: tuple[int, ...]  # body indices; a skill's own list overrides it (envs/factory.py)
    clip_joint_map: dict[str, int]  # clip joint name -> index into joint_names
    skills: dict[str, str]  # skill -> clip name or path, as configured

    # ----- structure, forwarded from the MJCF
    @property
    def body_names(self) -> tuple[str, ...]:
        return self.structure.body_names

    @property
    def body_parents(self) -> tuple[int, ...]:
        return self.structure.parents

    @property
    def body_joint_types(self) -> tuple[str, ...]:
        return self.structure.joint_types

    @property
    def body_offsets(self) -> torch.Tensor:
        return self.structure.local_pos

    @property
    def body_masses(self) -> torch.Tensor:
        return self.structure.body_mass

    @property
    def body_coms(self) -> torch.Tensor:
        return self.structure.body_com

    # ----- sizes
    @property
    def num_bodies(self) -> int:
        return len(self.structure.body_names)

    @property
    def num_joints(self) -> int:
        return len(self.joint_names)

    @property
    def num_coords(self) -> int:
        return JOINT_COORDS["free"] + sum(JOINT_COORDS[t] for t in self.joint_types)

    @property
    def num_dofs(self) -> int:
        return JOINT_DOFS["free"] + sum(JOINT_DOFS[t] for t in self.joint_types)

    @property
    def num_actuated_dofs(self) -> int:
        return self.num_dofs - JOINT_DOFS["free"]

    @property
    def action_dim(self) -> int:
        return sum(JOINT_ACTIONS[t] for t in self.joint_types)

    @property
    def state_dim(self) -> int:
        # phase + root height + per body (position 3 + quaternion 4 + linear velocity 3 + angular velocity 3)
        return 2 + 13 * self.num_bodies

    @property
    def total_mass(self) -> float:
        return self.structure.total_mass

    # ----- lookups
    def body_index(self, body: str) -> int:
        try:
            return self.structure.body_names.index(body)
        except ValueError:
            raise ValueError(
                f"character '{self.name}' has no body '{body}' (bodies: {list(self.body_names)})"
            ) from None

    def body_ids(self, bodies, key: str) -> tuple[int, ...]:
        """Indices of the body names ``bodies`` (a list, e.g. a skill's ``fall_contact_bodies``); anything else, or
        a name that is not a body of this character, raises a ValueError naming ``key`` and the bodies."""
        if isinstance(bodies, (str, bytes)) or not isinstance(bodies, (list, tuple)):
            raise ValueError(f"{key}: expected a list of body names of character '{self.name}', got {bodies!r}")
        unknown = [b for b in bodies if b not in self.body_names]
        if unknown:
            raise ValueError(f"{key}: no body {', '.join(map(repr, unknown))} in character '{self.name}' "
                             f"(its bodies: {list(self.body_names)})")
        return tuple(self.body_names.index(b) for b in bodies)

    def joint_index(self, joint: str) -> int:
        try:
            return self.joint_names.index(joint)
        except ValueError:
            raise ValueError(
                f"character '{self.name}' has no actuated joint '{joint}' (joints: {list(self.joint_names)})"
            ) from None

    def skill_clip(self, skill: str) -> str:
        """The clip configured for ``skill`` (a clip name or a path)."""
        if skill not in self.skills:
            raise ConfigError(f"character '{self.name}' has no skill '{skill}' (skills: {sorted(self.skills)})")
        return self.skills[skill]

    def skill_clip_path(self, skill: str) -> Path:
        """The clip file of ``skill``, resolved as described in conf/character/*.yaml."""
        return resolve_clip_path(self.skill_clip(skill), self.clip_layout)


def resolve_clip_path(clip: str, clip_layout: str) -> Path:
    """Find a clip file: a path (absolute or relative to the project root), else a name searched in
    assets/motions/, then in pybullet_data's DeepMimic motions as ``<layout>_<name>.txt`` and ``<name>.txt``."""
    candidates = [Path(clip) if Path(clip).is_absolute() else PROJECT_ROOT / clip]
    with_ext = clip if Path(clip).suffix else f"{clip}.txt"
    candidates.append(ASSETS_DIR / "motions" / with_ext)
    try:
        import pybullet_data

        motions = Path(pybullet_data.getDataPath()) / "data" / "motions"
        name = Path(with_ext)
        candidates += [motions / name.parent / f"{clip_layout}_{name.name}", motions / name]
    except ImportError:
        pass  # pybullet_data is optional: clips may all live in assets/motions
    for path in candidates:
        if path.is_file():
            return path.resolve()
    raise FileNotFoundError(f"clip '{clip}' not found; looked at: {[str(p) for p in candidates]}")


def available_characters() -> list[str]:
    return sorted(p.stem for p in CHARACTER_CONF_DIR.glob("*.yaml"))


def load_character(name_or_cfg: str | Mapping[str, Any] | CharacterCfg) -> Character:
    """Build a :class:`Character` from a name (``conf/character/<name>.yaml``) or an already composed config
    (a :class:`CharacterCfg`, a dict or an OmegaConf ``DictConfig``, as Hydra passes it)."""
    if isinstance(name_or_cfg, str):
        path = CHARACTER_CONF_DIR / f"{name_or_cfg}.yaml"
        if not path.is_file():
            raise ConfigError(f"unknown character '{name_or_cfg}' (available: {available_characters()})")
        cfg = OmegaConf.load(path)
    elif isinstance(name_or_cfg, (Mapping, CharacterCfg)):
        cfg = name_or_cfg
    else:
        raise TypeError(f"load_character takes a name or a config mapping, not {type(name_or_cfg).__name__}")
    return character_from_config(cfg)


def character_from_config(cfg: Mapping[str, Any] | CharacterCfg) -> Character:
    """A :class:`Character` of a config (checked against :class:`mimic.config.CharacterCfg`: types, keys, bounds;
    what types cannot say, how the config fits the MJCF, is checked here)."""
    if not isinstance(cfg, CharacterCfg):
        cfg = typed_section(cfg, CharacterCfg, "character")
    label = f"character config '{cfg.name}'"
    mjcf_path = Path(cfg.mjcf)
    if not mjcf_path.is_absolute():
        mjcf_path = PROJECT_ROOT / mjcf_path
    if not mjcf_path.is_file():
        raise FileNotFoundError(f"{label}: mjcf: file not found: {mjcf_path}")
    structure = parse_mjcf(mjcf_path)

    actuated = [(b, n, t) for b, (n, t) in enumerate(zip(structure.joint_names, structure.joint_types))
                if t in JOINT_ACTIONS]
    unnamed = [structure.body_names[b] for b, n, _ in actuated if n is None]
    if unnamed:
        raise ValueError(f"{label}: mjcf: the joints of bodies {unnamed} have no name; the YAML refers to joints by name")
    joint_names = tuple(n for _, n, _ in actuated)
    joint_types = tuple(t for _, _, t in actuated)
    gains = _validated_gains(cfg.joints, joint_names, label)

    coord_starts, dof_starts, action_starts = [], [], []
    coord, dof, action = JOINT_COORDS["free"], JOINT_DOFS["free"], 0
    kp, kd, torque_limit, armature = [], [], [], []
    for name, kind in zip(joint_names, joint_types):
        coord_starts.append(coord)
        dof_starts.append(dof)
        action_starts.append(action)
        coord, dof, action = coord + JOINT_COORDS[kind], dof + JOINT_DOFS[kind], action + JOINT_ACTIONS[kind]
        n = JOINT_DOFS[kind]
        kp += [gains[name].kp] * n
        kd += [gains[name].kd] * n
        torque_limit += [gains[name].torque_limit] * n
        armature += [cfg.armature if gains[name].armature is None else gains[name].armature] * n

    layout = cfg.clip_layout
    if layout not in CLIP_LAYOUTS:
        raise ValueError(f"{label}: clip_layout: unknown layout '{layout}' (known: {sorted(CLIP_LAYOUTS)})")

    return Character(
        name=cfg.name,
        mjcf_path=mjcf_path.resolve(),
        clip_layout=layout,
        structure=structure,
        joint_names=joint_names,
        joint_types=joint_types,
        joint_body_ids=tuple(b for b, _, _ in actuated),
        joint_axes=structure.hinge_axis[[b for b, _, _ in actuated]].clone(),
        joint_coord_starts=tuple(coord_starts),
        joint_dof_starts=tuple(dof_starts),
        joint_action_starts=tuple(action_starts),
        joint_limits=torch.tensor([gains[n].limits for n in joint_names], dtype=torch.float32),
        kp=torch.tensor(kp, dtype=torch.float32),
        kd=torch.tensor(kd, dtype=torch.float32),
        torque_limit=torch.tensor(torque_limit, dtype=torch.float32),
        armature=torch.tensor(armature, dtype=torch.float32),
        end_effector_ids=_body_ids(cfg.end_effectors, "end_effectors", structure, label),
        fall_contact_body_ids=_body_ids(cfg.fall_contact_bodies, "fall_contact_bodies", structure, label),
        clip_joint_map=_clip_joint_map(cfg.clip_joints, layout, joint_names, joint_types, label),
        skills=dict(cfg.skills),
    )


def _validated_gains(joints_cfg: Mapping[str, JointCfg], joint_names: tuple[str, ...],
                     label: str) -> dict[str, JointCfg]:
    """The gains of every actuated joint, in MJCF order: the config must name exactly those joints, each with
    limits [lo, hi], lo < hi."""
    for name in joints_cfg:
        if name not in joint_names:
            raise ValueError(f"{label}: joints.{name}: not an actuated joint of the MJCF "
                             f"(actuated joints: {list(joint_names)})")
    gains = {}
    for name in joint_names:
        if name not in joints_cfg:
            raise ValueError(f"{label}: joints.{name}: missing gains for actuated MJCF joint '{name}'")
        entry = joints_cfg[name]
        if len(entry.limits) != 2 or not entry.limits[0] < entry.limits[1]:
            raise ValueError(f"{label}: joints.{name}.limits: expected [lo, hi] with lo < hi, got {entry.limits}")
        gains[name] = entry
    return gains


def _body_ids(bodies, key: str, structure: Skeleton, label: str) -> tuple[int, ...]:
    ids = []
    for body in bodies:
        if body not in structure.body_names:
            raise ValueError(f"{label}: {key}: '{body}' is not a body of the MJCF "
                             f"(bodies: {list(structure.body_names)})")
        ids.append(structure.body_names.index(body))
    return tuple(ids)


def _clip_joint_map(clip_joints: Mapping, layout: str, joint_names: tuple[str, ...],
                    joint_types: tuple[str, ...], label: str) -> dict[str, int]:
    layout_kinds = dict(CLIP_LAYOUTS[layout].joints)
    mapping = {}
    for clip_joint, joint in clip_joints.items():
        if clip_joint not in layout_kinds:
            raise ValueError(f"{label}: clip_joints.{clip_joint}: not a joint of clip layout '{layout}' "
                             f"(its joints: {list(layout_kinds)})")
        if joint not in joint_names:
            raise ValueError(f"{label}: clip_joints.{clip_joint}: maps to '{joint}', which is not an actuated "
                             f"joint of the MJCF (actuated joints: {list(joint_names)})")
        j = joint_names.index(joint)
        if joint_types[j] != layout_kinds[clip_joint]:
            raise ValueError(f"{label}: clip_joints.{clip_joint}: the clip's {layout_kinds[clip_joint]} joint "
                             f"maps to '{joint}', a {joint_types[j]} joint")
        if j in mapping.values():
            raise ValueError(f"{label}: clip_joints.{clip_joint}: '{joint}' is already driven by another clip joint")
        mapping[clip_joint] = j
    return mapping
