"""Retarget clips of one character onto another (mimic.authoring.retarget), as the target's YAML `retarget:` section
says, and write them to assets/motions/ (or --out-dir) in the target's clip layout.

    python scripts/retarget_clips.py atlas            # assets/motions/atlas_walk.txt, atlas_run.txt, ...
    python scripts/retarget_clips.py atlas --out-dir /tmp/clips

The section names the source character, the clips (output name -> the source's skill), the feet and hips and
the contact / smoothing settings. Ball joints are capped at the largest angle a bounded action can command
(2 x the span of the YAML `limits`, see mimic.envs.actions), hinges at the MJCF ranges.
"""

from mimic.commands.retarget_clips import main

if __name__ == "__main__":
    raise SystemExit(main())
