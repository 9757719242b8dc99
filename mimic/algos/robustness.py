"""DeepMimic's robustness test of a trained policy (sec. 10): pushes of rising force until the policy falls, and
balls thrown at it.

Every trial starts from its clip's start (the evaluation env: no RSI; trial ``k`` plays clip ``k`` mod the number of
clips) and plays the policy deterministically; trial ``k`` is perturbed at its own time (:func:`trial_start_steps`:
a uniform time of one cycle after ``timing.settle_s`` on a looping clip, a uniform phase in ``timing.phase_range``
on a non-looping one), the same for every force, direction and speed, so levels differ by the perturbation alone.
A trial *falls* when the env terminates (early termination: a fall body on the ground, or failed physics) before
``timing.watch_s`` after the perturbation (a push's window, a ball's flight); a non-looping clip that ends first
ends the watch, and the trial counts as survived. :func:`play_trials` runs one batch of trials under any
perturbation with ``start_step``, ``steps``, ``before_step`` and ``after_step`` (``mimic.envs.push_force.
PushSchedule``, ``mimic.envs.projectile.BallLauncher``).

:func:`push_search` raises the force level by level per direction (``force_step`` up to ``max_force``) and stops a
direction at its first level survived by fewer than ``survive_fraction`` of its trials. Each round batches
``trials`` rows for as many (direction, level) pairs as the env has room for, plus, in the first round, the
unpushed control (force 0), which tells a fall caused by the push from one the policy makes anyway.
:func:`projectile_trials` throws a ball at every trial of every speed from a seeded direction and counts the share
of the balls that hit whose trial survived.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from tensordict import TensorDict
from torchrl.envs.utils import ExplorationType, set_exploration_type

from mimic.config import ROBUSTNESS_TESTS, ProjectileBenchCfg, PushBenchCfg, RobustnessCfg, TrialTimingCfg
from mimic.envs.projectile import BallLauncher, flight_steps
from mimic.envs.push_force import PushSchedule, direction_vectors, window_steps
from mimic.errors import ConfigError

__all__ = ["Job", "TrialOutcome", "Recording", "PushVideo", "PushSearch", "ProjectileRow", "force_levels",
           "next_round", "largest_survived", "check_config", "trial_start_steps", "play_trials", "push_search",
           "projectile_trials"]

UNPUSHED = "unpushed"  # the control job's direction


@dataclass(frozen=True)
class Job:
    """``trials`` rows of one round: pushes of ``force`` N towards ``direction`` (:data:`UNPUSHED`: none)."""

    direction: str
    force: float


@dataclass
class TrialOutcome:
    """Per env row of one batch of trials."""

    fell: torch.Tensor  # [N] bool: terminated before the watch ended
    watched_steps: torch.Tensor  # [N] long: policy steps watched from the perturbation's start (itself included)


@dataclass
class Recording:
    """What a video needs of the recorded rows: joint coordinates of the simulated characters and their references,
    from the reset on."""

    sim_q: torch.Tensor  # [T + 1, rows, coords]
    ref_q: torch.Tensor  # [T + 1, rows, coords]


@dataclass
class PushVideo:
    """One survived push, for a video."""

    direction: str
    force: float  # N
    start_step: int  # the push's first policy step
    sim_q: torch.Tensor  # [T + 1, coords]
    ref_q: torch.Tensor  # [T + 1, coords]


@dataclass
class PushSearch:
    """The result of :func:`push_search`."""

    levels: dict[str, list[tuple[float, float]]]  # direction -> [(force N, survived fraction)], rising force
    unpushed: float  # survived fraction of the unpushed control
    largest: dict[str, float]  # direction -> largest force survived (0.0: none; see largest_survived)
    exhausted: dict[str, bool]  # direction -> max_force survived (the search ran out of levels)
    watched_s: float  # mean watch (s from the push's start) of the pushed trials that survived (NaN: none did)
    trials: int  # per level and direction
    window_steps: int  # policy steps of a push
    video: PushVideo | None  # the survived trial of the largest force of the video direction, if asked for


@dataclass
class ProjectileRow:
    """The balls of one speed."""

    speed: float  # m/s, horizontal
    thrown: int
    hits: int
    hits_survived: int
    misses_survived: int  # of the thrown - hits balls that missed


def force_levels(force_step: float, max_force: float) -> list[float]:
    """force_step, 2 force_step, ... up to max_force (included when it is a multiple)."""
    count = int(math.floor(max_force / force_step + 1e-9))
    return [force_step * (i + 1) for i in range(count)]


def next_round(pending: dict[str, list[float]], slots: int) -> list[Job]:
    """Up to ``slots`` jobs: directions in turn, each its lowest untested level, until the slots or the levels run
    out. ``pending`` (direction -> untested levels, rising) loses the levels taken."""
    jobs: list[Job] = []
    while len(jobs) < slots and any(pending.values()):
        for direction, levels in pending.items():
            if levels and len(jobs) < slots:
                jobs.append(Job(direction, levels.pop(0)))
    return jobs


def largest_survived(levels: list[tuple[float, float]], survive_fraction: float) -> float:
    """The largest force of ``levels`` ([(force, survived fraction)], rising) below which every level is survived
    by at least ``survive_fraction`` of its trials; 0.0 when the first already is not."""
    largest = 0.0
    for force, fraction in levels:
        if fraction < survive_fraction:
            break
        largest = force
    return largest


def _check_range(name: str, values, low: float, high: float) -> None:
    if len(values) != 2 or not low <= values[0] <= values[1] <= high:
        raise ConfigError(f"{name}={list(values)}: must be [low, high] with {low:g} <= low <= high <= {high:g}")


def check_config(cfg: RobustnessCfg, policy_hz: float, body_names) -> None:
    """ConfigError for settings no trial can follow, of a character with ``body_names`` at ``policy_hz``."""
    if not cfg.tests:
        raise ConfigError(f"tests=[]: name at least one of {list(ROBUSTNESS_TESTS)}")
    _check_range("timing.phase_range", cfg.timing.phase_range, 0.0, 1.0)
    _check_range("projectile.azimuth_range_deg", cfg.projectile.azimuth_range_deg, -360.0, 360.0)
    if cfg.push.force_step > cfg.push.max_force:
        raise ConfigError(f"push.force_step={cfg.push.force_step:g} exceeds push.max_force={cfg.push.max_force:g}: "
                          "no level")
    window_steps(float(cfg.push.duration_s), policy_hz)
    if cfg.projectile.aim_body not in body_names:
        raise ConfigError(f"projectile.aim_body={cfg.projectile.aim_body!r}: the character has no such body "
                          f"(bodies: {list(body_names)})")


def trial_start_steps(library, clip_ids: torch.Tensor, u: torch.Tensor, timing: TrialTimingCfg, policy_hz: float,
                      window: int) -> torch.Tensor:
    """[N] policy step each env's perturbation starts at, from uniform numbers ``u`` [N] in [0, 1): looping clips
    one cycle after ``settle_s``, non-looping ones at a phase in ``phase_range`` (ending ``window`` steps before the
    clip does at the latest)."""
    lo, hi = (float(x) for x in timing.phase_range)
    duration = library.durations[clip_ids].double()
    u = u.to(duration)
    looping = timing.settle_s + u * duration
    once = (lo + u * (hi - lo)) * duration
    start = torch.where(library.loop[clip_ids], looping, once)
    steps = torch.round(start * policy_hz).long()
    last_full = torch.floor(duration * policy_hz + 1e-9).long() - window  # a non-looping clip's last start
    return torch.where(library.loop[clip_ids], steps, torch.minimum(steps, last_full.clamp_min(0)))


@torch.no_grad()
def play_trials(env, actor, perturbation, watch_steps: int, clip_ids: torch.Tensor,
                record: torch.Tensor | None = None) -> tuple[TrialOutcome, Recording | None]:
    """Reset every env to the start of clip ``clip_ids`` [N], play ``actor`` deterministically with
    ``perturbation.before_step(step, sim, live)`` and ``perturbation.after_step(step, sim)`` around every step,
    until every env's watch (``watch_steps`` after its ``perturbation.steps`` ([N] or one number) from
    ``perturbation.start_step``) is
    over; see the module docstring for what counts as a fall. What the perturbation set on the simulator lasts
    until the env's next reset. ``record``: rows whose joint coordinates to keep for a video."""
    n = int(env.batch_size.numel())
    device = env.device
    watch_end = perturbation.start_step + perturbation.steps + watch_steps  # first step not watched
    ended = torch.zeros(n, dtype=torch.bool, device=device)
    fell = torch.zeros(n, dtype=torch.bool, device=device)
    watched = torch.zeros(n, dtype=torch.long, device=device)
    sim_q, ref_q = [], []

    def keep():
        if record is not None:
            sim_q.append(env.sim.get_state().joint_q[record].cpu())
            ref_q.append(env.reference_state().joint_q[record].cpu())

    with set_exploration_type(ExplorationType.DETERMINISTIC):
        td = env.reset(TensorDict(clip_id=clip_ids, batch_size=env.batch_size, device=device))
        keep()
        for step in range(int(watch_end.max())):
            live = ~ended
            perturbation.before_step(step, env.sim, live)
            nxt = env.step(actor(td))["next"]
            perturbation.after_step(step, env.sim)
            fell |= live & nxt["terminated"].reshape(n)
            watched += (live & (step >= perturbation.start_step)).long()
            ended |= nxt["done"].reshape(n) | (step + 1 >= watch_end)
            keep()
            if bool(ended.all()):
                break
            td = nxt
    recording = Recording(torch.stack(sim_q), torch.stack(ref_q)) if record is not None else None
    return TrialOutcome(fell, watched), recording


def _trial_rows(env, trials: int, timing: TrialTimingCfg, seed: int, window: int):
    """(trial index [N], clip [N], start step [N]) of the env's rows, ``trials`` trials repeated."""
    n = int(env.batch_size.numel())
    trial = torch.arange(n, device=env.device) % trials
    clip_ids = trial % env.library.num_clips
    u = torch.rand(trials, generator=torch.Generator().manual_seed(int(seed)), dtype=torch.float64)
    start = trial_start_steps(env.library, clip_ids, u.to(env.device)[trial], timing, env.settings.policy_hz, window)
    return trial, clip_ids, start


def push_search(env, actor, cfg: PushBenchCfg, timing: TrialTimingCfg, seed: int,
                video_direction: str | None = None, progress=None) -> PushSearch:
    """The level search of the module docstring on ``env`` (an evaluation env of at least ``trials`` rows) with
    ``actor``; ``seed`` draws the trials' push times. ``video_direction``: keep the survived trial of the largest
    force of that direction for a video. ``progress(text)``: told the survival of every job after each round."""
    n = int(env.batch_size.numel())
    trials = int(cfg.trials)
    if n < trials:
        raise ValueError(f"the env has {n} rows, fewer than the {trials} trials of one level")
    directions = list(cfg.directions)
    unit = dict(zip(directions, direction_vectors(directions, device=env.device)))
    hz = float(env.settings.policy_hz)
    window = window_steps(float(cfg.duration_s), hz)
    watch = int(round(float(timing.watch_s) * hz))
    _, clip_ids, start = _trial_rows(env, trials, timing, seed, window)

    pending = {d: force_levels(float(cfg.force_step), float(cfg.max_force)) for d in directions}
    results: dict[str, list[tuple[float, float]]] = {d: [] for d in directions}
    unpushed, watched, video = None, [], None
    while True:
        control = [Job(UNPUSHED, 0.0)] if unpushed is None else []
        jobs = control + next_round(pending, n // trials - len(control))
        if not jobs:
            break
        magnitude = torch.zeros(n, device=env.device)
        direction = torch.zeros(n, 3, device=env.device)
        for j, job in enumerate(jobs):
            magnitude[j * trials : (j + 1) * trials] = job.force
            if job.direction != UNPUSHED:
                direction[j * trials : (j + 1) * trials] = unit[job.direction]
        filmed = [j for j, job in enumerate(jobs) if job.direction == video_direction]
        record = None if not filmed else torch.cat(
            [torch.arange(j * trials, (j + 1) * trials, device=env.device) for j in filmed])
        outcome, recording = play_trials(env, actor, PushSchedule(magnitude, direction, start, window), watch,
                                         clip_ids, record=record)
        fell = outcome.fell[: len(jobs) * trials].reshape(len(jobs), trials).cpu()
        survived = (~fell).float().mean(-1).tolist()
        for j, job in enumerate(jobs):
            if job.direction == UNPUSHED:
                unpushed = survived[j]
                continue
            results[job.direction].append((job.force, survived[j]))
            alive = (~fell[j]).nonzero().flatten()
            watched.append(outcome.watched_steps[j * trials : (j + 1) * trials].cpu()[alive])
            if j in filmed and alive.numel() and (video is None or job.force > video.force):
                k = filmed.index(j) * trials + int(alive[0])
                video = PushVideo(job.direction, job.force, int(start[j * trials + int(alive[0])]),
                                  recording.sim_q[:, k].clone(), recording.ref_q[:, k].clone())
        for d in directions:  # a direction stops at its first level not survived
            if pending[d] and results[d] and largest_survived(results[d], cfg.survive_fraction) < results[d][-1][0]:
                pending[d] = []
        if progress is not None:
            progress(", ".join(f"{job.direction} {job.force:g} N: {s:.2f}" for job, s in zip(jobs, survived)))
    largest = {d: largest_survived(results[d], cfg.survive_fraction) for d in directions}
    exhausted = {d: bool(results[d]) and largest[d] == results[d][-1][0] for d in directions}
    watched = torch.cat(watched) if watched else torch.zeros(0)
    watched_s = float(watched.double().mean()) / hz if watched.numel() else math.nan
    return PushSearch(levels=results, unpushed=float(unpushed), largest=largest, exhausted=exhausted,
                      watched_s=watched_s, trials=trials, window_steps=window, video=video)


def projectile_trials(env, actor, cfg: ProjectileBenchCfg, timing: TrialTimingCfg, seed: int,
                      progress=None) -> list[ProjectileRow]:
    """Every speed of ``cfg.speeds`` thrown at ``cfg.trials`` trials (in rounds of the env's rows) on ``env``, an
    evaluation env whose sim has a ball that hits its character; ``seed`` draws the times and the directions
    (trial ``k``'s, the same at every speed)."""
    n = int(env.batch_size.numel())
    trials = int(cfg.trials)
    if n < trials:
        raise ValueError(f"the env has {n} rows, fewer than the {trials} trials of one speed")
    aim = env.character.body_index(cfg.aim_body)
    hz = float(env.settings.policy_hz)
    watch = int(round(float(timing.watch_s) * hz))
    slowest = int(flight_steps(float(cfg.distance), torch.tensor([min(float(x) for x in cfg.speeds)]), 1.0 / hz))
    trial, clip_ids, start = _trial_rows(env, trials, timing, seed, slowest)
    lo, hi = (math.radians(float(x)) for x in cfg.azimuth_range_deg)
    u = torch.rand(trials, generator=torch.Generator().manual_seed(int(seed) + 1), dtype=torch.float64)
    azimuth = (lo + (hi - lo) * u).float().to(env.device)[trial]
    per_round = n // trials
    speeds = [float(s) for s in cfg.speeds]
    rows = []
    for first in range(0, len(speeds), per_round):
        batch = speeds[first : first + per_round]
        speed = torch.zeros(n, device=env.device)
        for j, s in enumerate(batch):
            speed[j * trials : (j + 1) * trials] = s
        launcher = BallLauncher(speed, azimuth, start, float(cfg.distance), aim, float(cfg.radius), 1.0 / hz)
        outcome, _ = play_trials(env, actor, launcher, watch, clip_ids)
        for j, s in enumerate(batch):
            rows_j = slice(j * trials, (j + 1) * trials)
            hit, survived = launcher.hit[rows_j].cpu(), ~outcome.fell[rows_j].cpu()
            rows.append(ProjectileRow(s, trials, int(hit.sum()), int((hit & survived).sum()),
                                      int((~hit & survived).sum())))
        if progress is not None:
            progress(", ".join(f"{r.speed:g} m/s: {r.hits} hits, {r.hits_survived} survived"
                               for r in rows[-len(batch):]))
    return rows
