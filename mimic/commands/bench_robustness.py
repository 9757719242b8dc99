"""DeepMimic's robustness test (paper sec. 10) of a trained policy: pushes of 0.2 s on the pelvis, forward,
backward, left and right in the character's heading frame, the force raised in steps until the policy falls; and
balls thrown at its torso, the share of hits it survives.

    python scripts/bench_robustness.py run=DIR [checkpoint=FILE] [KEY=VALUE ...] [--device cuda] [--out FILE]
                                       [--video [FILE]] [--card NAME] [--debug]

``KEY=VALUE`` overrides conf/bench/robustness.yaml (its comments say what each key means), e.g. ``push.trials=32
push.force_step=25 max_envs=2048 push.directions=[forward,left] tests=[push]``. The push is a force on the root
body held over every physics substep of its window (``mimic.envs.push_force``), not a velocity jump; the balls
(``mimic.envs.projectile``) are simulated bodies that hit the character, in separate MuJoCo-Warp worlds (the
``worlds`` layout, also on the CPU, where it is slower). A trial falls when the env's early termination fires within
``timing.watch_s`` after the perturbation (``mimic.algos.robustness``). All trials of a round run batched in one env
of ``max_envs`` rows (on a GPU, raise it: more levels per round).

Prints a markdown table per test for the run's skill: per push direction the largest force survived by
``push.survive_fraction`` of the trials of every level up to it, and every level's survival; per ball speed the
hits and the share of them survived. Appends them to ``--out`` (default benchmarks/ROBUSTNESS.md) under a heading
naming the run and ``--card``. ``--video`` writes an MP4 of the survived push of the largest force in the first
direction (default ``<run>/robustness_push.mp4``; the reference as a ghost). A missing or damaged run or
checkpoint, or a bad key, is one line on stderr and exit status 1.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from mimic import CONF_DIR, PROJECT_ROOT
from mimic.cli import run_program

CONF = CONF_DIR / "bench" / "robustness.yaml"
DEFAULT_OUT = PROJECT_ROOT / "benchmarks" / "ROBUSTNESS.md"
VIDEO_NAME = "robustness_push.mp4"
# A trial ends when its watch does; the env's own time limit must never end one first.
TRIAL_TIME_LIMIT_S = 3600.0


def parse(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("pairs", nargs="*", metavar="KEY=VALUE",
                        help="run=DIR or checkpoint=FILE, and overrides of conf/bench/robustness.yaml")
    parser.add_argument("--device", default="cpu", help="cpu | cuda")
    parser.add_argument("--out", default=str(DEFAULT_OUT), help="markdown file the table is appended to")
    parser.add_argument("--video", nargs="?", const="", default=None, metavar="FILE",
                        help=f"write an MP4 of a survived push (default <run>/{VIDEO_NAME})")
    parser.add_argument("--card", default="this machine", help="the device, named in --out")
    args = parser.parse_args(argv)
    malformed = [p for p in args.pairs if "=" not in p]
    if malformed:
        parser.error(f"expected KEY=VALUE, got {malformed[0]!r}")
    pairs = dict(p.split("=", 1) for p in args.pairs)
    args.source = pairs.pop("checkpoint", None) or pairs.pop("run", None)
    pairs.pop("run", None)
    if args.source is None:
        parser.error("bench_robustness needs run=<dir> or checkpoint=<file>")
    args.overrides = [f"{k}={v}" for k, v in pairs.items()]
    return args


def bench_config(overrides: list[str]):
    """conf/bench/robustness.yaml with ``overrides``, typed and checked (mimic.config.RobustnessCfg)."""
    from omegaconf import OmegaConf
    from omegaconf.errors import OmegaConfBaseException

    from mimic.config import RobustnessCfg, typed_section
    from mimic.errors import ConfigError

    try:
        node = OmegaConf.merge(OmegaConf.load(CONF), OmegaConf.from_dotlist(overrides))
    except OmegaConfBaseException as exc:
        raise ConfigError(f"bench override: {str(exc).splitlines()[0]}") from None
    return typed_section(node, RobustnessCfg, "")


def _force(value: float, exhausted: bool, step: float) -> str:
    if exhausted:
        return f">= {value:g} (the last level)"
    return f"{value:g}" if value > 0 else f"< {step:g}"


def push_table(search, cfg) -> list[str]:
    """Markdown lines: the largest force per direction, then every level's survived fraction."""
    push = cfg.push
    directions = list(push.directions)
    watched = "n/a" if math.isnan(search.watched_s) else f"{search.watched_s:.2f} s"
    rows = [f"Pushes of {push.duration_s:g} s on the root (pelvis), in the heading frame at the push's start; "
            f"{search.trials} trials per level at seeded push times (seed {cfg.seed}); a trial falls when early "
            f"termination ends it within {cfg.timing.watch_s:g} s after the push (mean watch of the survivors from "
            f"the push's start: {watched}). Unpushed, {search.unpushed:.2f} of the trials survive the same watch.", "",
            f"| direction | largest force survived (N; every level up to it by >= {push.survive_fraction:g} of "
            "the trials) |", "|---|---|"]
    rows += [f"| {d} | {_force(search.largest[d], search.exhausted[d], push.force_step)} |" for d in directions]
    forces = sorted({f for d in directions for f, _ in search.levels[d]})
    by_level = {d: dict(search.levels[d]) for d in directions}
    rows += ["", "| force (N) | " + " | ".join(directions) + " |", "|---" * (len(directions) + 1) + "|"]
    for force in forces:
        cells = [f"{by_level[d][force]:.2f}" if force in by_level[d] else "-" for d in directions]
        rows.append(f"| {force:g} | " + " | ".join(cells) + " |")
    return rows


def _share(part: int, whole: int) -> str:
    return f"{part / whole:.2f} ({part}/{whole})" if whole else "- (0/0)"


def projectile_table(rows, cfg) -> list[str]:
    """Markdown lines: per speed, the balls that hit and the share of those the policy survived."""
    p = cfg.projectile
    lo, hi = p.azimuth_range_deg
    lines = [f"Balls of {p.mass:g} kg (radius {p.radius:g} m) thrown from {p.distance:g} m at the {p.aim_body}, from "
             f"directions drawn in [{lo:g}, {hi:g}] deg of the heading frame (0: the front, 90: the left) at seeded "
             f"times (seed {cfg.seed}), aimed where it will be; a hit is survived when early termination does not end "
             f"the trial within {cfg.timing.watch_s:g} s after the ball's flight (distance / speed).", "",
             "| ball speed (m/s) | hits / thrown | hits survived | misses survived |", "|---|---|---|---|"]
    lines += [f"| {r.speed:g} | {r.hits}/{r.thrown} | {_share(r.hits_survived, r.hits)} | "
              f"{_share(r.misses_survived, r.thrown - r.hits)} |" for r in rows]
    return lines


def write_video(env, video, out: Path, hz: float, window: int) -> str:
    from mimic.render import render_video

    frames = len(video.sim_q)
    captions = [f"push {video.force:g} N {video.direction}" if video.start_step < t <= video.start_step + window
                else "" for t in range(frames)]
    result = render_video(env.character.mjcf_path, video.sim_q, out, fps=int(round(hz)), ghost_joint_q=video.ref_q,
                          captions=captions)
    return f"video: `{result.path}` ({video.force:g} N {video.direction}, survived; {result.frames} frames, " \
           f"backend {result.backend})"


def append_section(out: Path, text: str) -> None:
    out.parent.mkdir(parents=True, exist_ok=True)
    with open(out, "a") as f:
        f.write("\n" + text)
    print(f"appended to {out}")


def measure(argv: list[str]) -> dict:
    """The program without its exit status: the push ``search``, the ``projectiles`` rows, the ``video`` path, the
    ``table`` text and the file it went to (``out``); errors raise."""
    args = parse(argv)
    source = Path(args.source)
    if not source.exists():  # before torch loads: a typo costs no wait
        raise FileNotFoundError(f"no run directory or checkpoint at {source}")
    cfg = bench_config(args.overrides)

    from mimic.algos.policy_io import load_policy, saved_config
    from mimic.algos.robustness import check_config, projectile_trials, push_search
    from mimic.envs.character import load_character
    from mimic.envs.factory import make_env
    from mimic.envs.sim.ball import Ball

    run_cfg = saved_config(source)
    # Before an env is built: a bad value costs no wait.
    check_config(cfg, float(run_cfg.env.policy_hz), load_character(run_cfg.character).body_names)
    run_cfg.env.device = args.device
    run_cfg.env.eval_horizon_s = TRIAL_TIME_LIMIT_S
    run_dir = source if source.is_dir() else source.parent.parent
    progress = lambda text: print(f"  {text}", flush=True)  # noqa: E731
    result = {"search": None, "projectiles": None, "video": None}
    sections = []

    def build(trials: int, ball=None):
        num_envs = max(1, int(cfg.max_envs) // trials) * trials
        env = make_env(run_cfg, num_envs=num_envs, eval_mode=True, seed=int(run_cfg.seed), ball=ball)
        policy = load_policy(source, env)
        print(f"checkpoint {policy.checkpoint} (iteration {policy.iteration}, {policy.samples} samples); "
              f"{num_envs} envs on {args.device}, layout {env.sim.layout}")
        return env, policy

    if "push" in cfg.tests:
        env, policy = build(int(cfg.push.trials))
        try:
            video_direction = cfg.push.directions[0] if args.video is not None else None
            search = push_search(env, policy.actor, cfg.push, cfg.timing, int(cfg.seed), video_direction, progress)
            rows = push_table(search, cfg)
            if video_direction is not None and search.video is None:
                rows.append(f"\nno video: no push {video_direction} was survived")
            elif video_direction is not None:
                result["video"] = Path(args.video or run_dir / VIDEO_NAME)
                rows.append("\n" + write_video(env, search.video, result["video"], env.settings.policy_hz,
                                               search.window_steps))
        finally:
            env.close()
        result["search"] = search
        sections.append(rows)
    if "projectile" in cfg.tests:
        p = cfg.projectile
        run_cfg.env.layout = "worlds"  # only separate worlds keep each ball off the other envs' characters
        env, policy = build(int(p.trials), Ball(float(p.radius), float(p.mass), hits_character=True))
        try:
            result["projectiles"] = projectile_trials(env, policy.actor, p, cfg.timing, int(cfg.seed), progress)
        finally:
            env.close()
        sections.append(projectile_table(result["projectiles"], cfg))

    title = (f"### {run_cfg.character.name} {run_cfg.skill.name}: `{source}` (iteration {policy.iteration}, "
             f"{policy.samples / 1e6:.2f}M samples; measured by `scripts/bench_robustness.py` on {args.card})")
    text = "\n\n".join("\n".join(rows) for rows in [[title], *sections]) + "\n"
    print(text)
    append_section(Path(args.out), text)
    return {**result, "table": text, "out": Path(args.out)}


def main(argv: list[str] | None = None) -> int:
    return run_program(measure, argv)
