"""The multi-clip imitation reward (DeepMimic sec. 8): r_I = max over a skill's clips of each clip's reward.

Every clip is evaluated at the same normalised phase: the episode's own clip (the one RSI drew, the *lead*) keeps
the clock, and clip c is sampled at ``(cycles + phase) * duration_c``, where ``phase`` and ``cycles`` are the lead's
position in its cycle and its completed cycles (so a looping clip's root is carried forward as often as the lead's).
The walker's straight and turning clips all last 1.233 s, so for them the same phase is the same time.

The lead also supplies the observation's phase, its reference action and the residual action's base: the
observation is then exactly that of a one-clip run, and the max only widens what is rewarded (a heading task can
turn with whichever clip fits). Each step's reward terms are those of the winning clip; ``clip_share_<clip>`` is 1
on the steps that clip won (0 otherwise, NaN right after a reset), so its mean over an evaluation is that clip's
share of the wins.
"""

from __future__ import annotations

from collections.abc import Callable

import torch

from mimic.envs.rewards import ImitationReward
from mimic.motion.library import MotionLibrary
from mimic.motion.state import CharacterState

__all__ = ["same_phase_times", "max_over_clips", "clip_metric_names", "MultiClipReward"]


def same_phase_times(durations: torch.Tensor, loop: torch.Tensor, lead_clip: torch.Tensor,
                     lead_time: torch.Tensor) -> torch.Tensor:
    """[N, C] time of every clip (durations, loop flags [C]) at the normalised phase the lead clip ([N] ids) has at
    ``lead_time`` [N] s, with as many completed cycles as the lead (none past the end of a non-looping lead)."""
    t = lead_time.to(torch.float64)
    dur = durations.to(torch.float64)
    lead_dur = dur[lead_clip]
    cycles = torch.where(loop[lead_clip], torch.floor(t / lead_dur), torch.zeros_like(t))
    phase = ((t - cycles * lead_dur) / lead_dur).clamp(0.0, 1.0)
    return (cycles + phase)[:, None] * dur[None, :]


def max_over_clips(rewards: torch.Tensor, terms: dict[str, torch.Tensor]
                   ) -> tuple[torch.Tensor, dict[str, torch.Tensor], torch.Tensor]:
    """From every clip's total ``rewards`` [N, C] and term values ``terms`` (name -> [N, C]): the best total [N],
    the winning clip's terms (name -> [N]) and the winner's index [N] (the first of equal totals)."""
    reward, winner = rewards.max(dim=1)
    pick = winner[:, None]
    return reward, {name: value.gather(1, pick).squeeze(1) for name, value in terms.items()}, winner


def clip_metric_names(clip_names: tuple[str, ...]) -> tuple[str, ...]:
    """``clip_share_<clip>`` per clip, the clip's name without its folder (``walker/turn_left0`` -> turn_left0)."""
    names = tuple(f"clip_share_{name.rsplit('/', 1)[-1]}" for name in clip_names)
    if len(set(names)) != len(names):
        raise ValueError(f"skill clips {list(clip_names)} share a name; the clip shares need one name per clip")
    return names


class MultiClipReward:
    """The max-over-clips imitation reward of one env's motion library (see the module docstring)."""

    def __init__(self, library: MotionLibrary, imitation: ImitationReward, num_envs: int):
        self.library, self.imitation = library, imitation
        self.num_clips = library.num_clips
        self.metric_names = clip_metric_names(library.clip_names)
        self._clips = torch.arange(self.num_clips, device=library.device)
        # The winner of every env's last step; -1 until its first step after a reset.
        self.winner = torch.full((num_envs,), -1, dtype=torch.long, device=library.device)

    def __call__(self, sim: CharacterState, lead_clip: torch.Tensor, lead_time: torch.Tensor,
                 placed: Callable[[CharacterState, torch.Tensor], CharacterState] | None = None
                 ) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """(r_I [N], the winning clip's term rewards name -> [N]) of simulated states ``sim`` against every clip at
        the phase lead clip ``lead_clip`` [N] has at ``lead_time`` [N]; remembers the winners for the metrics.
        ``placed(ref, rows)``: where the library's reference rows stand for env ``rows`` (the env's root sync)."""
        n, c = sim.batch_size, self.num_clips
        times = same_phase_times(self.library.durations, self.library.loop, lead_clip, lead_time)
        ref = self.library.sample(self._clips.repeat(n), times.reshape(-1))
        rows = torch.arange(n, device=self._clips.device).repeat_interleave(c)
        if placed is not None:
            ref = placed(ref, rows)
        total, terms = self.imitation(sim.index(rows), ref)
        reward, best_terms, self.winner = max_over_clips(total.view(n, c),
                                                         {k: v.view(n, c) for k, v in terms.items()})
        return reward, best_terms

    def reset(self, env_ids: torch.Tensor) -> None:
        self.winner[env_ids] = -1

    def metrics(self) -> dict[str, torch.Tensor]:
        """``clip_share_<clip>`` -> [N]: 1 where that clip won the last step, 0 where another did, NaN before the
        first step of an episode."""
        started = self.winner >= 0
        nan = torch.full(self.winner.shape, float("nan"), device=self.winner.device)
        return {name: torch.where(started, (self.winner == c).float(), nan) for c, name in enumerate(self.metric_names)}
