"""Same seed, same curve: train a few iterations at a fixed seed and write every per-iteration number that does
not depend on the clock; compare two such curves to tell whether a change kept training bit for bit.

    python scripts/bench_curve.py --out /tmp/curve_before.csv                      # humanoid walk, CPU defaults
    python scripts/bench_curve.py --out /tmp/curve_after.csv --compare /tmp/curve_before.csv
    python scripts/bench_curve.py --iterations 20 --out a.csv -- skill=backflip env.num_envs=64

Run both on the same machine (different CPUs round differently): a refactor that claims to change no behaviour
must print IDENTICAL; otherwise it prints the first iteration and metric that differ and by how much.
"""

from mimic.commands.bench_curve import main

if __name__ == "__main__":
    raise SystemExit(main())
