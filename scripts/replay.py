"""Replay a trained policy: deterministic episode from the clip start, NR and episode length, and an MP4 of the
simulated character with the reference motion beside it as a ghost.

    python scripts/replay.py run=outputs/2026-12-13/12-00-00 [checkpoint=FILE] [out=replay.mp4] [seconds=10]
                             [backend=auto|mujoco|matplotlib] [gif=true] [device=cpu] [--debug]

A missing or damaged run or checkpoint is one line on stderr and exit status 1 (``--debug``: the traceback).
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from mimic.cli import one_line_errors, take_debug_flag  # noqa: E402

USAGE = __doc__.split("\n\n")[1]


def parse(argv: list[str]) -> dict[str, str]:
    args = {}
    for item in argv:
        key, sep, value = item.partition("=")
        if not sep or key not in {"run", "checkpoint", "out", "seconds", "backend", "gif", "device"}:
            raise SystemExit(f"unknown argument {item!r}\nusage:\n{USAGE}")
        args[key] = value
    if "run" not in args and "checkpoint" not in args:
        raise SystemExit(f"replay needs run=<dir> or checkpoint=<file>\nusage:\n{USAGE}")
    return args


def main(argv: list[str] | None = None) -> dict:
    args = parse(sys.argv[1:] if argv is None else argv)
    import torch
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    from mimic.algos.policy_io import load_policy, saved_config
    from mimic.envs.factory import make_env
    from mimic.render import render_video

    source = args.get("checkpoint") or args["run"]
    cfg = saved_config(source)
    cfg.env.device = args.get("device", "cpu")
    if "seconds" in args:
        cfg.env.eval_horizon_s = float(args["seconds"])
    env = make_env(cfg, num_envs=1, eval_mode=True, seed=int(cfg.seed))
    policy = load_policy(source, env)
    horizon = env.eval_horizon_steps
    sim_q, ref_q, total, steps = [], [], 0.0, 0
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        td = env.reset()
        sim_q.append(env.sim.get_state().joint_q[0].clone())
        ref_q.append(env.reference_state().joint_q[0].clone())
        for _ in range(horizon):
            td = env.step(policy.actor(td))
            nxt = td["next"]
            total += float(nxt["reward"])
            steps += 1
            sim_q.append(env.sim.get_state().joint_q[0].clone())
            ref_q.append(env.reference_state().joint_q[0].clone())
            if bool(nxt["done"]):
                break
            td = nxt.clone()
    nr = total / (horizon * env.max_step_reward)
    fell = bool(nxt["terminated"])
    print(f"checkpoint {policy.checkpoint} (iteration {policy.iteration}, {policy.samples} samples)")
    print(f"NR {nr:.3f} | episode length {steps} / {horizon} steps ({steps / env.settings.policy_hz:.2f} s)"
          f"{' | fell' if fell else ''}")
    run_dir = Path(args.get("run") or Path(source).parent.parent)
    out = Path(args.get("out") or run_dir / "replay.mp4")
    sim_q = torch.stack(sim_q).cpu()
    ground = None
    if env.terrain is not None:  # the terrain under the episode's path, 4 m around it
        low, high = sim_q[:, :2].amin(0) - 4.0, sim_q[:, :2].amax(0) + 4.0
        ground = env.terrain.local_ground(0, tuple(low.tolist()), tuple(high.tolist()))
    result = render_video(env.character.mjcf_path, sim_q, out,
                          fps=int(round(env.settings.policy_hz)), ghost_joint_q=torch.stack(ref_q).cpu(),
                          backend=args.get("backend", "auto"), gif=args.get("gif", "false").lower() == "true",
                          ground=ground)
    print(f"wrote {result.path} ({result.frames} frames, backend {result.backend})")
    env.close()
    return {"nr": nr, "episode_length": steps, "frames": result.frames, "path": result.path}


if __name__ == "__main__":
    sys.argv = take_debug_flag(sys.argv)
    with one_line_errors():
        main()
