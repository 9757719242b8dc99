"""One character of an evaluation env played by a policy, an episode at a time, with the episode's live NR.

Each episode starts at the chosen clip's start (the evaluation's start) and takes the policy's deterministic
action (its Gaussian's mean) every step. The NR shown while it plays is the evaluation's
(``mimic.algos.evaluate.normalized_return``): the return so far over the most a full evaluation episode can
score, so it climbs towards the episode's final NR and equals ``evaluate``'s NR when the episode ends. An episode
that ends (a fall, the evaluation horizon, a non-looping clip's end) is kept as the last episode and the clip
starts again.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from tensordict import TensorDict
from torchrl.envs.utils import ExplorationType, set_exploration_type

from mimic.algos.evaluate import normalized_return


@dataclass(frozen=True)
class EpisodeResult:
    clip: str
    nr: float  # the evaluation's NR of the episode
    steps: int  # its length in policy steps
    fell: bool  # it ended terminated (a fall, or the physics failed) rather than at the horizon


class Playback:
    """Steps env 0 of a one-env evaluation env (``make_env(..., num_envs=1, eval_mode=True)``) with ``actor``."""

    def __init__(self, env, actor, clip: int = 0):
        if int(env.batch_size.numel()) != 1:
            raise ValueError(f"a playback steps one character; the env has {int(env.batch_size.numel())}")
        self.env, self.actor = env, actor
        self.clip_names = tuple(env.library.clip_names)
        self.horizon = int(env.eval_horizon_steps)
        self.policy_hz = float(env.settings.policy_hz)
        self.last_episode: EpisodeResult | None = None
        self.episodes = 0  # episodes finished since the start
        self.clip = self._clip_index(clip)
        self.restart()

    def _clip_index(self, clip: int) -> int:
        if not 0 <= int(clip) < len(self.clip_names):
            raise ValueError(f"clip {clip}: the run has {len(self.clip_names)} clips ({', '.join(self.clip_names)})")
        return int(clip)

    def restart(self, clip: int | None = None) -> None:
        """A new episode from the start of ``clip`` (an index into ``clip_names``; None: the current clip)."""
        if clip is not None:
            self.clip = self._clip_index(clip)
        env = self.env
        start = TensorDict(clip_id=torch.full((1,), self.clip, dtype=torch.long, device=env.device),
                           batch_size=env.batch_size, device=env.device)
        with torch.no_grad():
            self._td = env.reset(start)
        self.steps, self.total_reward = 0, 0.0

    @property
    def nr(self) -> float:
        """The evaluation's NR of the episode so far."""
        return float(normalized_return(self.total_reward, self.horizon, self.env.max_step_reward))

    @property
    def seconds(self) -> float:
        return self.steps / self.policy_hz

    def step(self) -> EpisodeResult | None:
        """One policy step; the episode's result if it ended (and the clip has started again), else None."""
        with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
            step = self.env.step(self.actor(self._td))["next"]
        self.total_reward += float(step["reward"])
        self.steps += 1
        if not bool(step["done"]):
            self._td = step
            return None
        self.last_episode = EpisodeResult(self.clip_names[self.clip], self.nr, self.steps, bool(step["terminated"]))
        self.episodes += 1
        self.restart()
        return self.last_episode

    def joint_q(self) -> tuple[np.ndarray, np.ndarray]:
        """(simulated, reference) joint coordinates of the character now ([num_coords] each, xyzw quaternions)."""
        simulated = self.env.sim.get_state().joint_q[0]
        reference = self.env.reference_state().joint_q[0]
        return simulated.detach().cpu().double().numpy(), reference.detach().cpu().double().numpy()
