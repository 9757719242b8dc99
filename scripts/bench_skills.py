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

from mimic.commands.bench_skills import main

if __name__ == "__main__":
    raise SystemExit(main())
