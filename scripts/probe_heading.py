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

from mimic.commands.probe_heading import main

if __name__ == "__main__":
    raise SystemExit(main())
