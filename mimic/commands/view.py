"""Watch a trained policy in the browser: the simulated character and its reference motion as a ghost, with play /
pause, restart, clip and speed menus and the episode's live NR (the evaluation's: return so far over a full
episode's maximum), served by viser.

    python scripts/view.py policy=humanoid/walk | run=outputs/2026-12-13/12-00-00 [checkpoint=FILE] [port=8080]
                           [host=127.0.0.1] [speed=1] [clip=NAME] [seconds=S] [device=cpu] [--debug]

Open the address it prints. Episodes start at the clip's start, as in evaluation, and start again when they end;
``seconds`` sets the episode length of a looping clip (the run's ``env.eval_horizon_s``), ``clip`` the clip
played first (one of the run's). ``host=0.0.0.0`` serves other machines too. Needs ``.[viewer]``. Ctrl-C stops
it. A missing or damaged run or checkpoint is one line on stderr and exit status 1 (``--debug``: the traceback).
"""

from __future__ import annotations

import math
import sys

from mimic.cli import run_program
from mimic.commands.arguments import run_arguments

USAGE = __doc__.split("\n\n")[1]
KEYS = ("run", "checkpoint", "policy", "port", "host", "speed", "clip", "seconds", "device")


def parse(argv: list[str]) -> dict[str, str]:
    args = run_arguments(argv, KEYS, USAGE, "view", __doc__)
    if "port" in args and not (args["port"].isdigit() and int(args["port"]) < 65536):
        raise SystemExit(f"port must be a TCP port number, got {args['port']!r}")
    for key in ("speed", "seconds"):
        if key in args and not _positive(args[key]):
            raise SystemExit(f"{key} must be a positive number, got {args[key]!r}")
    return args


def _positive(text: str) -> bool:
    try:
        return 0 < float(text) < math.inf
    except ValueError:
        return False


def load(args: dict[str, str]):
    """(env, policy) that the page plays: a run directory's newest valid checkpoint, or a checkpoint file, with
    its evaluation env of one character. The one place that knows where a policy comes from."""
    from mimic.trained_run import load_trained_run, run_source

    def configure(cfg):
        if "seconds" in args:
            cfg.env.eval_horizon_s = float(args["seconds"])

    return load_trained_run(run_source(args), args.get("device", "cpu"), configure)


def open_viewer(args: dict[str, str]):
    """(the serving ViewerPage, its env): the caller closes both."""
    from mimic.viewer.page import ViewerPage, import_viser
    from mimic.viewer.playback import Playback

    import_viser()  # before the run loads: a missing extra costs no wait
    env, policy = load(args)
    try:
        clip_names = tuple(env.library.clip_names)
        if args.get("clip", clip_names[0]) not in clip_names:
            raise SystemExit(f"clip {args['clip']!r} is not one of the run's clips: {', '.join(clip_names)}")
        playback = Playback(env, policy.actor, clip=clip_names.index(args.get("clip", clip_names[0])))
        page = ViewerPage(playback, env.character.mjcf_path, host=args.get("host", "127.0.0.1"),
                          port=int(args.get("port", 8080)), speed=float(args.get("speed", 1.0)))
    except BaseException:
        env.close()
        raise
    print(f"checkpoint {policy.checkpoint} (iteration {policy.iteration}, {policy.samples} samples)")
    if env.terrain is not None:
        print("viewer: the page draws flat ground; this run's terrain is not drawn", file=sys.stderr)
    print(f"viewer: {page.url} (Ctrl-C stops it)", flush=True)
    return page, env


def view(argv: list[str]) -> None:
    """The program without its exit status: serve the page until Ctrl-C; errors raise."""
    args = parse(argv)
    import torch

    # One character: on a CPU, torch's intra-op threads cost a step more than they save (~2x slower on 2 cores).
    torch.set_num_threads(1)
    page, env = open_viewer(args)
    try:
        page.wait()
    finally:
        page.close()
        env.close()


def main(argv: list[str] | None = None) -> int:
    return run_program(view, argv)
