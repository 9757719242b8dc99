"""Render a character's motion clip, replayed kinematically through the MotionLibrary, to an MP4 (and a GIF).

    python scripts/render_clip.py --character humanoid --skill walk --seconds 4 --out walk.mp4
    python scripts/render_clip.py --clip path/to/clip.txt --backend matplotlib --gif --out clip.mp4

Looping clips play on past their end with the root carried forward cycle after cycle, as the environments see
them; non-looping clips hold their last frame. A missing or malformed clip is one line on stderr and exit status 1
(``--debug``: the traceback).
"""

from __future__ import annotations

import argparse
import time

import torch

from mimic.cli import run_program
from mimic.envs.character import load_character
from mimic.envs.factory import build_library
from mimic.render import BACKENDS, render_video


def clip_joint_q(character_name: str, clip: str | None, skill: str, seconds: float, fps: float) -> tuple:
    """(character, [T, num_coords] joint coordinates of the clip sampled at ``fps`` for ``seconds``)."""
    character = load_character(character_name)
    path = clip if clip is not None else character.skill_clip_path(skill)
    library = build_library(character, [str(path)], "cpu")
    num_frames = max(1, round(seconds * fps))
    times = torch.arange(num_frames, dtype=torch.float64) / fps
    state = library.sample(torch.zeros(num_frames, dtype=torch.long), times)
    return character, state.joint_q


def _run(argv: list[str]) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--character", default="humanoid")
    ap.add_argument("--skill", default="walk", help="a skill of the character's config (conf/character/*.yaml)")
    ap.add_argument("--clip", default=None, help="a clip name or file, instead of --skill")
    ap.add_argument("--seconds", type=float, default=4.0)
    ap.add_argument("--fps", type=float, default=30.0)
    ap.add_argument("--out", default="walk.mp4")
    ap.add_argument("--backend", default="auto", choices=("auto", *BACKENDS))
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=480)
    ap.add_argument("--gif", action="store_true", help="also write the frames as a GIF next to --out")
    ap.add_argument("--debug", action="store_true", help="show the traceback of an error")
    args = ap.parse_args(argv)

    character, joint_q = clip_joint_q(args.character, args.clip, args.skill, args.seconds, args.fps)
    start = time.perf_counter()
    result = render_video(character.mjcf_path, joint_q, args.out, fps=args.fps, backend=args.backend,
                          width=args.width, height=args.height, gif=args.gif)
    elapsed = time.perf_counter() - start
    print(f"wrote {result.path} ({result.frames} frames, {result.backend}, {elapsed:.1f} s, "
          f"{1000 * elapsed / result.frames:.0f} ms/frame)")
    if result.gif_path is not None:
        print(f"wrote {result.gif_path}")


def main(argv: list[str] | None = None) -> int:
    return run_program(_run, argv)
