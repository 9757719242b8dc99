"""The PPO training loop: collect [N, T] -> update the normaliser -> GAE -> PPO epochs -> log / eval / checkpoint.

Resume is exact on CPU with a fixed seed: a checkpoint holds the networks (with the normaliser), the optimizer,
the counters, the global RNG states, the per-env episode step counters, the collector's pending observation and,
when the env offers them (``get_resume_state()`` / ``set_resume_state(state)``), the env's internal state and RNG.
With all of these the iteration after a resume reproduces the one of an uninterrupted run bit for bit.
An env without that protocol is reset on resume (training continues, but not bit-identically).

Data-parallel (``torchrun``, see ``mimic.algos.distributed``): ``env.num_envs`` envs per rank, seeded
``seed + rank``; one iteration is ``world_size * num_envs * steps_per_env`` samples and ``samples`` counts all
ranks. Only rank 0 logs, evaluates and writes checkpoints, which hold rank 0's state. On resume (with any world
size) every rank loads the networks, optimizer and counters; rank 0 also restores its RNG, env and collector
state, while the other ranks start their envs from a reset with fresh RNG streams.
"""

from __future__ import annotations

import math
import os
import random
import signal
import threading
import time
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf
from tensordict import TensorDict
from torchrl.collectors import Collector
from torchrl.envs import EnvBase
from tqdm.auto import tqdm

from mimic.algos.checkpoint import (
    CheckpointError,
    capture_rng,
    list_checkpoints,
    resolve_resume,
    restore_rng,
    save_checkpoint,
)
from mimic.algos.distributed import SingleProcess, agreed_choice, update_normalizer
from mimic.algos.evaluate import evaluate
from mimic.algos.logger import RunLogger
from mimic.algos.networks import OBS_KEY, build_actor_critic, hidden_layers_in_bf16
from mimic.algos.ppo import PPOUpdater, compute_advantages, make_loss, make_optimizer
from mimic.config import HiddenPrecision

EnvFn = Callable[..., EnvBase]  # env_fn(num_envs=..., eval_mode=..., seed=...) -> EnvBase
# Config sections that define the learning problem; a resume that changes them gets a warning.
_PROBLEM_SECTIONS = ("env", "algo", "character", "skill", "task", "reward", "seed")
# Metrics that depend on wall-clock time (excluded from exact-reproducibility comparisons).
TIME_METRICS = ("wall_s", "samples_per_s", "time_collect_s", "time_update_s", "time_eval_s")
_STOP_REASONS = (None, "max_iterations", "max_samples", "max_wall_seconds", "interrupted")


def seed_everything(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed % 2**32)
    torch.manual_seed(seed)


def config_to_container(cfg) -> dict:
    if isinstance(cfg, DictConfig):
        return OmegaConf.to_container(cfg, resolve=True, enum_to_str=True)
    return dict(cfg)


def _flat_diff(a, b, prefix="") -> list[str]:
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for key in sorted(set(a) | set(b), key=str):
            out += _flat_diff(a.get(key), b.get(key), f"{prefix}{key}.")
        return out
    return [] if a == b else [f"{prefix[:-1]}: {a!r} -> {b!r}"]


class Trainer:
    """PPO on a batched TorchRL env.

    Args:
        cfg: the composed config (``mimic.config.Config`` schema).
        env_fn: ``env_fn(num_envs=..., eval_mode=..., seed=...)``; ``eval_mode=True`` gives the evaluation env
            (RSI off, starts at the clip start, horizon ``eval_horizon_steps``).
        run_dir: where logs and checkpoints go; default ``cfg.run_dir``, else the resumed run's directory.
        progress: show a tqdm bar (rank 0 only).
        ctx: the distributed context (``mimic.algos.distributed.init_distributed()``); default: one process.
    """

    def __init__(self, cfg, env_fn: EnvFn, run_dir: str | os.PathLike | None = None, progress: bool = True,
                 ctx: SingleProcess | None = None):
        self.cfg = cfg
        self.env_fn = env_fn
        self.ctx = ctx or SingleProcess()
        self.progress = progress and self.ctx.is_main
        resume_state = None
        resumed_dir = None
        self.resumed_from: Path | None = None
        if cfg.resume:
            ckpt_path, resumed_dir, resume_state = resolve_resume(cfg.resume, map_location="cpu")
            self.resumed_from = ckpt_path
        run_dir = run_dir or cfg.run_dir or resumed_dir
        if run_dir is None:
            raise ValueError("Trainer needs a run directory: pass run_dir, set cfg.run_dir, or resume a run")
        self.run_dir = Path(run_dir)
        if resume_state is None and list_checkpoints(self.run_dir):
            raise CheckpointError(
                f"{self.run_dir} already holds checkpoints; pass resume={self.run_dir} to continue that run "
                "or choose another run_dir"
            )
        if self.ctx.is_main:
            self.run_dir.mkdir(parents=True, exist_ok=True)

        rank_seed = int(cfg.seed) + self.ctx.rank
        seed_everything(rank_seed)
        # Decaying states reach denormal floats, which made CPU physics steps ~5x slower (notes/torchrl.md).
        torch.set_flush_denormal(True)
        self.env = env_fn(num_envs=cfg.env.num_envs, eval_mode=False, seed=rank_seed)
        self.device = self.env.device
        self.num_envs = int(self.env.batch_size.numel())
        self.steps_per_env = int(cfg.train.steps_per_env)
        obs_dim = self.env.observation_spec[OBS_KEY].shape[-1]
        action_dim = self.env.action_spec.shape[-1]
        # `auto` becomes what this machine resolves it to, so that the checkpoint's config makes replay and
        # evaluation elsewhere compute the policy in the precision it was trained in.
        cfg.algo.hidden_precision = (HiddenPrecision.bfloat16 if hidden_layers_in_bf16(
            cfg.algo.get("hidden_precision", HiddenPrecision.float32), self.device) else HiddenPrecision.float32)
        self.actor, self.critic, self.normalizer = build_actor_critic(
            obs_dim, action_dim, cfg.algo, action_spec=self.env.action_spec, device=self.device
        )
        self.loss = make_loss(self.actor, self.critic, cfg.algo)
        self.optimizer = make_optimizer(self.actor, self.critic, cfg.algo)
        self.updater = PPOUpdater(self.actor, self.critic, self.loss, self.optimizer, cfg.algo, ctx=self.ctx)
        self.collector = Collector(
            self.env,
            self.actor,
            frames_per_batch=self.num_envs * self.steps_per_env,
            total_frames=-1,
            track_traj_ids=False,
            auto_register_policy_transforms=False,
        )
        self._batches = iter(self.collector)
        self.eval_env: EnvBase | None = None

        self.iteration = 0
        self.samples = 0
        self.wall_time = 0.0  # training seconds of the run, across resumes
        self.episode_steps = torch.zeros(self.num_envs, dtype=torch.long, device=self.device)
        self._stop_requested = False
        self._saved_iteration = -1
        if resume_state is not None:
            self._load(resume_state)
            self._saved_iteration = self.iteration
        # Ranks seeded differently built different initial weights: all start from rank 0's.
        self.ctx.broadcast_(list(self.actor.state_dict().values()) + list(self.critic.state_dict().values()))
        self.logger: RunLogger | None = None
        if self.ctx.is_main:
            self.logger = RunLogger(
                self.run_dir,
                resume_iteration=self.iteration if resume_state is not None else None,
                resume_samples=self.samples if resume_state is not None else None,
            )
            with open(self.run_dir / "config.yaml", "w") as f:
                f.write(OmegaConf.to_yaml(OmegaConf.create(config_to_container(cfg))))

    # ----------------------------------------------------------------------------------------------- state
    def state_dict(self) -> dict:
        get_state = getattr(self.env, "get_resume_state", None)
        env_state = get_state() if callable(get_state) else None
        return {
            "iteration": self.iteration,
            "samples": self.samples,
            "wall_time": self.wall_time,
            "actor": self.actor.state_dict(),
            "critic": self.critic.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "rng": capture_rng(),
            "config": config_to_container(self.cfg),
            "episode_steps": self.episode_steps.clone(),
            "collector_carrier": self.collector._carrier.to_dict(),
            "env_state": env_state,
            "world_size": self.ctx.world_size,
        }

    def _load(self, state: dict) -> None:
        diff = [d for s in _PROBLEM_SECTIONS
                for d in _flat_diff({s: state["config"].get(s)}, {s: config_to_container(self.cfg).get(s)})]
        if diff and self.ctx.is_main:
            warnings.warn("resuming with a config that differs from the checkpoint's: " + "; ".join(diff),
                          RuntimeWarning, stacklevel=3)
        self.actor.load_state_dict(state["actor"])
        self.critic.load_state_dict(state["critic"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.iteration = int(state["iteration"])
        self.samples = int(state["samples"])
        self.wall_time = float(state["wall_time"])
        if not self.ctx.is_main:
            # The checkpoint holds rank 0's env, collector and RNG state: this rank keeps the env it reset, with
            # streams of its own (seeded by rank and iteration, so they differ from those of the run's start).
            seed_everything((int(self.cfg.seed) + self.ctx.rank) * 1_000_003 + self.iteration)
            return
        if state.get("env_state") is not None and callable(getattr(self.env, "set_resume_state", None)):
            self.env.set_resume_state(state["env_state"])
            carrier = TensorDict(state["collector_carrier"], batch_size=self.env.batch_size).to(self.device)
            self.collector._carrier.update(carrier, inplace=True)
            self.episode_steps.copy_(state["episode_steps"].to(self.device))
        else:
            warnings.warn("the env has no resume state (get_resume_state/set_resume_state): episodes restart from "
                          "a reset, so this run continues but not bit-identically", RuntimeWarning, stacklevel=3)
        # Last, so that building the modules / collector above cannot shift the streams.
        restore_rng(state["rng"])

    def save(self) -> Path | None:
        """Write a checkpoint (rank 0; other ranks write nothing and return None)."""
        if not self.ctx.is_main:
            self._saved_iteration = self.iteration
            return None
        path = save_checkpoint(self.run_dir, self.state_dict(), keep=self.cfg.train.keep_checkpoints)
        self._saved_iteration = self.iteration
        return path

    # ------------------------------------------------------------------------------------------ iteration
    def _episode_stats(self, data) -> dict[str, float]:
        """Lengths of the episodes that ended in this batch, from the done flags (per-env counters carried
        across iterations) and the share of them that ended terminated rather than truncated."""
        done = data["next", "done"].reshape(self.num_envs, -1)
        terminated = data["next", "terminated"].reshape(self.num_envs, -1)
        steps = self.episode_steps
        length_sum = torch.zeros((), dtype=torch.long, device=self.device)
        for k in range(done.shape[1]):
            steps = steps + 1
            length_sum = length_sum + (steps * done[:, k]).sum()
            steps = torch.where(done[:, k], torch.zeros_like(steps), steps)
        self.episode_steps = steps
        if self.ctx.enabled:  # statistics of all ranks' episodes
            reward = data["next", "reward"]
            totals = self.ctx.all_reduce(torch.stack([
                reward.double().sum(), torch.tensor(float(reward.numel()), dtype=torch.float64, device=reward.device),
                done.sum().double(), length_sum.double(), terminated.sum().double()]))
            reward_sum, reward_count, finished, length_sum, terminated = totals.tolist()
            finished = int(finished)
            return {
                "reward_mean": reward_sum / reward_count,
                "episodes_finished": finished,
                "episode_length_mean": length_sum / finished if finished else math.nan,
                "terminated_fraction": terminated / finished if finished else math.nan,
            }
        finished = int(done.sum())
        return {
            "reward_mean": float(data["next", "reward"].mean()),
            "episodes_finished": finished,
            "episode_length_mean": float(length_sum) / finished if finished else math.nan,
            "terminated_fraction": float(terminated.sum()) / finished if finished else math.nan,
        }

    def warm_up_normalizer(self) -> int:
        """Fill the empty observation normaliser from one batch of the initial policy, without learning from it.

        Why: the policy's std is small (0.01 of the action range), so any change of the normaliser between
        collecting a batch and updating on it moves the policy mean by a sizeable fraction of a std, and the
        batch's actions become far off-policy. The first statistics (identity -> the data's) are the largest such
        change: with it in iteration 1 the first update had KL ~12 and clip fraction 0.88, and the reward halved.
        Returns the samples spent (counted in ``samples`` and the wall time)."""
        t0 = time.perf_counter()
        data = next(self._batches)
        self._episode_stats(data)  # keeps the per-env episode counters right
        update_normalizer(self.normalizer, data[OBS_KEY], self.ctx)
        frames = data.numel() * self.ctx.world_size
        self.samples += frames
        self.wall_time += time.perf_counter() - t0
        return frames

    def train_iteration(self) -> dict[str, float]:
        t0 = time.perf_counter()
        data = next(self._batches)
        t1 = time.perf_counter()
        episodes = self._episode_stats(data)
        # The update runs under the normaliser that collected the batch, so the batch is exactly on-policy (the
        # log-probabilities the collector stored are pi_old's); the batch's statistics enter only afterwards.
        compute_advantages(self.loss, data)
        losses = self.updater.update(data)
        update_normalizer(self.normalizer, data[OBS_KEY], self.ctx)
        t2 = time.perf_counter()
        frames = data.numel() * self.ctx.world_size
        self.iteration += 1
        self.samples += frames
        self.wall_time += t2 - t0
        return {
            "iteration": self.iteration,
            "samples": self.samples,
            "wall_s": self.wall_time,
            "samples_per_s": frames / (t2 - t0),
            **episodes,
            **losses,
            "time_collect_s": t1 - t0,
            "time_update_s": t2 - t1,
        }

    def evaluate(self) -> dict[str, float]:
        """Deterministic evaluation on the eval env; the global RNG streams are left untouched."""
        rng = capture_rng()
        if self.eval_env is None:
            self.eval_env = self.env_fn(num_envs=self.cfg.train.eval_episodes, eval_mode=True,
                                        seed=int(self.cfg.seed) + 1)
        # Same seed every time, so successive evaluations differ only by the policy.
        self.eval_env.set_seed(int(self.cfg.seed) + 1)
        result = evaluate(self.actor, self.eval_env)
        restore_rng(rng)
        return {f"eval_{k}": v for k, v in result.items()}

    # ------------------------------------------------------------------------------------------------ loop
    def _should_stop(self) -> str | None:
        """The stop reason, agreed by all ranks (a rank that stops alone would leave the others waiting)."""
        reason = self._local_stop_reason()
        return _STOP_REASONS[agreed_choice(_STOP_REASONS.index(reason), self.ctx)]

    def _local_stop_reason(self) -> str | None:
        t = self.cfg.train
        if self._stop_requested:
            return "interrupted"
        if t.max_iterations is not None and self.iteration >= t.max_iterations:
            return "max_iterations"
        if t.max_samples is not None and self.samples >= t.max_samples:
            return "max_samples"
        if t.max_wall_seconds is not None and self.wall_time >= t.max_wall_seconds:
            return "max_wall_seconds"
        return None

    def _on_sigint(self, signum, frame):
        if self._stop_requested:
            raise KeyboardInterrupt
        self._stop_requested = True
        if self.ctx.is_main:
            tqdm.write("Ctrl-C: finishing this iteration and saving a checkpoint (press again to abort without saving)")

    def run(self) -> dict:
        """Train until a stop condition (or Ctrl-C); returns the last iteration's metrics with ``stop_reason``."""
        t = self.cfg.train
        previous_handler = None
        if threading.current_thread() is threading.main_thread():
            previous_handler = signal.signal(signal.SIGINT, self._on_sigint)
        per_iteration = self.ctx.world_size * self.num_envs * self.steps_per_env
        total = t.max_samples or (t.max_iterations * per_iteration if t.max_iterations else None)
        bar = tqdm(total=total, initial=self.samples, unit="samples", unit_scale=True, disable=not self.progress,
                   dynamic_ncols=True)
        last: dict = {}
        last_nr = math.nan
        reason = self._should_stop()
        try:
            if reason is None and float(self.normalizer.count) == 0:
                self.warm_up_normalizer()
            while reason is None:
                metrics = self.train_iteration()
                if t.eval_every and self.iteration % t.eval_every == 0 and self.ctx.is_main:
                    t_eval = time.perf_counter()
                    metrics.update(self.evaluate())
                    metrics["time_eval_s"] = time.perf_counter() - t_eval
                    last_nr = metrics["eval_nr"]
                if self.logger is not None:
                    self.logger.log(metrics, step=self.samples)
                last = metrics
                bar.update(metrics["samples"] - bar.n)
                bar.set_postfix(it=self.iteration, sps=f"{metrics['samples_per_s']:.0f}",
                                reward=f"{metrics['reward_mean']:.3f}", NR=f"{last_nr:.3f}")
                if t.log_every and self.iteration % t.log_every == 0 and self.ctx.is_main:
                    tqdm.write(self._summary_line(metrics))
                if t.checkpoint_every and self.iteration % t.checkpoint_every == 0:
                    self.save()
                reason = self._should_stop()
            if self._saved_iteration != self.iteration:
                self.save()
            self.ctx.barrier()  # the run ends on every rank once rank 0's last checkpoint is on disk
        finally:
            bar.close()
            if self.logger is not None:
                self.logger.close()
            if previous_handler is not None:
                signal.signal(signal.SIGINT, previous_handler)
        if reason == "interrupted" and self.ctx.is_main:
            tqdm.write(f"stopped by Ctrl-C at iteration {self.iteration}; checkpoint in {self.run_dir}")
        return {**last, "stop_reason": reason, "iteration": self.iteration, "samples": self.samples}

    def _summary_line(self, m: dict) -> str:
        parts = [f"it {m['iteration']}", f"samples {m['samples']}", f"{m['samples_per_s']:.0f}/s",
                 f"reward {m['reward_mean']:.4f}", f"ep_len {m['episode_length_mean']:.1f}",
                 f"ET {m['terminated_fraction']:.2f}", f"kl {m['kl']:.4f}",
                 f"clip {m['clip_fraction']:.3f}", f"EV {m['explained_variance']:.3f}"]
        if "eval_nr" in m:
            parts.append(f"NR {m['eval_nr']:.3f}")
        return " | ".join(parts)

    def close(self) -> None:
        """Release the collector (it closes the training env) and the eval env."""
        self.collector.shutdown()
        if self.eval_env is not None and not self.eval_env.is_closed:
            self.eval_env.close()
