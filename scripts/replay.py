"""Replay a trained policy: deterministic episode from the clip start, NR and episode length, and an MP4 of the
simulated character with the reference motion beside it as a ghost.

    python scripts/replay.py policy=humanoid/backflip [out=replay.mp4] [seconds=10] [gif=true] [device=cpu]
    python scripts/replay.py run=outputs/2026-12-13/12-00-00 [checkpoint=FILE] [out=replay.mp4] [seconds=10]
                             [backend=auto|mujoco|matplotlib] [gif=true] [device=cpu] [switch_every=S] [--debug]
    python scripts/replay.py composite=walk_getup [root=DIR] [push=SPEED] [push_at=S] [temperature=T]
                             [selection=argmax|sample|mix] [out=composite.mp4] [seconds=10] [backend=...] [gif=true]

``policy=`` plays a policy that ships with mimic (assets/policies/<character>/<skill>.pt). A task's goal is drawn
in the video (heading, traverse: an arrow along d*; strike: the target; throw: the target and the ball) with a
caption of its state (the task's goal_markers and goal_caption). A skill-selector run writes the requested skill
on screen (``switch_every``: switch it every S seconds instead of at the run's random times); a multi-clip run
(``skill.clip_reward=max``) the clip that wins each step. A composite (``conf/composite/<name>.yaml`` or a yaml
file; ``root`` overrides where its experts are) writes the acting expert and, with ``push``, shoves the character
at ``push`` m/s in a random ground direction ``push_at`` seconds in (2).
A missing or damaged run or checkpoint is one line on stderr and exit status 1 (``--debug``: the traceback).
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from mimic.cli import key_value_arguments, one_line_errors, take_debug_flag  # noqa: E402

USAGE = __doc__.split("\n\n")[1]
RUN_KEYS = {"run", "checkpoint", "policy", "out", "seconds", "backend", "gif", "device", "switch_every"}
COMPOSITE_KEYS = {"composite", "root", "push", "push_at", "temperature", "selection", "out", "seconds", "backend",
                  "gif", "device"}


def parse(argv: list[str]) -> dict[str, str]:
    args = key_value_arguments(argv, RUN_KEYS | COMPOSITE_KEYS, USAGE)
    if "composite" in args:
        extra = sorted(set(args) - COMPOSITE_KEYS)
        if extra:
            raise SystemExit(f"{', '.join(extra)}: not for a composite\nusage:\n{USAGE}")
    elif not {"run", "checkpoint", "policy"} & set(args):
        raise SystemExit(f"replay needs run=<dir>, checkpoint=<file>, policy=<character/skill> or composite=<name>"
                         f"\nusage:\n{USAGE}")
    elif set(args) - RUN_KEYS:
        raise SystemExit(f"{', '.join(sorted(set(args) - RUN_KEYS))}: only for a composite\nusage:\n{USAGE}")
    return args


def _step_caption(env) -> str | None:
    """What to write on the frame after a step of env 0, or None: a selector's requested skill or a multi-clip
    reward's winning clip, then the task's line about its goal."""
    parts = []
    if env.clip_selector is not None:
        parts.append(f"requested: {env.clip_selector.skill_names[int(env.clip_selector.requested[0])]}")
    elif env.multi_clip is not None and int(env.multi_clip.winner[0]) >= 0:
        name = env.multi_clip.metric_names[int(env.multi_clip.winner[0])].removeprefix("clip_share_")
        parts.append(f"best clip: {name}")
    goal = env.goal_caption(0)
    if goal:
        parts.append(goal)
    return " | ".join(parts) or None


def _render(env, sim_q, out, args, ghost_q=None, captions=None, markers=None):
    import torch

    from mimic.render import render_video

    if captions is not None and all(c is None for c in captions):
        captions = None
    if captions is not None:
        captions = [c or "" for c in captions]
    frames = torch.stack(sim_q).cpu()
    ground = None
    if getattr(env, "terrain", None) is not None:  # the terrain under the episode's path, 4 m around it
        low, high = frames[:, :2].amin(0) - 4.0, frames[:, :2].amax(0) + 4.0
        ground = env.terrain.local_ground(0, tuple(low.tolist()), tuple(high.tolist()))
    result = render_video(env.character.mjcf_path, frames, out,
                          fps=int(round(env.settings.policy_hz)),
                          ghost_joint_q=None if ghost_q is None else torch.stack(ghost_q).cpu(),
                          backend=args.get("backend", "auto"), gif=args.get("gif", "false").lower() == "true",
                          captions=captions, ground=ground, markers=markers)
    print(f"wrote {result.path} ({result.frames} frames, backend {result.backend})")
    return result


def main_run(args: dict[str, str]) -> dict:
    import torch
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    from mimic.algos.evaluate import normalized_return
    from mimic.trained_run import load_trained_run, run_source

    def configure(cfg):
        if "seconds" in args:
            cfg.env.eval_horizon_s = float(args["seconds"])
        if "switch_every" in args:
            if cfg.task.name != "skill_selector":
                raise SystemExit(f"switch_every is for a skill-selector run; this one has task={cfg.task.name}")
            cfg.task.switch_interval_min_s = cfg.task.switch_interval_max_s = float(args["switch_every"])

    source = run_source(args)
    env, policy = load_trained_run(source, args.get("device", "cpu"), configure)
    horizon = env.eval_horizon_steps
    sim_q, ref_q, captions, markers, total, steps = [], [], [], [], 0.0, 0
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        td = env.reset()
        sim_q.append(env.sim.get_state().joint_q[0].clone())
        ref_q.append(env.reference_state().joint_q[0].clone())
        captions.append(_step_caption(env))
        markers.append(env.goal_markers(0))
        for _ in range(horizon):
            td = env.step(policy.actor(td))
            nxt = td["next"]
            total += float(nxt["reward"])
            steps += 1
            sim_q.append(env.sim.get_state().joint_q[0].clone())
            ref_q.append(env.reference_state().joint_q[0].clone())
            captions.append(_step_caption(env))
            markers.append(env.goal_markers(0))
            if bool(nxt["done"]):
                break
            td = nxt.clone()
    nr = normalized_return(total, horizon, env.max_step_reward)
    fell = bool(nxt["terminated"])
    print(f"checkpoint {policy.checkpoint} (iteration {policy.iteration}, {policy.samples} samples)")
    print(f"NR {nr:.3f} | episode length {steps} / {horizon} steps ({steps / env.settings.policy_hz:.2f} s)"
          f"{' | fell' if fell else ''}")
    if "policy" in args and "run" not in args and "checkpoint" not in args:
        default_out = Path(f"replay_{args['policy'].replace('/', '_')}.mp4")
    else:
        default_out = Path(args.get("run") or Path(source).parent.parent) / "replay.mp4"
    out = Path(args.get("out") or default_out)
    result = _render(env, sim_q, out, args, ghost_q=ref_q, captions=captions, markers=markers)
    env.close()
    return {"nr": nr, "episode_length": steps, "frames": result.frames, "path": result.path}


def main_composite(args: dict[str, str]) -> dict:
    import torch

    from mimic.algos.composite import load_composite_config
    from mimic.algos.recovery import acting_shares
    from mimic.composite_runner import build_composite, play_composite
    from mimic.envs.push import horizontal_pushes

    overrides = [f"{key}={args[key]}" for key in ("root", "temperature", "selection") if key in args]
    cfg = load_composite_config(args["composite"], overrides)
    env, composite = build_composite(cfg, num_envs=1, device=args.get("device", "cpu"))
    steps = int(round(float(args.get("seconds", 10.0)) * env.settings.policy_hz))
    push_step = pushes = None
    if "push" in args:
        push_step = int(round(float(args.get("push_at", 2.0)) * env.settings.policy_hz))
        pushes = horizontal_pushes(1, float(args["push"]), torch.Generator().manual_seed(0)).to(env.device)
    rollout = play_composite(env, composite, steps, push_step=push_step, pushes=pushes, record_env=0)
    names = composite.names
    acting = rollout.acting[:, 0].tolist()
    captions = [f"acting: {names[acting[0]]}"] + [
        f"acting: {names[a]}" + (" | pushed" if push_step is not None and push_step <= t < push_step + 15 else "")
        for t, a in enumerate(acting)]
    shares = acting_shares(rollout.acting, names)
    print(f"composite {args['composite']}: experts {names}, T={cfg.temperature}, selection {cfg.selection}")
    print("acting share: " + ", ".join(f"{name} {share:.2f}" for name, share in shares.items())
          + f" | final root height {float(rollout.root_height[-1, 0]):.2f} m")
    out = Path(args.get("out") or f"composite_{Path(args['composite']).stem}.mp4")
    result = _render(env, list(rollout.joint_q), out, args, captions=captions)
    env.close()
    return {"acting_share": shares, "frames": result.frames, "path": result.path}


def main(argv: list[str] | None = None) -> dict:
    args = parse(sys.argv[1:] if argv is None else argv)
    return main_composite(args) if "composite" in args else main_run(args)


if __name__ == "__main__":
    sys.argv = take_debug_flag(sys.argv)
    with one_line_errors():
        main()
