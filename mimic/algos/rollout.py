"""On-policy [N, T] batches from a batched TorchRL env, continuing across batches, with episode counters.

The env is wrapped in TorchRL's ``StepCounter`` and ``RewardSum`` transforms, so every step carries the steps and
the undiscounted return of its episode so far (``step_count``, ``episode_reward``; both restart at a reset). Read
at a ``done`` step they are the length and return of the episode that ended there, also for episodes that started
in an earlier batch.

Between batches the pending step (the observation the next batch starts from, after the auto-reset of the envs
whose episode ended on the last step, and the two counters) is ``carrier``, a TensorDict this class owns, so a
checkpoint can hold it and a resume can put it back (``state_dict`` / ``load_state_dict``). Stepping is TorchRL's
public ``EnvBase.rollout`` (``auto_reset=False``, no break at done: envs reset one by one as their episodes end).
"""

from __future__ import annotations

import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.envs import Compose, EnvBase, RewardSum, StepCounter, TransformedEnv
from torchrl.envs.utils import ExplorationType, set_exploration_type

STEP_COUNT_KEY = "step_count"
EPISODE_RETURN_KEY = "episode_reward"  # RewardSum's default name


class Rollouts:
    """Collects batches of ``steps`` steps per env of ``env`` with ``policy`` (sampled actions, no gradients).

    The batch is [N, T] with the time dimension named ``"time"``; ``("next", ...)`` of a done step holds the
    terminal observation, the root of the following step the reset one (TorchRL's auto-reset layout).
    """

    def __init__(self, env: EnvBase, policy, steps: int):
        self.env = TransformedEnv(env, Compose(
            StepCounter(step_count_key=STEP_COUNT_KEY),
            RewardSum(in_keys=list(env.reward_keys), out_keys=[EPISODE_RETURN_KEY])))
        self.policy = policy
        self.steps = int(steps)
        with torch.no_grad():
            self.carrier: TensorDictBase = self.env.reset()

    @torch.no_grad()
    def collect(self) -> TensorDictBase:
        with set_exploration_type(ExplorationType.RANDOM):
            data = self.env.rollout(self.steps, self.policy, tensordict=self.carrier, auto_reset=False,
                                    break_when_any_done=False, return_contiguous=True)
            # The rollout's last step is not reset; resetting its done envs now (not at the start of the next
            # batch) keeps the env's RNG draws where TorchRL's collectors make them.
            self.carrier = self.env.maybe_reset(self.env.step_mdp(data[..., -1]))
        return data

    def state_dict(self) -> dict:
        return {"carrier": self.carrier.to_dict()}

    def load_state_dict(self, state: dict) -> None:
        """Continue from a saved pending step (the env's own state is the env's to restore)."""
        carrier = TensorDict(state["carrier"], batch_size=self.env.batch_size, device=self.env.device)
        missing = {STEP_COUNT_KEY, EPISODE_RETURN_KEY} - set(carrier.keys())
        if missing:
            raise KeyError(f"the saved rollout state lacks {', '.join(sorted(missing))}")
        self.carrier = carrier

    def close(self) -> None:
        if not self.env.is_closed:
            self.env.close()


def finished_episodes(data: TensorDictBase) -> dict[str, torch.Tensor]:
    """Sums over the episodes that ended in ``data`` (a batch of :class:`Rollouts`): their number (``finished``),
    how many ended terminated rather than truncated (``terminated``), their total length and total return."""
    nxt = data["next"]
    done = nxt["done"]
    return {
        "finished": done.sum(),
        "terminated": nxt["terminated"].sum(),
        "length": torch.where(done, nxt[STEP_COUNT_KEY], 0).sum(),
        "return": torch.where(done, nxt[EPISODE_RETURN_KEY], 0.0).sum(),
    }
