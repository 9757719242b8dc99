"""Table 2 of DeepMimic, measured: train a list of skills for a wall-clock budget each, then report their NR.

    # train (all runs at once on one device; a run whose directory holds checkpoints is resumed, so a lost machine
    # costs only the iterations since its last checkpoint):
    python scripts/bench_skills.py train --root /tmp/skills --device cuda --num-envs 4096 \\
        --run "walk 600" --run "run 900" --run "backflip_no_rsi 1800 skill=backflip env.rsi=false" \\
        -- train.eval_every=25
    # report: each run's newest checkpoint, deterministic, from the clip start (a non-looping clip for its whole
    # length, a looping one for env.eval_horizon_s), scored under both imitation rewards (paper and
    # deepmimic_release, with env.sync_root_position=true) whatever the run trained with, the release's per-term
    # means, the run's own-reward NR, best NR of its evaluations, samples, wall-clock, the paper's numbers for the
    # humanoid (benchmarks/paper_table2.yaml) beside them, one MP4 per run with the reference as a ghost:
    python scripts/bench_skills.py report --root /tmp/skills --out benchmarks/SKILLS.md --card "NVIDIA H200" \\
        --videos benchmarks/videos
    # pack: metrics, configs, log tails and slim checkpoints (float16 actor and critic) for the trip back from a lent
    # machine, in files of at most --max-mb MiB each (exactly), at most --max-files of them; then, back home, unpack:
    python scripts/bench_skills.py pack --root /tmp/skills --out $OUT --max-mb 15 --max-files 8
    python scripts/bench_skills.py unpack --parts received/skills_* --into runs/skills

A run is ``NAME SECONDS [OVERRIDE ...]``: NAME is the run's directory under --root and, unless an override sets
``skill=``, the skill; SECONDS is its training budget (``train.max_wall_seconds``, which counts across resumes).
Overrides after ``--`` apply to every run. Each run is ``scripts/train.py`` in its own process (log: ROOT/NAME.log).

Each packed part is a .tar.gz of its own (``tar xzf`` reads it); a single file larger than --max-mb goes into a
tarball cut into chunks ``skills_N.tar.gz.001of00K`` ...: ``cat skills_N.tar.gz.* | tar xz`` (or ``unpack``).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from mimic.cli import run_program


def parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    t = sub.add_parser("train", help="train the runs")
    t.add_argument("--root", required=True)
    t.add_argument("--run", action="append", required=True, help="'NAME SECONDS [OVERRIDE ...]' (repeatable)")
    t.add_argument("--device", default="cpu")
    t.add_argument("--num-envs", type=int, default=None)
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--parallel", type=int, default=0, help="runs at once (0: all)")
    t.add_argument("--checkpoint-every", type=int, default=25)
    t.add_argument("--print-every", type=float, default=60.0, help="seconds between progress lines")
    t.add_argument("--no-wait", action="store_true", help="start the runs and return")
    r = sub.add_parser("report", help="evaluate the runs and write the table")
    r.add_argument("--root", required=True)
    r.add_argument("--out", default=None, help="markdown file to write (default: print only)")
    r.add_argument("--device", default="cpu")
    r.add_argument("--eval-episodes", type=int, default=8)
    r.add_argument("--card", default="this machine's CPU")
    r.add_argument("--shared", action="store_true", help="say that the runs shared the device")
    r.add_argument("--videos", default=None, help="folder for one MP4 per run (replay.py)")
    p = sub.add_parser("pack", help="pack results and slim checkpoints for transfer")
    p.add_argument("--root", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--max-mb", type=float, default=15.0, help="the largest file written, in MiB (exact)")
    p.add_argument("--max-files", type=int, default=8, help="refuse to pack into more files than this")
    u = sub.add_parser("unpack", help="unpack the files that pack wrote (chunks rejoined)")
    u.add_argument("--parts", nargs="+", required=True, help="every file pack wrote (skills_*)")
    u.add_argument("--into", required=True, help="folder to unpack the runs into")
    return parser


def _run(argv: list[str]) -> int:
    from mimic.bench.launch import split_overrides

    argv, common = split_overrides(argv)
    args = parser().parse_args(argv)
    if args.command == "train":
        from mimic.bench.launch import Launch, RunSpec, train_runs

        launch = Launch(device=args.device, num_envs=args.num_envs, seed=args.seed,
                        checkpoint_every=args.checkpoint_every, parallel=args.parallel,
                        print_every=args.print_every, wait=not args.no_wait)
        return train_runs([RunSpec.parse(r) for r in args.run], Path(args.root), launch, common)
    if common:
        raise SystemExit(f"overrides after -- are for 'train' only, got {common}")
    if args.command == "report":
        from mimic.bench.skills import write_report

        return write_report(Path(args.root), args.out, device=args.device, episodes=args.eval_episodes,
                            card=args.card, shared=args.shared, videos=args.videos)
    from mimic.bench.pack import pack_runs, unpack_parts

    if args.command == "pack":
        return pack_runs(Path(args.root), Path(args.out), max_mb=args.max_mb, max_files=args.max_files)
    return unpack_parts([Path(p) for p in args.parts], Path(args.into))


def main(argv: list[str] | None = None) -> int:
    return run_program(_run, argv)
