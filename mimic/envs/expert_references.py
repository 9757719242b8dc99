"""One reference clock per expert of a composite policy (``mimic.algos.composite``), so that every expert sees the
observation it was trained on and acts as it learned to.

An expert trained alone observed ``[the paper's state with its own clip's phase | its clip's reference action one
policy step ahead (env.reference_action_obs)]`` and, under ``env.residual_action``, its action was an offset from
that reference action. A composite steps one character but asks every expert at every step (the values decide who
acts), so it keeps a clip time per expert and per env, and builds expert i's observation from the simulated state,
the phase of clip i at its time and, if that expert observed it, clip i's reference action at its time plus one
step; the acting expert's action gets its own reference action added if it was trained residual.

The clocks (times in the expert's clip, per env):

* a looping expert's clock always runs, whoever acts: a cycle has no start to wait at, and the phase of a walker
  that hands over for a moment and takes over again goes on where it was;
* a non-looping expert's clock waits at its clip's start while another expert acts, runs while it acts, and goes
  back to the start when it stops acting or its clip ends: a getup always begins at its beginning, and its value is
  asked from there ("could I get up from here?"); at its clip's end it has done its part (its training episodes
  ended there), so it is asked again from the start, and a walker takes over when its value is the higher.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import torch

from mimic.envs.actions import ActionMap
from mimic.envs.observations import mimic_observation
from mimic.motion.joint_layout import ROOT_COORDS
from mimic.motion.library import MotionLibrary
from mimic.motion.state import CharacterState

__all__ = ["ExpertView", "ExpertReferences", "advance_clocks"]

# A clip time this close to a non-looping clip's end counts as its end (as MimicEnv's truncation does).
_END_TOLERANCE = 1e-9


@dataclass(frozen=True)
class ExpertView:
    """What one expert observes and how its action reaches the character (from its run's env config)."""

    clip: int  # its clip's index in the references' motion library
    reference_action_obs: bool  # its observation ends with its clip's reference action
    residual_action: bool  # its action is an offset from that reference action


def advance_clocks(time: torch.Tensor, acting: torch.Tensor, loop: torch.Tensor, durations: torch.Tensor,
                   dt: float) -> torch.Tensor:
    """[N, E] clip times one policy step on (see the module docstring): looping clips and the acting expert's
    (``acting`` [N] expert index) advance by ``dt``; any other non-looping clock, and one that reaches its clip's
    end, is at its clip's start. ``loop``, ``durations``: [E] of the experts' clips."""
    experts = torch.arange(time.shape[1], device=time.device)
    runs = loop[None, :] | (acting[:, None] == experts[None, :])
    ahead = time + dt
    ended = ~loop[None, :] & (ahead >= durations[None, :].to(time.dtype) - _END_TOLERANCE)
    return torch.where(runs & ~ended, ahead, torch.zeros_like(time))


class ExpertReferences:
    """The clip clocks of E experts for N envs, and each expert's observation and env action."""

    def __init__(self, library: MotionLibrary, action_map: ActionMap, policy_dt: float,
                 experts: Sequence[ExpertView], num_envs: int):
        self.library, self.action_map, self.policy_dt = library, action_map, float(policy_dt)
        self.experts = tuple(experts)
        device = library.device
        self.clips = torch.tensor([e.clip for e in self.experts], dtype=torch.long, device=device)
        self.loop = library.loop[self.clips]
        self.durations = library.durations[self.clips]
        self.residual = torch.tensor([e.residual_action for e in self.experts], device=device)
        self.time = torch.zeros(num_envs, len(self.experts), dtype=torch.float64, device=device)

    @property
    def num_experts(self) -> int:
        return len(self.experts)

    def reset(self, env_ids: torch.Tensor) -> None:
        """Every clock of envs ``env_ids`` at its clip's start."""
        self.time[env_ids] = 0.0

    def advance(self, acting: torch.Tensor) -> None:
        """One policy step on, expert ``acting`` [N] having acted (:func:`advance_clocks`)."""
        self.time = advance_clocks(self.time, acting, self.loop, self.durations, self.policy_dt)

    def reference_actions(self) -> torch.Tensor:
        """[N, E, A] each expert's reference action: the action whose PD targets are its clip's pose one policy step
        after its clock."""
        n, e = self.time.shape
        ahead = self.library.sample(self.clips.repeat(n), (self.time + self.policy_dt).reshape(-1))
        return self.action_map.targets_to_action(ahead.joint_q[:, ROOT_COORDS:]).view(n, e, -1)

    def observations(self, state: CharacterState, reference_actions: torch.Tensor) -> list[torch.Tensor]:
        """Expert i's observation [N, D_i] of the simulated ``state``, as its own training env built it:
        the paper's state with clip i's phase, then (if it observed one) its reference action."""
        n, e = self.time.shape
        phases = self.library.phase(self.clips.repeat(n), self.time.reshape(-1)).view(n, e)
        out = []
        for i, expert in enumerate(self.experts):
            obs = mimic_observation(state, phases[:, i])
            if expert.reference_action_obs:
                obs = torch.cat([obs, reference_actions[:, i]], dim=-1)
            out.append(obs)
        return out

    def env_actions(self, actions: torch.Tensor, reference_actions: torch.Tensor) -> torch.Tensor:
        """[N, E, A] the actions of the experts ``actions`` [N, E, A] as PD-target actions in [-1, 1]: a residual
        expert's offset added to its reference action (as its training env did), then clamped."""
        full = torch.where(self.residual[None, :, None], actions + reference_actions, actions)
        return full.clamp(-1.0, 1.0)
