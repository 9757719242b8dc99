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

from __future__ import annotations

import argparse
from pathlib import Path

from mimic.cli import run_program


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, not argparse's usage block
        raise SystemExit(f"error: {message} (see --help)")


def parser() -> argparse.ArgumentParser:
    ap = _Parser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter,
                 epilog=__doc__.split("\n\n", 1)[1])
    ap.add_argument("--bvh", required=True, type=Path, help="the BVH file")
    ap.add_argument("--character", default="humanoid", help="conf/character/<name>.yaml (default: humanoid)")
    ap.add_argument("--map", required=True, help="conf/bvh/<name>.yaml, or a .yaml file: which BVH joint each body "
                                                 "follows")
    ap.add_argument("--out", required=True, type=Path, help="the clip file to write (.txt)")
    ap.add_argument("--loop", action="store_true", help="the clip wraps (DeepMimic's \"Loop\": \"wrap\")")
    ap.add_argument("--name", help="the clip's name (default: the --out file's stem)")
    return ap


def import_clip(argv: list[str]) -> Path:
    """The program without its exit status: the clip file written; errors raise."""
    args = parser().parse_args(argv)
    if not args.bvh.is_file():  # before torch loads: a typo costs no wait
        raise FileNotFoundError(f"no BVH file {args.bvh}")
    from mimic.authoring.bvh import read_bvh
    from mimic.authoring.bvh_retarget import bvh_map_path, bvh_target, limit_hits, load_bvh_map, retarget_bvh
    from mimic.authoring.retarget import write_clip
    from mimic.envs.character import load_character

    label = str(bvh_map_path(args.map))
    bvh_map = load_bvh_map(args.map)
    character = load_character(args.character)
    motion = read_bvh(args.bvh)
    target = bvh_target(character, bvh_map.feet, label)
    result = retarget_bvh(motion, bvh_map, target, loop=args.loop, name=args.name or args.out.stem, label=label)
    out = write_clip(result.clip, target.layout, args.out)

    contacts, soles = result.contacts, result.sole_height
    print(f"wrote {out}: {motion.num_frames} frames at {1.0 / motion.frame_time:.4g} fps "
          f"({result.clip.duration:.2f} s), {'looping' if args.loop else 'played once'}")
    print(f"  scale {result.leg_ratio:.4g} m per BVH unit (hip heights); contact frames per foot "
          f"{dict(zip(bvh_map.feet, contacts.sum(0).tolist()))}; soles at contact "
          f"{soles[contacts].min():+.3f} .. {soles[contacts].max():+.3f} m, lowest {soles.min():+.3f} m"
          if bool(contacts.any()) else f"  scale {result.leg_ratio:.4g} m per BVH unit; no foot contacts found "
                                       f"(soles kept above the floor, lowest {soles.min():+.3f} m)")
    hits = limit_hits(result.joint_q, target)
    print(f"  frames held at a joint limit: {hits}" if hits else "  no joint reached its limit")
    print(f"train on it: python scripts/train.py character={character.name} skill.clips=[{out}]")
    return out


def main(argv: list[str] | None = None) -> int:
    return run_program(import_clip, argv)
