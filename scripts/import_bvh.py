"""Import a BVH motion as a clip of a mimic character (mimic.authoring.bvh, mimic.authoring.bvh_retarget): each body
follows the BVH joint that conf/bvh/<map>.yaml names, the motion is scaled by hip height, the feet are put on the
floor where the file's feet touch it and the joints are kept within the character's limits. The clip is a DeepMimic
.txt file in the character's layout, ready for `skill.clips`.

    python scripts/import_bvh.py --bvh 02_01.bvh --character atlas --map cmu --out clips/atlas_02_01.txt
    python scripts/train.py character=atlas skill.clips=[clips/atlas_02_01.txt]

A BVH carries no loop flag: `--loop` makes the clip wrap (its last frame must then match its first). A malformed
file, an unknown character or map, or a map that does not fit the file is one line on stderr and exit status 1
(`--debug`: the traceback).
"""

from mimic.commands.import_bvh import main

if __name__ == "__main__":
    raise SystemExit(main())
