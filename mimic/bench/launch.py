"""Training a bench's runs: each run is ``scripts/train.py`` in its own process, all at once (or a few at a time)
on one device, with progress lines while they train. A run whose directory holds checkpoints resumes, so a lost
machine costs only the iterations since its last checkpoint; a run already trained for its budget is skipped."""

from __future__ import annotations

import math
import os
import shlex
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from mimic import PROJECT_ROOT
from mimic.algos.checkpoint import CheckpointError, list_checkpoints
from mimic.bench.runs import run_metrics

__all__ = ["Launch", "RunSpec", "progress_line", "split_overrides", "train_command", "train_runs", "trained_seconds"]

TRAIN_SCRIPT = PROJECT_ROOT / "scripts" / "train.py"


@dataclass
class RunSpec:
    """One run of a bench: ``NAME SECONDS [OVERRIDE ...]``. NAME is the run's directory under the bench's root and,
    unless an override sets ``skill=``, the skill; SECONDS its training budget (``train.max_wall_seconds``, which
    counts across resumes)."""

    name: str
    seconds: float
    overrides: list[str] = field(default_factory=list)

    @property
    def skill(self) -> str:
        for o in self.overrides:
            if o.startswith("skill="):
                return o.split("=", 1)[1]
        return self.name

    @classmethod
    def parse(cls, text: str) -> RunSpec:
        parts = shlex.split(text)
        if len(parts) < 2:
            raise SystemExit(f"--run {text!r}: expected 'NAME SECONDS [OVERRIDE ...]'")
        try:
            seconds = float(parts[1])
        except ValueError:
            raise SystemExit(f"--run {text!r}: SECONDS must be a number, got {parts[1]!r}") from None
        if seconds <= 0 or "/" in parts[0]:
            raise SystemExit(f"--run {text!r}: NAME must be a plain name and SECONDS > 0")
        return cls(parts[0], seconds, parts[2:])


@dataclass
class Launch:
    """How every run of a bench is started and watched."""

    device: str = "cpu"
    num_envs: int | None = None  # None: the config's
    seed: int = 0
    checkpoint_every: int = 25
    parallel: int = 0  # runs at once (0: all)
    print_every: float = 60.0  # seconds between progress lines
    wait: bool = True  # False: start the runs and return


def train_command(spec: RunSpec, root: Path, launch: Launch, common: list[str]) -> list[str]:
    """The command line of one run: its directory, budget and ``launch``'s settings, ``resume=`` when its directory
    holds checkpoints, then ``common`` (every run's overrides) and the run's own."""
    run_dir = root / spec.name
    cmd = [sys.executable, str(TRAIN_SCRIPT),
           f"skill={spec.skill}", f"run_dir={run_dir}", f"hydra.run.dir={run_dir}/hydra",
           f"train.max_wall_seconds={spec.seconds}", f"env.device={launch.device}",
           f"train.checkpoint_every={launch.checkpoint_every}", f"seed={launch.seed}"]
    if launch.num_envs:
        cmd.append(f"env.num_envs={launch.num_envs}")
    if list_checkpoints(run_dir):
        cmd.append(f"resume={run_dir}")
    # The run's own overrides last, so they win over the common ones (Hydra keeps the last of repeated keys).
    return cmd + common + [o for o in spec.overrides if not o.startswith("skill=")]


def trained_seconds(run_dir: Path) -> float:
    """Training seconds in the run's newest valid checkpoint (0 without one)."""
    if not list_checkpoints(run_dir):
        return 0.0
    from mimic.algos.checkpoint import load_latest

    try:
        return float(load_latest(run_dir, map_location="cpu")[1].get("wall_time", 0.0))
    except CheckpointError:
        return 0.0


def train_runs(specs: list[RunSpec], root: Path, launch: Launch, common: list[str]) -> int:
    """Train every run of ``specs`` under ``root`` (log: ROOT/NAME.log), printing progress; 0 when all of them
    exited cleanly (or, with ``launch.wait`` off, once they are started), else 1."""
    root = Path(root)
    root.mkdir(parents=True, exist_ok=True)
    if len({s.name for s in specs}) != len(specs):
        raise SystemExit("run names must be unique")
    pending = list(specs)
    running: dict[str, subprocess.Popen] = {}
    codes: dict[str, int] = {}
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    env.setdefault("OMP_NUM_THREADS", "1")
    last_print = 0.0
    while pending or running:
        while pending and len(running) < (launch.parallel or len(specs)):
            spec = pending.pop(0)
            if trained_seconds(root / spec.name) >= spec.seconds:  # train.py refuses a budget already reached
                print(f"{spec.name}: already trained for its {spec.seconds:g} s", flush=True)
                codes[spec.name] = 0
                continue
            cmd = train_command(spec, root, launch, common)
            log = open(root / f"{spec.name}.log", "a")
            log.write(f"\n# {time.strftime('%Y-%m-%d %H:%M:%S')} {shlex.join(cmd)}\n")
            log.flush()
            running[spec.name] = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env,
                                                  stdin=subprocess.DEVNULL, cwd=PROJECT_ROOT)
            print(f"started {spec.name}: {shlex.join(cmd[1:])}", flush=True)
        if not launch.wait:
            print(f"{len(running)} runs started; logs in {root}", flush=True)
            return 0
        time.sleep(5)
        for name, proc in list(running.items()):
            if proc.poll() is not None:
                codes[name] = proc.returncode
                del running[name]
                print(f"{name} exited with {proc.returncode}", flush=True)
        if time.monotonic() - last_print > launch.print_every:
            last_print = time.monotonic()
            for spec in specs:
                print(progress_line(spec.name, root / spec.name), flush=True)
    failed = {n: c for n, c in codes.items() if c != 0}
    if failed:
        print(f"failed runs: {failed} (see their logs in {root})", flush=True)
    return 1 if failed else 0


def progress_line(name: str, run_dir: Path) -> str:
    """One line of a run's progress: iteration, samples, wall-clock, rate, reward, episode length, last and best
    evaluation NR."""
    rows = run_metrics(run_dir)
    if not rows:
        return f"{name:>18}: no metrics yet"
    row = rows[-1]
    nr = [r.get("eval_nr") for r in rows if not math.isnan(r.get("eval_nr", math.nan))]
    return (f"{name:>18}: it {int(row['iteration'])} samples {row['samples'] / 1e6:.1f}M wall {row['wall_s']:.0f}s "
            f"{row['samples_per_s']:.0f}/s reward {row['reward_mean']:.3f} ep_len {row['episode_length_mean']:.1f} "
            f"NR last {nr[-1] if nr else math.nan:.3f} best {max(nr) if nr else math.nan:.3f}")


def split_overrides(argv: list[str]) -> tuple[list[str], list[str]]:
    """(a bench program's own arguments, the train.py overrides after ``--``) of ``argv``."""
    argv = list(argv)
    if "--" not in argv:
        return argv, []
    i = argv.index("--")
    return argv[:i], argv[i + 1:]
