"""Write the keyframed clips from their keys: assets/motions/keys/<name>.yaml -> assets/motions/<name>.txt.

    python scripts/author_creature_clips.py                 # every key file
    python scripts/author_creature_clips.py trex_walk       # one clip

The keys (key poses at key phases of a cycle or of a clip that plays once, the speed, the feet's stance
intervals) are the data a person edits; mimic.authoring.keyframes interpolates, mirrors and cleans them up into a
clip in the layout of the character's ``clip_layout`` (conf/character/<character>.yaml). The creatures' layouts
are their MJCF's joint list, checked before writing; a character whose clips have a layout of their own (the
humanoid's DeepMimic columns, y-up) gets its clip through its ``clip_joints`` map (mimic.authoring.retarget's
writer). The humanoid's throw keys are themselves written by scripts/design_throw_keys.py.
"""

from mimic.commands.author_creature_clips import main

if __name__ == "__main__":
    raise SystemExit(main())
