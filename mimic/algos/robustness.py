"""DeepMimic's robustness test of a trained policy (sec. 10): pushes of rising force until the policy falls.

Every trial starts from its clip's start (the evaluation env: no RSI; trial ``k`` plays clip ``k`` mod the number of
clips) and plays the policy deterministically; trial ``k`` is pushed at its own time (:func:`push_start_steps`: a
uniform time of one cycle after ``settle_s`` on a looping clip, a uniform phase in ``phase_range`` on a non-looping
one), the same for every force and direction, so levels differ by the force alone. A trial *falls* when the env
terminates (early termination: a fall body on the ground, or failed physics) before ``watch_s`` after the push
ends; a non-looping clip that ends first ends the watch, and the trial counts as survived.

:func:`push_search` raises the force level by level per direction (``force_step`` up to ``max_force``) and stops a
direction at its first level survived by fewer than ``survive_fraction`` of its trials. Each round batches
``trials`` rows for as many (direction, level) pairs as the env has room for, plus, in the first round, the
unpushed control (force 0), which tells a fall caused by the push from one the policy makes anyway.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from tensordict import TensorDict
from torchrl.envs.utils import ExplorationType, set_exploration_type

from mimic.config import PushBenchCfg
from mimic.envs.push_force import PushSchedule, direction_vectors, window_steps
from mimic.errors import ConfigError

__all__ = ["Job", "TrialOutcome", "PushRecording", "PushVideo", "PushSearch", "force_levels", "next_round",
           "largest_survived", "check_push_config", "push_start_steps", "play_pushes", "push_search"]

UNPUSHED = "unpushed"  # the control job's direction


@dataclass(frozen=True)
class Job:
    """``trials`` rows of one round: pushes of ``force`` N towards ``direction`` (:data:`UNPUSHED`: none)."""

    direction: str
    force: float


@dataclass
class TrialOutcome:
    """Per env row of one round."""

    fell: torch.Tensor  # [N] bool: terminated before the watch ended
    watched_steps: torch.Tensor  # [N] long: policy steps watched from the push's start (its window included)


@dataclass
class PushRecording:
    """What a video needs of the recorded rows: joint coordinates of the simulated characters and their references,
    from the reset on."""

    sim_q: torch.Tensor  # [T + 1, rows, coords]
    ref_q: torch.Tensor  # [T + 1, rows, coords]


@dataclass
class PushVideo:
    """One survived trial, for a video."""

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
    largest: dict[str, float | None]  # direction -> largest force survived (0.0: none; see largest_survived)
    exhausted: dict[str, bool]  # direction -> max_force survived (the search ran out of levels)
    watched_s: float  # mean watch (s from the push's start) of the pushed trials that survived (NaN: none did)
    trials: int  # per level and direction
    window_steps: int  # policy steps of a push
    video: PushVideo | None  # the survived trial of the largest force of the video direction, if asked for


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


def check_push_config(cfg: PushBenchCfg, policy_hz: float) -> int:
    """ConfigError for push settings no trial can follow at ``policy_hz``; returns the push window in steps."""
    if len(cfg.phase_range) != 2 or not cfg.phase_range[0] <= cfg.phase_range[1]:
        raise ConfigError(f"push.phase_range={list(cfg.phase_range)}: must be [low, high] with low <= high")
    if cfg.force_step > cfg.max_force:
        raise ConfigError(f"push.force_step={cfg.force_step:g} exceeds push.max_force={cfg.max_force:g}: no level")
    return window_steps(float(cfg.duration_s), policy_hz)


def push_start_steps(library, clip_ids: torch.Tensor, u: torch.Tensor, cfg: PushBenchCfg, policy_hz: float,
                     window: int) -> torch.Tensor:
    """[N] policy step each env's push starts at, from uniform numbers ``u`` [N] in [0, 1): looping clips one cycle
    after ``settle_s``, non-looping ones at a phase in ``phase_range`` (so that the push ends before the clip)."""
    lo, hi = (float(x) for x in cfg.phase_range)
    duration = library.durations[clip_ids].double()
    u = u.to(duration)
    looping = cfg.settle_s + u * duration
    once = (lo + u * (hi - lo)) * duration
    start = torch.where(library.loop[clip_ids], looping, once)
    steps = torch.round(start * policy_hz).long()
    last_full = torch.floor(duration * policy_hz + 1e-9).long() - window  # a non-looping clip's last start
    return torch.where(library.loop[clip_ids], steps, torch.minimum(steps, last_full.clamp_min(0)))


@torch.no_grad()
def play_pushes(env, actor, schedule: PushSchedule, watch_steps: int, clip_ids: torch.Tensor,
                record: torch.Tensor | None = None) -> tuple[TrialOutcome, PushRecording | None]:
    """Reset every env to the start of clip ``clip_ids`` [N], play ``actor`` deterministically under the pushes of
    ``schedule`` until every env's watch (``watch_steps`` after its push window) is over; see the module docstring
    for what counts as a fall. ``record``: rows whose joint coordinates to keep for a video."""
    n = int(env.batch_size.numel())
    device = env.device
    watch_end = schedule.start_step + schedule.steps + watch_steps  # first step not watched
    ended = torch.zeros(n, dtype=torch.bool, device=device)
    fell = torch.zeros(n, dtype=torch.bool, device=device)
    watched = torch.zeros(n, dtype=torch.long, device=device)
    sim_q, ref_q = [], []
    num_bodies = env.sim.num_bodies

    def keep():
        if record is not None:
            sim_q.append(env.sim.get_state().joint_q[record].cpu())
            ref_q.append(env.reference_state().joint_q[record].cpu())

    with set_exploration_type(ExplorationType.DETERMINISTIC):
        td = env.reset(TensorDict(clip_id=clip_ids, batch_size=env.batch_size, device=device))
        keep()
        for step in range(int(watch_end.max())):
            wrench = schedule.wrench(step, env.sim.get_state().root_rot, num_bodies)
            env.sim.set_body_forces(wrench * (~ended)[:, None, None])
            nxt = env.step(actor(td))["next"]
            live = ~ended
            fell |= live & nxt["terminated"].reshape(n)
            watched += (live & (step >= schedule.start_step)).long()
            ended |= nxt["done"].reshape(n) | (step + 1 >= watch_end)
            keep()
            if bool(ended.all()):
                break
            td = nxt
        env.sim.set_body_forces(torch.zeros(n, num_bodies, 6, device=device))
    recording = PushRecording(torch.stack(sim_q), torch.stack(ref_q)) if record is not None else None
    return TrialOutcome(fell, watched), recording


def push_search(env, actor, cfg: PushBenchCfg, seed: int, video_direction: str | None = None,
                progress=None) -> PushSearch:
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
    window = check_push_config(cfg, hz)
    watch = int(round(float(cfg.watch_s) * hz))
    library = env.library
    trial = torch.arange(n, device=env.device) % trials
    clip_ids = trial % library.num_clips
    u = torch.rand(trials, generator=torch.Generator().manual_seed(int(seed)), dtype=torch.float64)
    start = push_start_steps(library, clip_ids, u.to(env.device)[trial], cfg, hz, window)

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
        outcome, recording = play_pushes(env, actor, PushSchedule(magnitude, direction, start, window), watch,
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
