"""A small batched env with the interface of ``mimic.envs.mimic_env.MimicEnv`` and no physics, for exercising the
learner: the tests and ``scripts/bench_learning.py --toy`` train on it.

N point masses in R^A follow a target moving on a circle-like path (the "reference motion"). The action is a
velocity command; the reward exp(-k |x - target|^2) is in (0, 1], so ``max_step_reward = 1``. A mass that strays
further than ``fall_distance`` from its target "falls" (terminated, when ``et``); episodes are truncated at
``time_limit_steps``. ``rsi`` starts episodes at a random phase, otherwise at phase 0 (the clip start).
Observations are offset and scaled on purpose, so the observation normaliser has something to do.
"""

from __future__ import annotations

import math

import torch
from tensordict import TensorDict
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase


class ToyTrackingEnv(EnvBase):
    obs_offset = 3.0
    obs_scale = 4.0

    def __init__(
        self,
        num_envs: int = 16,
        action_dim: int = 3,
        device="cpu",
        rsi: bool = True,
        et: bool = True,
        time_limit_steps: int = 60,
        eval_horizon_steps: int = 40,
        fall_distance: float = 0.6,
        dt: float = 1.0 / 30.0,
        seed: int | None = None,
    ):
        super().__init__(device=device, batch_size=torch.Size([num_envs]))
        self.num_envs, self.action_dim = num_envs, action_dim
        self.rsi, self.et = rsi, et
        self.time_limit_steps, self.eval_horizon_steps = time_limit_steps, eval_horizon_steps
        self.fall_distance, self.dt = fall_distance, dt
        self.max_step_reward = 1.0
        self.speed = 2.0  # max |velocity| for |action| = 1
        self.omega = 2.0  # target angular frequency [rad/s]
        self.reward_scale = 4.0
        n, a = num_envs, action_dim
        self.obs_dim = 2 * a + 2
        self.observation_spec = Composite(
            observation=Unbounded((n, self.obs_dim), device=self.device),
            tracking_error=Unbounded((n, 1), device=self.device),
            shape=(n,),
            device=self.device,
        )
        self.action_spec = Bounded(-1.0, 1.0, (n, a), device=self.device)
        self.reward_spec = Unbounded((n, 1), device=self.device)
        self.done_spec = Composite(
            done=Categorical(2, (n, 1), dtype=torch.bool, device=self.device),
            terminated=Categorical(2, (n, 1), dtype=torch.bool, device=self.device),
            truncated=Categorical(2, (n, 1), dtype=torch.bool, device=self.device),
            shape=(n,),
            device=self.device,
        )
        self.rng = torch.Generator(device=self.device)
        self.rng.manual_seed(0 if seed is None else seed)
        self.pos = torch.zeros(n, a, device=self.device)
        self.phase0 = torch.zeros(n, device=self.device)
        self.steps = torch.zeros(n, dtype=torch.long, device=self.device)
        # per-dimension phase offsets make the target path 3-D
        self.dim_offsets = torch.arange(a, device=self.device, dtype=torch.float32) * (2 * math.pi / 3)

    def _target(self) -> torch.Tensor:
        t = self.phase0[:, None] + self.omega * self.dt * self.steps[:, None].float()
        return 0.5 * torch.sin(t + self.dim_offsets)

    def _obs(self) -> TensorDict:
        target = self._target()
        t = self.phase0 + self.omega * self.dt * self.steps.float()
        obs = torch.cat([self.pos, target, torch.sin(t)[:, None], torch.cos(t)[:, None]], -1)
        error = (self.pos - target).norm(dim=-1, keepdim=True)
        return obs * self.obs_scale + self.obs_offset, error

    def _reset(self, tensordict, **kwargs):
        if tensordict is not None and "_reset" in tensordict.keys():
            mask = tensordict["_reset"].reshape(self.num_envs)
        else:
            mask = torch.ones(self.num_envs, dtype=torch.bool, device=self.device)
        if self.rsi:
            phase = torch.rand(self.num_envs, generator=self.rng, device=self.device) * (2 * math.pi)
        else:
            phase = torch.zeros(self.num_envs, device=self.device)
        self.phase0 = torch.where(mask, phase, self.phase0)
        self.steps = torch.where(mask, torch.zeros_like(self.steps), self.steps)
        start = 0.5 * torch.sin(self.phase0[:, None] + self.dim_offsets)
        self.pos = torch.where(mask[:, None], start, self.pos)
        obs, error = self._obs()
        false = torch.zeros(self.num_envs, 1, dtype=torch.bool, device=self.device)
        return TensorDict(
            observation=obs, tracking_error=error, done=false, terminated=false.clone(), truncated=false.clone(),
            batch_size=self.batch_size, device=self.device,
        )

    def _step(self, tensordict):
        action = tensordict["action"].clamp(-1.0, 1.0)
        self.pos = self.pos + self.speed * self.dt * action
        self.steps = self.steps + 1
        obs, error = self._obs()
        reward = torch.exp(-self.reward_scale * error.square())
        terminated = (error > self.fall_distance) if self.et else torch.zeros_like(error, dtype=torch.bool)
        truncated = (self.steps >= self.time_limit_steps)[:, None] & ~terminated
        return TensorDict(
            observation=obs, tracking_error=error, reward=reward,
            done=terminated | truncated, terminated=terminated, truncated=truncated,
            batch_size=self.batch_size, device=self.device,
        )

    def _set_seed(self, seed):
        self.rng.manual_seed(int(seed) if seed is not None else 0)

    # Optional resume protocol used by the trainer: everything that evolves during collection.
    def get_resume_state(self) -> dict:
        return {"pos": self.pos.clone(), "phase0": self.phase0.clone(), "steps": self.steps.clone(),
                "rng": self.rng.get_state()}

    def set_resume_state(self, state: dict) -> None:
        self.pos = state["pos"].to(self.device).clone()
        self.phase0 = state["phase0"].to(self.device).clone()
        self.steps = state["steps"].to(self.device).clone()
        self.rng.set_state(state["rng"])


def make_toy_env(num_envs: int | None = None, eval_mode: bool = False, seed: int | None = None, **kwargs):
    """Factory with the signature the trainer expects (``make_env`` minus the config)."""
    num_envs = 16 if num_envs is None else num_envs
    if eval_mode:
        kwargs = {**kwargs, "rsi": False}
    return ToyTrackingEnv(num_envs=num_envs, seed=seed, **kwargs)
