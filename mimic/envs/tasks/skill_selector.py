"""Skill selector (DeepMimic sec. 8): one policy for several skills, told which one to perform by its goal.

The skill's clips are the skills (``conf/skill/<name>.yaml`` lists them under ``clips``); the goal observation is
the one-hot of the requested one (goal_dim = number of clips). The env follows the request: each env's clip is the
requested one, so the imitation reward, the observation's phase and reference action and the residual action all
come from the requested clip. The request changes

* at reset: it is the clip the reset drew (RSI draws from any clip), so clip and request agree at first;
* at random times (``switch_interval_min_s`` .. ``switch_interval_max_s``, uniform, per env): to another skill drawn
  uniformly from the others, so a switch is always a change; null intervals leave it to the user;
* when the user calls :meth:`SkillSelectorTask.request`.

Where the new clip starts (``switch_phase``): ``start`` (the default) at phase 0. The skills are not all cycles of
one gait (a kick or a jump has a beginning, a middle and an end): at the old clip's phase a switch from mid-stride
would ask for mid-kick, a pose reachable only by teleporting; every clip starts near a standing pose, so phase 0
asks for a reachable one, and the way there is the transition the policy learns. ``match`` keeps the normalised
phase, for skills that are all phase-aligned cycles (walk and run both start on the same foot).
A non-looping clip that ends restarts at phase 0 instead of ending the episode: the request, not the clip, decides
what comes next.

The reference of the new clip starts at that clip's own origin and heading, not the character's, so the reward
must not compare world positions: every position term in the heading frame, and no root rotation (the config
composes that, ``conf/task/skill_selector.yaml``; :func:`world_frame_reward_keys` names what breaks it). The
selector adds no task reward (w_G = 0): the reward is the imitation of the requested clip.
"""

from __future__ import annotations

import torch

from mimic.config import EnvCfg, RewardCfg, SkillSelectorTaskCfg
from mimic.envs.tasks.base import restore_tensors, saved_tensors
from mimic.errors import ConfigError
from mimic.motion.state import CharacterState

__all__ = ["SkillSelectorTask", "skill_one_hot", "switched_clip_times", "world_frame_reward_keys",
           "require_root_relative_reward"]

SWITCH_PHASES = ("start", "match")  # where a switch starts the new clip (the module docstring says why)


def skill_one_hot(requested: torch.Tensor, num_skills: int) -> torch.Tensor:
    """[N, K] float one-hot of the requested skill indices [N]."""
    return torch.nn.functional.one_hot(requested, num_skills).float()


def switched_clip_times(switch_phase: str, old_phase: torch.Tensor, new_durations: torch.Tensor) -> torch.Tensor:
    """[k] time in the new clip at which a switch starts it: 0 (``start``) or the old clip's normalised phase of the
    new clip's duration (``match``)."""
    if switch_phase == "start":
        return torch.zeros_like(new_durations, dtype=torch.float64)
    if switch_phase == "match":
        return old_phase.to(torch.float64) * new_durations.to(torch.float64)
    raise ValueError(f"task.switch_phase must be 'start' or 'match', got {switch_phase!r}")


def world_frame_reward_keys(reward: RewardCfg) -> list[str]:
    """The keys of a reward config that compare world positions or orientations (they break on a switch, whose new
    reference starts at the clip's own origin): world-frame end-effector / COM terms, the root term, the root's
    rotation in the pose and velocity terms."""
    keys = [f"reward.terms.{name}.frame=world" for name, term in reward.terms.items()
            if term.weight > 0 and term.frame == "world"]
    if "root" in reward.terms and reward.terms["root"].weight > 0:
        keys.append("reward.terms.root (world root position)")
    if reward.include_root_rotation:
        keys.append("reward.include_root_rotation=true")
    return keys


def require_root_relative_reward(reward: RewardCfg, task_name: str) -> None:
    """A ConfigError naming the keys of ``reward`` that compare world poses, which a clip switch breaks."""
    keys = world_frame_reward_keys(reward)
    if keys:
        raise ConfigError(f"task={task_name} switches clips, whose references start at their own origin, so the "
                          f"reward may not compare world positions or orientations: {', '.join(keys)} (the paper's "
                          "reward with reward.terms.end_effector.frame=heading reward.terms.com.frame=heading fits)")


class SkillSelectorTask:
    """Per-env requested skill and switch timer, on the env's device (see the module docstring). Implements the
    Task protocol and ``ClipSelector`` (mimic.envs.tasks.base): the env's clip follows :attr:`requested`."""

    metric_names: tuple[str, ...] = ()

    def __init__(self, num_envs: int, device: str | torch.device, policy_hz: float, skill_names: tuple[str, ...], *,
                 switch_interval_min_s: float | None, switch_interval_max_s: float | None, switch_phase: str):
        if len(skill_names) < 2:
            raise ConfigError(f"task=skill_selector needs a skill of at least two clips (skill.clips), got "
                              f"{list(skill_names)}")
        if (switch_interval_min_s is None) != (switch_interval_max_s is None):
            raise ConfigError("task: switch_interval_min_s and switch_interval_max_s are both null (only the user "
                              f"switches) or both set, got {switch_interval_min_s}, {switch_interval_max_s}")
        if switch_interval_min_s is not None and switch_interval_min_s > switch_interval_max_s:
            raise ConfigError("task: need switch_interval_min_s <= switch_interval_max_s, got "
                              f"{switch_interval_min_s}, {switch_interval_max_s}")
        if switch_phase not in SWITCH_PHASES:
            raise ConfigError(f"task.switch_phase must be one of {list(SWITCH_PHASES)}, got {switch_phase!r}")
        self.num_envs, self.device = num_envs, torch.device(device)
        self.skill_names = tuple(skill_names)
        self.goal_dim = len(self.skill_names)
        self.switch_phase = switch_phase
        self.switches = switch_interval_min_s is not None
        if self.switches:
            self.interval_min_steps = max(1, int(round(switch_interval_min_s * policy_hz)))
            self.interval_max_steps = max(self.interval_min_steps, int(round(switch_interval_max_s * policy_hz)))
        self.requested = torch.zeros(num_envs, dtype=torch.long, device=self.device)
        self.steps_to_switch = torch.zeros(num_envs, dtype=torch.long, device=self.device)

    @classmethod
    def from_config(cls, cfg: SkillSelectorTaskCfg, character, env_cfg: EnvCfg, library=None,
                    terrain=None) -> SkillSelectorTask:
        """From ``conf/task/skill_selector.yaml``; the skills are the motion library's clips, in the skill's order
        (on flat ground: a terrain is refused)."""
        if terrain is not None:
            raise ValueError("task skill_selector runs on flat ground (terrain=flat)")
        if library is None:
            raise ValueError("task skill_selector: the skills are the library's clips, so it needs the motion library")
        names = tuple(name.rsplit("/", 1)[-1] for name in library.clip_names)
        return cls(env_cfg.num_envs, env_cfg.device, env_cfg.policy_hz, names,
                   switch_interval_min_s=cfg.switch_interval_min_s, switch_interval_max_s=cfg.switch_interval_max_s,
                   switch_phase=cfg.switch_phase)

    def skill_index(self, name: str) -> int:
        if name not in self.skill_names:
            raise ConfigError(f"no skill '{name}' in this selector (skills: {list(self.skill_names)})")
        return self.skill_names.index(name)

    # ------------------------------------------------------------------ the user's and the env's switch
    def request(self, env_ids: torch.Tensor, skills: torch.Tensor | int) -> None:
        """Request skill(s) ``skills`` (indices, [k] or one int) for envs ``env_ids``; the env follows at the end of
        its next step (a reset's request is the clip the reset drew). The random switches go on as timed: a user
        who wants the only say sets null intervals."""
        self.requested[env_ids] = torch.as_tensor(skills, dtype=torch.long, device=self.device)

    def switch_times(self, old_phase: torch.Tensor, new_durations: torch.Tensor) -> torch.Tensor:
        """[N] time in the new clip at which a switch starts it (:func:`switched_clip_times` of ``switch_phase``)."""
        return switched_clip_times(self.switch_phase, old_phase, new_durations)

    def _hold_steps(self, k: int, rng: torch.Generator) -> torch.Tensor:
        return torch.randint(self.interval_min_steps, self.interval_max_steps + 1, (k,), generator=rng,
                             device=self.device)

    # ------------------------------------------------------------------ Task protocol
    def reset(self, env_ids: torch.Tensor, ref: CharacterState, rng: torch.Generator) -> None:
        """The timer of the new episodes (their request is set by the env, :meth:`request`, to the drawn clip)."""
        if self.switches and env_ids.numel():
            self.steps_to_switch[env_ids] = self._hold_steps(env_ids.numel(), rng)

    def observe(self, state: CharacterState) -> torch.Tensor:
        return skill_one_hot(self.requested, self.goal_dim)

    def reward(self, state: CharacterState) -> torch.Tensor:
        """No task reward: the reward is the imitation of the requested clip."""
        return torch.zeros(state.batch_size, device=state.root_pos.device)

    def step(self, state: CharacterState, rng: torch.Generator) -> None:
        """Switch the envs whose hold time is over to another skill, drawn uniformly from the others (every env
        draws, so the number of switches never reaches the host)."""
        if not self.switches:
            return
        n = self.num_envs
        self.steps_to_switch -= 1
        due = self.steps_to_switch <= 0
        offset = torch.randint(1, self.goal_dim, (n,), generator=rng, device=self.device)
        other = (self.requested + offset) % self.goal_dim
        self.requested = torch.where(due, other, self.requested)
        self.steps_to_switch = torch.where(due, self._hold_steps(n, rng), self.steps_to_switch)

    _RESUME_KEYS = ("requested", "steps_to_switch")

    def get_resume_state(self) -> dict[str, torch.Tensor]:
        return saved_tensors(self, self._RESUME_KEYS)

    def set_resume_state(self, state: dict[str, torch.Tensor]) -> None:
        restore_tensors(self, self._RESUME_KEYS, state, "skill selector")

    def metrics(self, state: CharacterState) -> dict[str, torch.Tensor]:
        return {}
