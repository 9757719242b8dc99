"""Benchmark machinery that several bench programs share (mimic/commands/bench_*.py are the programs).

* :mod:`mimic.bench.runs` — the run directories under a bench's root: finding them, their metrics, evaluating and
  filming their newest checkpoint, writing a markdown table.
* :mod:`mimic.bench.launch` — training a list of runs, each ``scripts/train.py`` in its own process.
* :mod:`mimic.bench.skills` — Table 2's report: every run scored under both imitation rewards, the paper beside it.
* :mod:`mimic.bench.pack` — results packed for the trip back from a lent machine, in files of a bounded size.
"""
