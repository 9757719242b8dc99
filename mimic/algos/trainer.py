"""The PPO training loop: collect [N, T] -> update the normaliser -> GAE -> PPO epochs -> log / eval / checkpoint.

Resume is exact on CPU with a fixed seed: a checkpoint holds the networks (with the normaliser), the optimizer,
the counters, the global RNG states, the rollout's pending step (``mimic.algos.rollout``: the observation and the
per-env episode counters) and, when the env offers them (``get_resume_state()`` / ``set_resume_state(state)``),
the env's internal state and RNG.
With all of these the iteration after a resume reproduces the one of an uninterrupted run bit for bit.
An env without that protocol is reset on resume (training continues, but not bit-identically).

Data-parallel (``torchrun``, see ``mimic.algos.distributed``): ``env.num_envs`` envs per rank, seeded
``seed + rank``; one iteration is ``world_size * num_envs * steps_per_env`` samples and ``samples`` counts all
ranks. Only rank 0 logs, evaluates and writes checkpoints, which hold rank 0's state. On resume (with any world
size) every rank loads the networks, optimizer and counters; rank 0 also restores its RNG, env and rollout
state, while the other ranks start their envs from a reset with fresh RNG streams.

Safety (``mimic.algos.run_start``, checked once: by the caller that passes ``checked=True``, else here): the
config's values are checked; a resumed run must have the run's own config (only the keys of
``mimic.config.RESUME_SAFE_KEYS`` may differ); budgets are totals over the whole run, and a run asked to train past
a budget it has already reached raises ``BudgetReached``. Checkpoints are written every ``checkpoint_every``
iterations and every ``checkpoint_every_s`` seconds (``mimic.algos.checkpoint_cadence``). Training stops with
``NonFiniteError`` (nothing saved from that iteration, the last good checkpoint kept) when a batch, a loss or the
parameters turn non-finite. Messages go to the ``mimic.train`` logger (printed with tqdm when no logging is
configured).

The caller's config is left as it was: the trainer works on a copy (``trainer.cfg``), in which it resolves
``algo.hidden_precision: auto`` to what this machine computes in.
"""

from __future__ import annotations

import copy
import logging
import math
import os
import random
import time
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf
from torchrl.envs import EnvBase

from mimic.algos import progress as text
from mimic.algos.checkpoint import (
    CheckpointError,
    capture_rng,
    list_checkpoints,
    restore_rng,
    save_checkpoint,
    set_aside_newer,
)
from mimic.algos.checkpoint_cadence import CheckpointCadence
from mimic.algos.distributed import SingleProcess, agreed_choice, mean_over_ranks, update_normalizer
from mimic.algos.encoders import heightmap_input
from mimic.algos.eval_schedule import EvaluationSchedule
from mimic.algos.evaluate import evaluate
from mimic.algos.finite_guard import check_batch, check_parameters
from mimic.algos.interrupt import StopOnCtrlC
from mimic.algos.logger import RunLogger
from mimic.algos.networks import OBS_KEY, build_actor_critic, hidden_layers_in_bf16
from mimic.algos.ppo import PPOUpdater, compute_advantages, make_loss, make_optimizer
from mimic.algos.rollout import EPISODE_RETURN_KEY, STEP_COUNT_KEY, Rollouts, finished_episodes
from mimic.algos.run_start import ResumePoint, check_run, refuse_reached_budget
from mimic.algos.step_info import reward_term_means
from mimic.config import HiddenPrecision, budget_reached
from mimic.errors import ConfigError, NonFiniteError

log = logging.getLogger("mimic.train")
EnvFn = Callable[..., EnvBase]  # env_fn(num_envs=..., eval_mode=..., seed=...) -> EnvBase
# Metrics that depend on wall-clock time (excluded from exact-reproducibility comparisons).
TIME_METRICS = ("wall_s", "samples_per_s", "time_collect_s", "time_update_s", "time_eval_s", "time_eval_worker_s")
_STOP_REASONS = (None, "max_iterations", "max_samples", "max_wall_seconds", "interrupted")


def annealed_time_limit(env_cfg, samples: int) -> float | None:
    """The training episodes' time limit [s] after ``samples`` samples under DeepMimic's released annealing:
    start + (time_limit_s - start) * min(1, samples / anneal_samples) ** power; None when ``time_limit_start_s`` is
    null (the limit is ``time_limit_s`` throughout)."""
    start = env_cfg.time_limit_start_s
    if start is None:
        return None
    progress = min(1.0, samples / float(env_cfg.time_limit_anneal_samples)) ** float(env_cfg.time_limit_anneal_power)
    return float(start) + (float(env_cfg.time_limit_s) - float(start)) * progress


def seed_everything(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed % 2**32)
    torch.manual_seed(seed)


def config_to_container(cfg) -> dict:
    if isinstance(cfg, DictConfig):
        return OmegaConf.to_container(cfg, resolve=True, enum_to_str=True)
    return dict(cfg)


class Trainer:
    """PPO on a batched TorchRL env.

    Args:
        cfg: the composed config (``mimic.config.Config`` schema).
        env_fn: ``env_fn(num_envs=..., eval_mode=..., seed=...)``; ``eval_mode=True`` gives the evaluation env
            (RSI off, starts at the clip start, horizon ``eval_horizon_steps``).
        run_dir: where logs and checkpoints go; default ``cfg.run_dir``, else the resumed run's directory.
        progress: show a tqdm bar (rank 0 only).
        ctx: the distributed context (``mimic.algos.distributed.init_distributed()``); default: one process.
        resume: the checkpoint ``cfg.resume`` names, when the caller has resolved it
            (``mimic.algos.run_start.resolve_resume_point``).
        checked: the caller has run the checks of ``mimic.algos.run_start`` (values, resume config, budget; the
            command line does, each before what it protects), so the trainer does not run them again.
    """

    def __init__(self, cfg, env_fn: EnvFn, run_dir: str | os.PathLike | None = None, progress: bool = True,
                 ctx: SingleProcess | None = None, resume: ResumePoint | None = None, checked: bool = False):
        if not checked:
            cfg, resume = check_run(cfg, resume)
        self._budget_checked = checked
        # A copy: the trainer writes resolved values into its config (and saves that one), not into the caller's.
        cfg = self.cfg = copy.deepcopy(cfg)
        self.env_fn = env_fn
        self.ctx = ctx or SingleProcess()
        self.progress = progress and self.ctx.is_main
        self.resumed_from: Path | None = None if resume is None else resume.checkpoint
        self.run_dir = self._open_run_dir(run_dir or cfg.run_dir or (resume and resume.run_dir), resume)

        rank_seed = int(cfg.seed) + self.ctx.rank
        seed_everything(rank_seed)
        # Decaying states reach denormal floats, which made CPU physics steps ~5x slower.
        torch.set_flush_denormal(True)
        t_build = time.perf_counter()
        self._say(f"building {cfg.env.num_envs} training envs of {text.problem_name(cfg)} on {cfg.env.device} ...")
        self.env = env_fn(num_envs=cfg.env.num_envs, eval_mode=False, seed=rank_seed)
        self._say(f"built the training envs in {time.perf_counter() - t_build:.1f} s")
        self.device = self.env.device
        self.steps_per_env = int(cfg.train.steps_per_env)
        self._build_learner()
        self.eval_env: EnvBase | None = None

        self.iteration = 0
        self.samples = 0
        self.wall_time = 0.0  # training seconds of the run, across resumes
        self._saved_iteration = -1
        self.last_checkpoint: Path | None = None  # newest checkpoint of this run written or resumed from
        self.last_save_seconds = math.nan  # how long the last checkpoint took to write (and verify)
        if resume is not None:
            self._load(resume.state)
            self._saved_iteration = self.iteration
            self.last_checkpoint = self.resumed_from
            self._say(f"resumed {self.resumed_from} (iteration {self.iteration}, {self.samples} samples, "
                      f"{self.wall_time:.1f} s of training so far)")
        # Ranks seeded differently built different initial weights: all start from rank 0's.
        self.ctx.broadcast_(list(self.actor.state_dict().values()) + list(self.critic.state_dict().values()))
        self.logger: RunLogger | None = None
        if self.ctx.is_main:
            self.logger = RunLogger(
                self.run_dir,
                resume_iteration=self.iteration if resume is not None else None,
                resume_samples=self.samples if resume is not None else None,
            )
            with open(self.run_dir / "config.yaml", "w") as f:
                f.write(OmegaConf.to_yaml(OmegaConf.create(config_to_container(cfg))))

    @property
    def num_envs(self) -> int:
        return int(self.env.batch_size.numel())

    def _open_run_dir(self, run_dir, resume: ResumePoint | None) -> Path:
        """The run's directory, made (rank 0); a new run may not start over another run's checkpoints, and a
        resume in the run's own directory sets aside the checkpoints newer than the one it continues from."""
        if not run_dir:
            raise ValueError("Trainer needs a run directory: pass run_dir, set cfg.run_dir, or resume a run")
        run_dir = Path(run_dir)
        if resume is None and list_checkpoints(run_dir):
            raise CheckpointError(f"{run_dir} already holds checkpoints; pass resume={run_dir} to continue that run "
                                  "or choose another run_dir")
        if not self.ctx.is_main:
            return run_dir
        run_dir.mkdir(parents=True, exist_ok=True)
        if resume is not None and resume.run_dir.resolve() == run_dir.resolve():
            for moved in set_aside_newer(run_dir, int(resume.state["iteration"]), resume.rejected):
                why = "it could not be used" if moved.suffix == ".rejected" else "the resume starts from an older one"
                self._say(f"set aside {moved.name} ({why}): the run continues from {resume.checkpoint.name}",
                          logging.WARNING)
        return run_dir

    def _build_learner(self) -> None:
        cfg = self.cfg
        obs_dim = self.env.observation_spec[OBS_KEY].shape[-1]
        action_dim = self.env.action_spec.shape[-1]
        # `auto` becomes what this machine resolves it to, so that the checkpoint's config makes replay and
        # evaluation elsewhere compute the policy in the precision it was trained in.
        cfg.algo.hidden_precision = (HiddenPrecision.bfloat16 if hidden_layers_in_bf16(
            cfg.algo.hidden_precision, self.device) else HiddenPrecision.float32)
        self.actor, self.critic, self.normalizer = build_actor_critic(
            obs_dim, action_dim, cfg.algo, action_spec=self.env.action_spec, device=self.device,
            heightmap=heightmap_input(self.env),
        )
        self.loss = make_loss(self.actor, self.critic, cfg.algo)
        self.optimizer = make_optimizer(self.actor, self.critic, cfg.algo)
        self.updater = PPOUpdater(self.actor, self.critic, self.loss, self.optimizer, cfg.algo, ctx=self.ctx)
        self.rollouts = Rollouts(self.env, self.actor, self.steps_per_env)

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
            "rollout": self.rollouts.state_dict(),
            "env_state": env_state,
            "world_size": self.ctx.world_size,
        }

    def _load(self, state: dict) -> None:
        self.actor.load_state_dict(state["actor"])
        self.critic.load_state_dict(state["critic"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.iteration = int(state["iteration"])
        self.samples = int(state["samples"])
        self.wall_time = float(state["wall_time"])
        if not self.ctx.is_main:
            # The checkpoint holds rank 0's env, rollout and RNG state: this rank keeps the env it reset, with
            # streams of its own (seeded by rank and iteration, so they differ from those of the run's start).
            seed_everything((int(self.cfg.seed) + self.ctx.rank) * 1_000_003 + self.iteration)
            return
        if state.get("env_state") is not None and callable(getattr(self.env, "set_resume_state", None)):
            self.env.set_resume_state(state["env_state"])
            self.rollouts.load_state_dict(state["rollout"] if "rollout" in state else _legacy_rollout_state(state))
        else:
            warnings.warn("the env has no resume state (get_resume_state/set_resume_state): episodes restart from "
                          "a reset, so this run continues but not bit-identically", RuntimeWarning, stacklevel=3)
        # Last, so that building the modules / rollouts above cannot shift the streams.
        restore_rng(state["rng"])

    def save(self) -> Path | None:
        """Write a checkpoint (rank 0; other ranks write nothing and return None)."""
        if not self.ctx.is_main:
            self._saved_iteration = self.iteration
            return None
        t0 = time.perf_counter()
        path = save_checkpoint(self.run_dir, self.state_dict(), keep=self.cfg.train.keep_checkpoints)
        self.last_save_seconds = time.perf_counter() - t0
        self._saved_iteration = self.iteration
        self.last_checkpoint = path
        log.debug("wrote %s in %.3f s", path.name, self.last_save_seconds)
        return path

    def _say(self, message: str, level: int = logging.INFO) -> None:
        """A message for the user, from rank 0 only."""
        if self.ctx.is_main:
            text.say(message, level)

    # ------------------------------------------------------------------------------------------ iteration
    def _check_batch(self, data) -> None:
        check_batch(data, (OBS_KEY, "action", self.loss.tensor_keys.sample_log_prob, ("next", "reward")))

    def _episode_stats(self, data) -> dict[str, float]:
        """Mean reward per step of the batch, and of the episodes that ended in it (counted by the rollout's
        transforms, so also those that started in an earlier batch): how many, their mean length and return, and
        the share of them that ended terminated rather than truncated."""
        episodes = finished_episodes(data)
        reward = data["next", "reward"]
        counts = [episodes[k].double() for k in ("finished", "length", "terminated", "return")]
        if self.ctx.enabled:  # statistics of all ranks' episodes
            count = torch.tensor(float(reward.numel()), dtype=torch.float64, device=reward.device)
            reward_sum, reward_count, *counts = self.ctx.all_reduce(
                torch.stack([reward.double().sum(), count, *counts])).tolist()
            reward_mean = reward_sum / reward_count
        else:  # one device-to-host copy
            reward_mean, *counts = torch.stack([reward.mean().double(), *counts]).tolist()
        finished, length_sum, terminated, return_sum = counts
        finished = int(finished)
        return {
            "reward_mean": reward_mean,
            "episodes_finished": finished,
            "episode_length_mean": length_sum / finished if finished else math.nan,
            "terminated_fraction": terminated / finished if finished else math.nan,
            "episode_return_mean": return_sum / finished if finished else math.nan,
        }

    def warm_up_normalizer(self) -> int:
        """Fill the empty observation normaliser from one batch of the initial policy, without learning from it.

        Why: the policy's std is small (0.01 of the action range), so any change of the normaliser between
        collecting a batch and updating on it moves the policy mean by a sizeable fraction of a std, and the
        batch's actions become far off-policy. The first statistics (identity -> the data's) are the largest such
        change: with it in iteration 1 the first update had KL ~12 and clip fraction 0.88, and the reward halved.
        Returns the samples spent (counted in ``samples`` and the wall time)."""
        t0 = time.perf_counter()
        self._anneal_time_limit()
        data = self.rollouts.collect()
        self._check_batch(data)
        update_normalizer(self.normalizer, data[OBS_KEY], self.ctx)
        frames = data.numel() * self.ctx.world_size
        self.samples += frames
        self.wall_time += time.perf_counter() - t0
        return frames

    def _anneal_time_limit(self) -> float | None:
        """Set the training env's time limit for the coming batch from the samples so far (``env.time_limit_*``);
        returns it, or None when it is not annealed."""
        limit = annealed_time_limit(self.cfg.env, self.samples)
        if limit is not None:
            if not callable(getattr(self.env, "set_time_limit", None)):
                raise ConfigError(f"env.time_limit_start_s={self.cfg.env.time_limit_start_s} anneals the time limit, "
                                  f"but {type(self.env).__name__} has no set_time_limit: set it to null")
            self.env.set_time_limit(limit)
        return limit

    def train_iteration(self) -> dict[str, float]:
        t0 = time.perf_counter()
        time_limit = self._anneal_time_limit()
        data = self.rollouts.collect()
        t1 = time.perf_counter()
        self._check_batch(data)
        episodes = self._episode_stats(data)
        # The update runs under the normaliser that collected the batch, so the batch is exactly on-policy (the
        # log-probabilities the rollout stored are pi_old's); the batch's statistics enter only afterwards.
        compute_advantages(self.loss, data)
        losses = self.updater.update(data)
        check_parameters({"actor": self.actor, "critic": self.critic})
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
            **mean_over_ranks(reward_term_means(data), self.ctx),  # reward_<term>: the env's reward terms
            **losses,
            "time_collect_s": t1 - t0,
            "time_update_s": t2 - t1,
            **({} if time_limit is None else {"time_limit_s": time_limit}),
        }

    def evaluate(self) -> dict[str, float]:
        """Deterministic evaluation on the eval env; the global RNG streams are left untouched."""
        rng = capture_rng()
        if self.eval_env is None:
            self._say(f"building {self.cfg.train.eval_episodes} evaluation envs ...")
            self.eval_env = self.env_fn(num_envs=self.cfg.train.eval_episodes, eval_mode=True,
                                        seed=int(self.cfg.seed) + 1)
        # Same seed every time, so successive evaluations differ only by the policy.
        self.eval_env.set_seed(int(self.cfg.seed) + 1)
        result = evaluate(self.actor, self.eval_env)
        restore_rng(rng)
        return {f"eval_{k}": v for k, v in result.items()}

    # ------------------------------------------------------------------------------------------------ loop
    def run(self) -> dict:
        """Train until a stop condition (or Ctrl-C); returns the last iteration's metrics with ``stop_reason``."""
        t = self.cfg.train
        per_iteration = self.ctx.world_size * self.num_envs * self.steps_per_env
        fills_normalizer = float(self.normalizer.count) == 0  # one batch first: warm_up_normalizer
        bar = text.ProgressBar(text.samples_total(t, per_iteration, fills_normalizer), self.samples, self.progress)
        evaluations = EvaluationSchedule(t, self.device, self.evaluate, self.env_fn, self.actor,
                                         int(self.cfg.seed) + 1, self.logger, self._say)
        last: dict = {}
        with self._stop_on_ctrl_c() as ctrl_c:
            try:
                if not self._budget_checked:
                    refuse_reached_budget(t, self.iteration, self.samples, self.wall_time)
                self._say(text.budget_line(t, self.resumed_from is not None, self.iteration, self.samples,
                                           self.wall_time))
                cadence = CheckpointCadence(t.checkpoint_every, t.get("checkpoint_every_s"))
                reason = self._stop_reason(ctrl_c)
                if reason is None and fills_normalizer:
                    self._say(f"collecting one batch ({per_iteration} samples) to fill the observation normaliser ...")
                    self._guarded(self.warm_up_normalizer)
                while reason is None:
                    metrics = self._guarded(self.train_iteration)
                    if self.ctx.is_main:
                        evaluations.after_iteration(metrics, self.iteration, self.samples)
                    if self.logger is not None:
                        self.logger.log(metrics, step=self.samples)
                    last = metrics
                    bar.show(metrics, evaluations.last_nr)
                    if t.log_every and self.iteration % t.log_every == 0:
                        self._say(text.iteration_line(metrics))
                    if cadence.due(self.iteration):
                        self._guarded(self.save, saving=True)
                        cadence.saved()
                    reason = self._stop_reason(ctrl_c)
                evaluations.finish(self.iteration, self.samples)
                if self._saved_iteration != self.iteration:
                    self._guarded(self.save, saving=True)
                self.ctx.barrier()  # the run ends on every rank once rank 0's last checkpoint is on disk
            finally:
                bar.close()
                if self.logger is not None:
                    self.logger.close()
                evaluations.close()
        if reason == "interrupted":
            self._say(f"stopped by Ctrl-C at iteration {self.iteration}; checkpoint in {self.run_dir}")
        nr = evaluations.last_nr
        return {**last, "stop_reason": reason, "iteration": self.iteration, "samples": self.samples,
                "wall_s": self.wall_time, "eval_nr": last.get("eval_nr") if math.isnan(nr) else nr,
                "checkpoint": None if self.last_checkpoint is None else str(self.last_checkpoint)}

    def _stop_reason(self, ctrl_c: StopOnCtrlC) -> str | None:
        """Ctrl-C or a reached budget, agreed by all ranks (a rank that stops alone would leave the others waiting)."""
        reason = "interrupted" if ctrl_c.requested else budget_reached(self.cfg.train, self.iteration, self.samples,
                                                                        self.wall_time)
        return _STOP_REASONS[agreed_choice(_STOP_REASONS.index(reason), self.ctx)]

    def _stop_on_ctrl_c(self) -> StopOnCtrlC:
        return StopOnCtrlC(
            on_request=lambda: self._say("Ctrl-C: finishing this iteration and saving a checkpoint (press again to "
                                         "abort without saving)"),
            abort_message=lambda: (f"second Ctrl-C: stopped at once, without saving iteration {self.iteration}; "
                                   f"{self._last_checkpoint_text()}"))

    def _last_checkpoint_text(self) -> str:
        return text.last_checkpoint_text(self.last_checkpoint, self._saved_iteration)

    def _guarded(self, step: Callable, saving: bool = False):
        """``step()``, with a non-finite batch / loss / parameter turned into an error that says what was kept."""
        try:
            return step()
        except NonFiniteError as exc:
            where = self.iteration if saving else self.iteration + 1
            raise NonFiniteError(f"training stopped at iteration {where}: {exc}. Nothing of this iteration was "
                                 f"saved; {self._last_checkpoint_text()}") from None

    def final_summary(self, result: dict) -> str:
        """What a run ends with: where it is, why it stopped, its last numbers and checkpoint."""
        return text.final_summary(self.run_dir, result, self.iteration, self.samples, self.wall_time,
                                  self.last_checkpoint)

    def close(self) -> None:
        """Close the training env (through the rollouts' wrapper of it) and the eval env."""
        self.rollouts.close()
        if self.eval_env is not None and not self.eval_env.is_closed:
            self.eval_env.close()


def _legacy_rollout_state(state: dict) -> dict:
    """The rollout state of a checkpoint written before ``mimic.algos.rollout``: the TorchRL collector's pending
    step and the trainer's per-env step counters. The returns of the episodes then in flight were not kept; they
    count from the resume on (``episode_return_mean`` is new with that module)."""
    carrier = dict(state["collector_carrier"])
    steps = state["episode_steps"].reshape(-1, 1)
    carrier[STEP_COUNT_KEY] = steps
    carrier[EPISODE_RETURN_KEY] = torch.zeros(steps.shape, dtype=torch.float32)
    return {"carrier": carrier}
