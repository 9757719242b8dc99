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

from pathlib import Path

from mimic.cli import run_program
from mimic.commands.arguments import key_value_arguments

USAGE = __doc__.split("\n\n")[1]
RUN_KEYS = {"run", "checkpoint", "policy", "out", "seconds", "backend", "gif", "device", "switch_every"}
COMPOSITE_KEYS = {"composite", "root", "push", "push_at", "temperature", "selection", "out", "seconds", "backend",
                  "gif", "device"}


def parse(argv: list[str]) -> dict[str, str]:
    args = key_value_arguments(argv, RUN_KEYS | COMPOSITE_KEYS, USAGE, __doc__)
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


def default_out(args: dict[str, str]) -> Path:
    """Where the video goes without ``out=``: beside the run (a checkpoint's run directory), or here for a
    shipped policy or a composite."""
    if "composite" in args:
        return Path(f"composite_{Path(args['composite']).stem}.mp4")
    if "run" in args:
        return Path(args["run"]) / "replay.mp4"
    if "checkpoint" in args:
        return Path(args["checkpoint"]).parent.parent / "replay.mp4"
    return Path(f"replay_{args['policy'].replace('/', '_')}.mp4")


def replay(argv: list[str]) -> dict:
    """The program without its exit status: the result of :func:`mimic.replay.replay_run` (or of
    :func:`mimic.replay.replay_composite` for ``composite=``); errors raise."""
    from mimic.replay import replay_composite, replay_run
    from mimic.trained_run import run_source

    args = parse(argv)
    out = Path(args.get("out") or default_out(args))
    video = {"device": args.get("device", "cpu"), "backend": args.get("backend", "auto"),
             "gif": args.get("gif", "false").lower() == "true"}
    if "composite" in args:
        overrides = [f"{key}={args[key]}" for key in ("root", "temperature", "selection") if key in args]
        return replay_composite(args["composite"], out, seconds=float(args.get("seconds", 10.0)),
                                push=float(args["push"]) if "push" in args else None,
                                push_at=float(args.get("push_at", 2.0)), overrides=overrides, **video)
    return replay_run(run_source(args), out, seconds=float(args["seconds"]) if "seconds" in args else None,
                      switch_every=float(args["switch_every"]) if "switch_every" in args else None, **video)


def main(argv: list[str] | None = None) -> int:
    return run_program(replay, argv)
