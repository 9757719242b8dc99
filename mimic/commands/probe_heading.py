"""Why a heading policy may ignore d*: what the clips and the task reward make worth doing (no training).

    python scripts/probe_heading.py [--characters humanoid trex dragon atlas] [--seconds 4]
    python scripts/probe_heading.py --run DIR [--offsets -60 -30 0 30 60] [--seconds 6] [--trials 4]

Prints, per character's walk clip: its mean ground speed (what ``task.speed_reference=clip`` scales v* by) and how
far its instantaneous root and COM velocities point off the walking direction (the gait's sway, which a heading
metric on the instantaneous velocity counts as error); then r_G of both reward forms for a character that walks
at v* with a heading error of 0-45 deg, and one that walks 30% faster than v* straight along d*.

With ``--run`` (a trained heading run): does the policy follow d* at all? Each env starts at the clip start with d*
held fixed at the clip's heading + an offset for the whole episode (no direction changes); the deterministic
policy walks ``--seconds``, and the COM's path from 2 s on gives the direction walked, relative to the clip's
heading. A policy that follows d* walks the offsets; one that ignores d* walks ~0 for every offset.
"""

from __future__ import annotations

import argparse
import math

import torch

from mimic.cli import run_program
from mimic.config import compose_config
from mimic.envs.character import load_character
from mimic.envs.factory import build_library, skill_clips
from mimic.envs.tasks.heading import heading_reward


def clip_sway(character_name: str, seconds: float, samples: int = 400) -> dict[str, float]:
    cfg = compose_config(f"character={character_name}", "skill=walk")
    character = load_character(cfg.character)
    library = build_library(character, skill_clips(character, cfg.skill), "cpu")
    times = torch.linspace(0.0, seconds, samples, dtype=torch.float64)
    ref = library.sample(torch.zeros(samples, dtype=torch.long), times)
    out = {"clip_speed": float(library.mean_planar_speed[0])}
    for name, velocity in (("root", ref.root_lin_vel), ("com", ref.com_vel)):
        v = velocity[:, :2].double()
        path = v.mean(0) / v.mean(0).norm()
        along = v @ path
        across = v[:, 0] * path[1] - v[:, 1] * path[0]
        out[f"{name}_sway_deg"] = float(torch.rad2deg(torch.atan2(across.abs(), along)).mean())
        out[f"{name}_lateral_rms"] = float(across.square().mean().sqrt())
    return out


def goal_response(run: str, offsets_deg: list[float], seconds: float, trials: int) -> list[dict[str, float]]:
    """Per offset: the mean direction walked (deg from the clip's heading), its spread over the trials, the
    speed along d* and the fraction of trials that fell (see the module docstring)."""
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    from mimic.algos.policy_io import load_policy, saved_config
    from mimic.envs.factory import make_env
    from mimic.motion.rotations import heading_angle

    cfg = saved_config(run)
    if cfg.task.name != "heading":
        raise SystemExit(f"--run: a heading run is needed; this one has task={cfg.task.name}")
    cfg.task.reset_heading_range_deg = 0.0
    cfg.task.change_interval_min_s = cfg.task.change_interval_max_s = 10 * seconds  # d* holds all episode
    cfg.env.eval_horizon_s = seconds
    cfg.env.device = "cpu"
    offsets = torch.tensor(offsets_deg, dtype=torch.float32).repeat_interleave(trials)
    env = make_env(cfg, num_envs=len(offsets), eval_mode=True, seed=int(cfg.seed))
    policy = load_policy(run, env)
    steps, settle = int(seconds * env.settings.policy_hz), int(2.0 * env.settings.policy_hz)
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        td = env.reset()
        clip_heading = heading_angle(env.reference_state().root_rot).float()
        env.task.target_angle = clip_heading + torch.deg2rad(offsets).to(env.task.target_angle.dtype)
        # (the first observation still holds the reset's d*: one step of 30 Hz)
        fell = torch.zeros(len(offsets), dtype=torch.bool)
        start = None
        for step in range(steps):
            td = env.step(policy.actor(td))
            fell |= td["next", "terminated"].reshape(-1)
            if step + 1 == settle:
                start = env.sim.get_state().com_pos[:, :2].clone()
            td = td["next"].clone()
        path = env.sim.get_state().com_pos[:, :2] - start
    env.close()
    walked = torch.rad2deg(torch.atan2(path[:, 1], path[:, 0]) - clip_heading)
    walked = (walked + 180.0) % 360.0 - 180.0
    along = (path * torch.stack([env.task.target_angle.cos(), env.task.target_angle.sin()], -1)).sum(-1)
    along = along / (seconds - 2.0)
    out = []
    for i, offset in enumerate(offsets_deg):
        rows = slice(i * trials, (i + 1) * trials)
        out.append({"offset": offset, "walked": float(walked[rows].mean()), "spread": float(walked[rows].std()),
                    "speed_along": float(along[rows].mean()), "fell": float(fell[rows].float().mean())})
    return out


def _run(argv: list[str]) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--characters", nargs="+", default=["humanoid", "trex", "dragon", "atlas"])
    parser.add_argument("--seconds", type=float, default=None,
                        help="clip time sampled for the sway (default 4); with --run, the walk (default 6)")
    parser.add_argument("--run", help="a trained heading run: measure how it follows fixed goal directions")
    parser.add_argument("--offsets", nargs="+", type=float, default=[-60.0, -30.0, 0.0, 30.0, 60.0])
    parser.add_argument("--trials", type=int, default=4)
    args = parser.parse_args(argv)
    if args.run:
        seconds = args.seconds or 6.0
        if seconds <= 2.0:
            raise SystemExit("--seconds must exceed the 2 s the walk settles for")
        print(f"{args.run}: d* held at the clip's heading + offset, {args.trials} trials each, COM path from 2 to "
              f"{seconds:g} s")
        for row in goal_response(args.run, args.offsets, seconds, args.trials):
            print(f"  offset {row['offset']:+6.1f} deg: walked {row['walked']:+6.1f} deg "
                  f"(spread {row['spread']:4.1f}) | speed along d* {row['speed_along']:.2f} m/s | "
                  f"fell {row['fell']:.2f}")
        return
    args.seconds = args.seconds or 4.0
    for name in args.characters:
        s = clip_sway(name, args.seconds)
        print(f"{name:>9} walk: mean ground speed {s['clip_speed']:.3f} m/s | instantaneous velocity off the path: "
              f"root {s['root_sway_deg']:.1f} deg (lateral rms {s['root_lateral_rms']:.3f} m/s), "
              f"COM {s['com_sway_deg']:.1f} deg ({s['com_lateral_rms']:.3f} m/s)")
    v_star = torch.ones(1)
    print("r_G at v = v* (1 m/s) with a heading error (scale 2.5):")
    for error_deg in (0, 5, 10, 20, 30, 45, 90):
        e = math.radians(error_deg)
        v = torch.tensor([[math.cos(e), math.sin(e), 0.0]])
        paper = float(heading_reward(v, torch.zeros(1), v_star, 2.5, "paper"))
        vector = float(heading_reward(v, torch.zeros(1), v_star, 2.5, "vector"))
        print(f"  {error_deg:>3} deg: paper {paper:.4f}   vector {vector:.4f}")
    fast = torch.tensor([[1.3, 0.0, 0.0]])
    paper = float(heading_reward(fast, torch.zeros(1), v_star, 2.5, "paper"))
    vector = float(heading_reward(fast, torch.zeros(1), v_star, 2.5, "vector"))
    print(f"  30% faster than v*, straight: paper {paper:.4f}   vector {vector:.4f}")


def main(argv: list[str] | None = None) -> int:
    return run_program(_run, argv)
