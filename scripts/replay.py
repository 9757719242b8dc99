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

from mimic.commands.replay import main

if __name__ == "__main__":
    raise SystemExit(main())
