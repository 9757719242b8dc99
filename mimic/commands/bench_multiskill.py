"""The multi-skill bars, measured on trained runs: the multi-clip heading run, the skill selector, the composite
policy.

    # multi-clip heading (skill=walk_turns task=heading): heading error (bar <= 10 deg), NR (>= 0.7), and which
    # clips win: overall, on turns (the goal more than --turn-deg off the character's heading; the turning clips
    # should win there, a left-turning clip on left turns) and going straight (a run with one sampled clip per
    # episode, skill.clip_reward=sampled, gets the first two, for comparison)
    python scripts/bench_multiskill.py heading --run runs/multiskill/heading_walk_turns --device cuda
    # skill selector (task=skill_selector): NR of every skill alone (bar >= 0.7 each), from its clip's start with
    # no switches, then the transition test: --seconds (60) episodes switching every --switch-every (3) s, the
    # fraction of episodes that fall (bar <= 0.1); --videos writes a replay with the requested skill on screen
    python scripts/bench_multiskill.py selector --run runs/multiskill/selector --device cuda --videos benchmarks/videos
    # composite (conf/composite/<name>.yaml): walk --push-at s, get pushed at --push-speed m/s in a random ground
    # direction, then the share of trials upright and walking at the end (bar >= 0.7), of those that fell too
    python scripts/bench_multiskill.py composite walk_getup --root runs/multiskill --trials 64 --device cuda

Each prints a markdown table; ``--out FILE`` appends it to FILE (with a line naming ``--card``).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import torch

from mimic.cli import run_program

BARS = {"heading_error_deg": 10.0, "nr": 0.7, "selector_fall_fraction": 0.1, "composite_recovered": 0.7}


def _mark(ok: bool) -> str:
    return "pass" if ok else "FAIL"


# --------------------------------------------------------------------------------------------- heading
def turn_clip_shares(relative_deg: torch.Tensor, winner: torch.Tensor, counted: torch.Tensor,
                     clip_names: list[str], turn_deg: float) -> dict[str, float]:
    """Which clips win where, from per-step goal angles relative to the character's heading ([T, N] deg, positive
    = the goal is to the left), winning clip indices [T, N] and a mask of the steps that count [T, N]:
    ``turn_share`` (steps more than ``turn_deg`` off, won by a clip named ``turn...``), ``side_share`` (of those,
    won by a clip of the turn's side: ``left`` in its name on left turns, ``right`` on right ones) and
    ``straight_share`` (steps within ``turn_deg / 2``, won by a clip not named ``turn``). NaN where no step is."""
    names = [n.lower() for n in clip_names]
    turning = torch.tensor(["turn" in n for n in names])
    left = torch.tensor(["left" in n for n in names])
    right = torch.tensor(["right" in n for n in names])
    w = winner.clamp_min(0).cpu()
    ok = counted.cpu() & (winner.cpu() >= 0)
    rel = relative_deg.cpu()
    on_left, on_right = ok & (rel > turn_deg), ok & (rel < -turn_deg)
    on_turn, straight = on_left | on_right, ok & (rel.abs() < 0.5 * turn_deg)

    def share(hit: torch.Tensor, where: torch.Tensor) -> float:
        return float((hit & where).sum() / where.sum()) if bool(where.any()) else math.nan

    side = (on_left & left[w]) | (on_right & right[w])
    return {"turn_share": share(turning[w], on_turn), "side_share": share(side, on_turn),
            "straight_share": share(~turning[w], straight), "turn_steps": int(on_turn.sum()),
            "straight_steps": int(straight.sum())}


def _play_heading(actor, env, horizon: int):
    """Per step of a deterministic episode per env, until each env's first done: the goal's angle relative to the
    character's heading (deg), the winning clip, and whether the step counts (the env had not ended yet)."""
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    from mimic.motion.rotations import heading_angle

    n = int(env.batch_size.numel())
    alive = torch.ones(n, dtype=torch.bool, device=env.device)
    rel, won, counted = [], [], []
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        td = env.reset()
        for _ in range(horizon):
            td = env.step(actor(td))
            nxt = td["next"]
            heading = heading_angle(env.sim.get_state().root_rot)
            off = env.task.target_angle.to(heading.dtype) - heading
            rel.append(torch.rad2deg(torch.atan2(torch.sin(off), torch.cos(off))))
            won.append(env.multi_clip.winner.clone())
            counted.append(alive.clone())
            alive &= ~nxt["done"].reshape(n)
            if not bool(alive.any()):
                break
            td = nxt
    return torch.stack(rel), torch.stack(won), torch.stack(counted)


def cmd_heading(args) -> list[str]:
    from mimic.algos.evaluate import evaluate
    from mimic.algos.policy_io import load_policy, saved_config
    from mimic.envs.factory import make_env

    cfg = saved_config(args.run)
    cfg.env.device = args.device
    cfg.env.eval_horizon_s = args.seconds
    if cfg.task.name != "heading":
        raise SystemExit(f"{args.run}: not a heading run (task={cfg.task.name})")
    env = make_env(cfg, num_envs=args.episodes, eval_mode=True, seed=int(cfg.seed) + 1)
    policy = load_policy(args.run, env)
    env.set_seed(int(cfg.seed) + 1)
    result = evaluate(policy.actor, env)
    err, nr = result["heading_error_deg"], result["nr"]
    rows = [f"heading run `{args.run}`, skill.clip_reward={cfg.skill.clip_reward or 'sampled'} (iteration "
            f"{policy.iteration}, {policy.samples / 1e6:.1f}M samples; {args.episodes} episodes of {args.seconds:g} s, "
            "deterministic)", "", "| metric | value | bar |", "|---|---|---|",
            f"| heading error | {err:.1f} deg | <= {BARS['heading_error_deg']:g} deg: "
            f"{_mark(err <= BARS['heading_error_deg'])} |",
            f"| NR | {nr:.3f} | >= {BARS['nr']:g}: {_mark(nr >= BARS['nr'])} |",
            f"| fell | {result['terminated_fraction']:.2f} of the episodes | |"]
    if env.multi_clip is not None:  # which clips won: only a max-over-clips reward has winners
        env.set_seed(int(cfg.seed) + 1)
        rel, won, counted = _play_heading(policy.actor, env, env.eval_horizon_steps)
        clips = [name.removeprefix("clip_share_") for name in env.multi_clip.metric_names]
        shares = turn_clip_shares(rel, won, counted, clips, args.turn_deg)
        overall = ", ".join(f"{c} {result[f'clip_share_{c}']:.2f}" for c in clips)
        rows += [f"| turning clips' share of the wins on turns (> {args.turn_deg:g} deg off; {shares['turn_steps']} "
                 f"steps) | {shares['turn_share']:.2f} | reported |",
                 f"| ... won by a clip of the turn's side | {shares['side_share']:.2f} | reported |",
                 f"| the straight clip's share going straight (< {args.turn_deg / 2:g} deg; "
                 f"{shares['straight_steps']} steps) | {shares['straight_share']:.2f} | reported |",
                 f"| share of the wins, all steps | {overall} | reported |"]
    env.close()
    return rows


# --------------------------------------------------------------------------------------------- selector
def cmd_selector(args) -> list[str]:
    from tensordict import TensorDict

    from mimic.algos.evaluate import evaluate
    from mimic.algos.policy_io import load_policy, saved_config
    from mimic.envs.factory import make_env

    cfg = saved_config(args.run)
    if cfg.task.name != "skill_selector":
        raise SystemExit(f"{args.run}: not a skill-selector run (task={cfg.task.name})")
    cfg.env.device = args.device
    seed = int(cfg.seed) + 1
    # Every skill alone: from its clip's start, the request never switched.
    cfg.task.switch_interval_min_s = cfg.task.switch_interval_max_s = None
    env = make_env(cfg, num_envs=args.episodes, eval_mode=True, seed=seed)
    policy = load_policy(args.run, env)
    rows = [f"skill selector run `{args.run}` (iteration {policy.iteration}, {policy.samples / 1e6:.1f}M samples; "
            f"deterministic, {args.episodes} episodes each)", "",
            "| test | NR | episode length (s) | fell | bar |", "|---|---|---|---|---|"]
    every_skill_ok = True
    for k, name in enumerate(env.task.skill_names):
        env.set_seed(seed)
        start = TensorDict(clip_id=torch.full((args.episodes,), k, dtype=torch.long, device=env.device),
                           batch_size=[args.episodes], device=env.device)
        r = evaluate(policy.actor, env, start=start)
        every_skill_ok &= r["nr"] >= BARS["nr"]
        rows.append(f"| {name} alone ({env.eval_horizon_steps / env.settings.policy_hz:g} s) | {r['nr']:.3f} "
                    f"| {r['episode_length'] / env.settings.policy_hz:.1f} | {r['terminated_fraction']:.2f} "
                    f"| NR >= {BARS['nr']:g}: {_mark(r['nr'] >= BARS['nr'])} |")
    env.close()
    # The transition test: long episodes, a switch every few seconds.
    cfg.task.switch_interval_min_s = cfg.task.switch_interval_max_s = args.switch_every
    cfg.env.eval_horizon_s = args.seconds
    env = make_env(cfg, num_envs=args.episodes, eval_mode=True, seed=seed)
    env.set_seed(seed)
    r = evaluate(policy.actor, env)
    fell = r["terminated_fraction"]
    rows.append(f"| switching every {args.switch_every:g} s for {args.seconds:g} s | {r['nr']:.3f} "
                f"| {r['episode_length'] / env.settings.policy_hz:.1f} | {fell:.2f} "
                f"| fell <= {BARS['selector_fall_fraction']:g}: {_mark(fell <= BARS['selector_fall_fraction'])} |")
    env.close()
    rows.append(f"\nevery skill NR >= {BARS['nr']:g}: {_mark(every_skill_ok)}")
    if args.videos:
        from mimic.replay import replay_run

        out = Path(args.videos) / f"selector_{Path(args.run).name}.mp4"
        replay_run(args.run, out, device=args.device, seconds=min(args.seconds, 20), switch_every=args.switch_every)
        rows.append(f"video: `{out}`")
    return rows


# --------------------------------------------------------------------------------------------- composite
def cmd_composite(args) -> list[str]:
    from mimic.algos.composite import load_composite_config
    from mimic.algos.recovery import acting_shares, recovery_outcome
    from mimic.composite_runner import build_composite, play_composite
    from mimic.envs.push import horizontal_pushes

    overrides = [f"root={args.root}"] if args.root else []
    cfg = load_composite_config(args.composite, overrides + list(args.set or []))
    env, composite = build_composite(cfg, num_envs=args.trials, device=args.device, seed=args.seed)
    hz = env.settings.policy_hz
    steps, push_step = int(round(args.seconds * hz)), int(round(args.push_at * hz))
    generator = torch.Generator(device=env.device).manual_seed(args.seed)
    pushes = horizontal_pushes(args.trials, args.push_speed, generator, env.device)
    rollout = play_composite(env, composite, steps, push_step=push_step, pushes=pushes)
    outcome = recovery_outcome(rollout, push_step, hz, down_height=args.down_height,
                               upright_height=args.upright_height, walk_speed=args.walk_speed,
                               walk_window_s=args.walk_window)
    env.close()
    fell, recovered = outcome["fell"], outcome["recovered"]
    rate = float(recovered.float().mean())
    of_fallen = float(recovered[fell].float().mean()) if bool(fell.any()) else math.nan
    after = acting_shares(rollout.acting[push_step:], composite.names)
    rows = [f"composite `{args.composite}` (experts {', '.join(composite.names)}; T={cfg.temperature:g}, "
            f"{cfg.selection}): {args.trials} trials, pushed {args.push_speed:g} m/s at {args.push_at:g} s, judged at "
            f"{args.seconds:g} s (upright: root > {args.upright_height:g} m; walking: >= {args.walk_speed:g} m/s "
            f"over the last {args.walk_window:g} s; fell: root < {args.down_height:g} m)", "",
            "| metric | value | bar |", "|---|---|---|",
            f"| got up and walked on (all trials) | {rate:.2f} | >= {BARS['composite_recovered']:g}: "
            f"{_mark(rate >= BARS['composite_recovered'])} |",
            f"| fell after the push | {float(fell.float().mean()):.2f} | |",
            f"| got up and walked on, of those that fell | {of_fallen:.2f} | |",
            f"| upright at the end / walking at the end | {float(outcome['upright'].float().mean()):.2f} / "
            f"{float(outcome['walking'].float().mean()):.2f} | |",
            "| acting share after the push | " + ", ".join(f"{k} {v:.2f}" for k, v in after.items()) + " | |"]
    if args.videos:
        from mimic.replay import replay_composite

        out = Path(args.videos) / f"composite_{Path(args.composite).stem}.mp4"
        replay_composite(args.composite, out, device=args.device, seconds=args.seconds, push=args.push_speed,
                         push_at=args.push_at, overrides=overrides)
        rows.append(f"\nvideo: `{out}`")
    return rows


def _run(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--device", default="cpu")
    common.add_argument("--out", default=None, help="markdown file to append the table to")
    common.add_argument("--card", default="this machine", help="the device, named in --out")
    common.add_argument("--videos", default=None, help="folder for an MP4 (selector, composite)")
    h = sub.add_parser("heading", parents=[common], help="the multi-clip heading run")
    h.add_argument("--run", required=True)
    h.add_argument("--episodes", type=int, default=32)
    h.add_argument("--seconds", type=float, default=20.0, help="episode length (several direction changes)")
    h.add_argument("--turn-deg", type=float, default=20.0, help="goal this far off the heading: a turn")
    s = sub.add_parser("selector", parents=[common], help="the skill selector run")
    s.add_argument("--run", required=True)
    s.add_argument("--episodes", type=int, default=16)
    s.add_argument("--switch-every", type=float, default=3.0)
    s.add_argument("--seconds", type=float, default=60.0)
    c = sub.add_parser("composite", parents=[common], help="a composite of trained experts")
    c.add_argument("composite", help="conf/composite/<name>.yaml or a yaml file")
    c.add_argument("--root", default=None, help="where the experts' run directories are (overrides root:)")
    c.add_argument("--set", action="append", help="composite key=value (e.g. temperature=2), repeatable")
    c.add_argument("--trials", type=int, default=32)
    c.add_argument("--seed", type=int, default=0)
    c.add_argument("--push-speed", type=float, default=3.0, help="m/s added to the root, random ground direction")
    c.add_argument("--push-at", type=float, default=2.0, help="s after the start")
    c.add_argument("--seconds", type=float, default=12.0, help="trial length")
    c.add_argument("--down-height", type=float, default=0.5, help="m: a root lower than this after the push fell")
    c.add_argument("--upright-height", type=float, default=0.7, help="m: a root higher than this at the end is up")
    c.add_argument("--walk-speed", type=float, default=0.5, help="m/s of the centre of mass at the end: walking")
    c.add_argument("--walk-window", type=float, default=2.0, help="s the walking speed is averaged over")
    args = parser.parse_args(argv)
    rows = {"heading": cmd_heading, "selector": cmd_selector, "composite": cmd_composite}[args.command](args)
    text = "\n".join(rows) + "\n"
    print(text)
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        with open(args.out, "a") as f:
            f.write(f"\n### {args.command} (measured by `scripts/bench_multiskill.py` on {args.card})\n\n{text}")
        print(f"appended to {args.out}")
    return 0


def main(argv: list[str] | None = None) -> int:
    return run_program(_run, argv)
