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

from mimic.commands.view import main

if __name__ == "__main__":
    raise SystemExit(main())
