"""A simulated character: its MJCF asset plus its config (PD gains, torque limits, joint limits that scale
actions, end effectors, bodies whose ground contact ends an episode, the clip-joint map and its skills).

The MJCF is the single source of the structure (bodies, parents, joint types, hinge axes, masses, COMs); it is
parsed with ``mujoco``, whose body and joint order (depth-first, XML order) is also the order Newton's
``add_mjcf`` produces. Everything else comes from ``conf/character/<name>.yaml``.

The joint layout (coordinates, DoFs, which joints are actuated, sizes) is the skeleton's
(:class:`mimic.motion.joint_layout.JointLayout`, ``character.layout``); ``kp``, ``kd``, ``torque_limit`` and
``armature`` cover the actuated DoFs only, i.e. ``joint_qd[..., 6:]``. Clip files are found by
:mod:`mimic.motion.clip_files`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
from omegaconf import OmegaConf

from mimic import CONF_DIR, PROJECT_ROOT
from mimic.config import CharacterCfg, JointCfg, typed_section
from mimic.errors import ConfigError
from mimic.motion.clip import CLIP_LAYOUTS
from mimic.motion.clip_files import find_clip
from mimic.motion.joint_layout import JointLayout
from mimic.motion.skeleton import Skeleton

CHARACTER_CONF_DIR = CONF_DIR / "character"



def parse_mjcf(path: Path) -> Skeleton:
    """The kinematic tree of an MJCF (MuJoCo's own compiler resolves defaults and includes); bad trees raise
    ``SkeletonError`` (a ValueError) naming the body or joint."""
    return Skeleton.from_mjcf(path)


@dataclass(frozen=True)
class Character:
    """A character's structure (from its MJCF: the skeleton, its joint layout, masses) and control config (from
    its YAML)."""

    name: str
    mjcf_path: Path
    clip_layout: str
    structure: Skeleton  # bodies, parents, joint types and offsets, hinge axes, masses, COMs: all from the MJCF
    joint_names: tuple[str, ...]  # actuated joints, MJCF order (the skeleton layout's)
    joint_types: tuple[str, ...]  # 'ball' | 'hinge'
    joint_axes: torch.Tensor  # [J, 3] hinge axis in its body frame; zeros for balls
    joint_limits: torch.Tensor  # [J, 2] (lo, hi) rad: DeepMimic limits that scale the actions
    kp: torch.Tensor  # [num_dofs - 6] per actuated DoF
    kd: torch.Tensor  # [num_dofs - 6]
    torque_limit: torch.Tensor  # [num_dofs - 6] N m, per component
    armature: torch.Tensor  # [num_dofs - 6] kg m^2 added to each actuated DoF's inertia (stabilises light links)
    end_effector_ids: tuple[int, ...]  # body indices
    fall_contact_body_ids: tuple[int, ...]  # body indices; a skill's own list overrides it (envs/factory.py)
    clip_joint_map: dict[str, int]  # clip joint name -> index into joint_names
    skills: dict[str, str]  # skill -> clip name or path, as configured
    reward_joint_weights: dict[str, float]  # 'root' and each joint -> its pose / velocity weight, summing to 1

    # ----- structure, forwarded from the skeleton
    @property
    def layout(self) -> JointLayout:
        """Where each actuated joint lives in joint_q / joint_qd, its body, the sizes: the skeleton's."""
        return self.structure.layout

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
    def num_coords(self) -> int:
        return self.layout.num_coords

    @property
    def num_dofs(self) -> int:
        return self.layout.num_dofs

    @property
    def action_dim(self) -> int:
        return self.layout.num_actuated_coords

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
        return find_clip(self.skill_clip(skill), self.clip_layout)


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
        cfg.pop("defaults", None)  # which options of other groups it picks: Hydra's business, not the character's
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

    joints = structure.layout
    unnamed = [structure.body_names[b] for b, n in zip(joints.body_ids, joints.names) if n is None]
    if unnamed:
        raise ValueError(f"{label}: mjcf: the joints of bodies {unnamed} have no name; the YAML refers to joints by "
                         "name")
    joint_names, joint_types = joints.names, joints.types
    gains = _validated_gains(cfg.joints, joint_names, label)

    kp, kd, torque_limit, armature = [], [], [], []
    for name, n in zip(joint_names, joints.dofs_per_joint):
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
        joint_axes=structure.hinge_axis[list(joints.body_ids)].clone(),
        joint_limits=torch.tensor([gains[n].limits for n in joint_names], dtype=torch.float32),
        kp=torch.tensor(kp, dtype=torch.float32),
        kd=torch.tensor(kd, dtype=torch.float32),
        torque_limit=torch.tensor(torque_limit, dtype=torch.float32),
        armature=torch.tensor(armature, dtype=torch.float32),
        end_effector_ids=_body_ids(cfg.end_effectors, "end_effectors", structure, label),
        fall_contact_body_ids=_body_ids(cfg.fall_contact_bodies, "fall_contact_bodies", structure, label),
        clip_joint_map=_clip_joint_map(cfg.clip_joints, layout, joint_names, joint_types, label),
        skills=dict(cfg.skills),
        reward_joint_weights=_reward_joint_weights(cfg.reward_joint_weights, joint_names, label),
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


# The yaml's reward weights are used as written (the humanoid's: the release's DiffWeights divided by their sum,
# to 6 digits), so they must already sum to 1, up to that rounding.
_WEIGHT_SUM_TOLERANCE = 1e-4


def _reward_joint_weights(weights: Mapping[str, float] | None, joint_names: tuple[str, ...],
                          label: str) -> dict[str, float]:
    """'root' then every actuated joint (MJCF order) -> its weight: the yaml's, which must name exactly those and
    sum to 1, or, without any, 1 / (joints + 1) each. DeepMimic's release gave every character its own weights, so
    the uniform ones are ours, for characters it never had."""
    names = ("root", *joint_names)
    if weights is None:
        return {name: 1.0 / len(names) for name in names}
    key = f"{label}: reward_joint_weights"
    unknown = sorted(set(weights) - set(names))
    missing = [name for name in names if name not in weights]
    if unknown or missing:
        raise ConfigError(f"{key}: must name 'root' and every actuated joint: unknown {unknown}, missing {missing} "
                          f"(actuated joints: {list(joint_names)})")
    negative = [name for name in names if weights[name] < 0]
    if negative:
        raise ConfigError(f"{key}: weights must be >= 0, got {({n: weights[n] for n in negative})}")
    total = sum(weights[name] for name in names)
    if abs(total - 1.0) > _WEIGHT_SUM_TOLERANCE:
        raise ConfigError(f"{key}: weights must sum to 1 (divide each by their sum {total:g})")
    return {name: float(weights[name]) for name in names}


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
