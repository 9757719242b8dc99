"""Render a character's motion clip, replayed kinematically through the MotionLibrary, to an MP4 (and a GIF).

    python scripts/render_clip.py --character humanoid --skill walk --seconds 4 --out walk.mp4
    python scripts/render_clip.py --clip path/to/clip.txt --backend matplotlib --gif --out clip.mp4

Looping clips play on past their end with the root carried forward cycle after cycle, as the environments see
them; non-looping clips hold their last frame. A missing or malformed clip is one line on stderr and exit status 1
(``--debug``: the traceback).
"""

from mimic.commands.render_clip import main

if __name__ == "__main__":
    raise SystemExit(main())
