"""Table 2 of DeepMimic, measured: train a list of skills for a wall-clock budget each, then report their NR.

    # train (all runs at once on one device; a run whose directory holds checkpoints is resumed, so a lost machine
    # costs only the iterations since its last checkpoint):
    python scripts/bench_skills.py train --root /tmp/skills --device cuda --num-envs 4096 \\
        --run "walk 600" --run "run 900" --run "backflip_no_rsi 1800 skill=backflip env.rsi=false" -- train.eval_every=25
    # report: deterministic NR of each run's newest checkpoint (from the clip start: a non-looping clip for its whole
    # length, a looping one for env.eval_horizon_s), best NR of its evaluations, samples, wall-clock, the paper's
    # numbers (benchmarks/paper_table2.yaml) beside them, one MP4 per run with the reference as a ghost:
    python scripts/bench_skills.py report --root /tmp/skills --out benchmarks/SKILLS.md --card "NVIDIA H200" \\
        --videos benchmarks/videos
    # pack: metrics, configs, log tails and slim checkpoints (actor only, float16 weights) for the trip back from a
    # lent machine, in tarballs of at most --max-mb each:
    python scripts/bench_skills.py pack --root /tmp/skills --out $OUT

A run is ``NAME SECONDS [OVERRIDE ...]``: NAME is the run's directory under --root and, unless an override sets
``skill=``, the skill; SECONDS is its training budget (``train.max_wall_seconds``, which counts across resumes).
Overrides after ``--`` apply to every run. Each run is ``scripts/train.py`` in its own process (log: ROOT/NAME.log).
"""

from __future__ import annotations

import argparse
import io
import math
import os
import shlex
import subprocess
import sys
import tarfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from mimic.algos.checkpoint import CheckpointError, list_checkpoints  # noqa: E402
from mimic.algos.logger import METRICS_FILE, read_metrics  # noqa: E402
from mimic.cli import script_main  # noqa: E402

PAPER_TABLE = ROOT / "benchmarks" / "paper_table2.yaml"


@dataclass
class RunSpec:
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
    def parse(cls, text: str) -> "RunSpec":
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


def train_command(spec: RunSpec, root: Path, args, common: list[str]) -> list[str]:
    run_dir = root / spec.name
    cmd = [sys.executable, str(ROOT / "scripts" / "train.py"),
           f"skill={spec.skill}", f"run_dir={run_dir}", f"hydra.run.dir={run_dir}/hydra",
           f"train.max_wall_seconds={spec.seconds}", f"env.device={args.device}",
           f"train.checkpoint_every={args.checkpoint_every}", f"seed={args.seed}"]
    if args.num_envs:
        cmd.append(f"env.num_envs={args.num_envs}")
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


def cmd_train(args, common: list[str]) -> int:
    root = Path(args.root)
    root.mkdir(parents=True, exist_ok=True)
    specs = [RunSpec.parse(r) for r in args.run]
    if len({s.name for s in specs}) != len(specs):
        raise SystemExit("run names must be unique")
    pending = list(specs)
    running: dict[str, subprocess.Popen] = {}
    codes: dict[str, int] = {}
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    env.setdefault("OMP_NUM_THREADS", "1")
    last_print = 0.0
    while pending or running:
        while pending and len(running) < (args.parallel or len(specs)):
            spec = pending.pop(0)
            if trained_seconds(root / spec.name) >= spec.seconds:  # train.py refuses a budget already reached
                print(f"{spec.name}: already trained for its {spec.seconds:g} s", flush=True)
                codes[spec.name] = 0
                continue
            cmd = train_command(spec, root, args, common)
            log = open(root / f"{spec.name}.log", "a")
            log.write(f"\n# {time.strftime('%Y-%m-%d %H:%M:%S')} {shlex.join(cmd)}\n")
            log.flush()
            running[spec.name] = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env,
                                                  stdin=subprocess.DEVNULL, cwd=ROOT)
            print(f"started {spec.name}: {shlex.join(cmd[1:])}", flush=True)
        if args.no_wait:
            print(f"{len(running)} runs started; logs in {root}", flush=True)
            return 0
        time.sleep(5)
        for name, proc in list(running.items()):
            if proc.poll() is not None:
                codes[name] = proc.returncode
                del running[name]
                print(f"{name} exited with {proc.returncode}", flush=True)
        if time.monotonic() - last_print > args.print_every:
            last_print = time.monotonic()
            for spec in specs:
                print(progress_line(spec.name, root / spec.name), flush=True)
    failed = {n: c for n, c in codes.items() if c != 0}
    if failed:
        print(f"failed runs: {failed} (see their logs in {root})", flush=True)
    return 1 if failed else 0


def progress_line(name: str, run_dir: Path) -> str:
    rows = _rows(run_dir)
    if not rows:
        return f"{name:>18}: no metrics yet"
    row = rows[-1]
    nr = [r.get("eval_nr") for r in rows if not math.isnan(r.get("eval_nr", math.nan))]
    return (f"{name:>18}: it {int(row['iteration'])} samples {row['samples'] / 1e6:.1f}M wall {row['wall_s']:.0f}s "
            f"{row['samples_per_s']:.0f}/s reward {row['reward_mean']:.3f} ep_len {row['episode_length_mean']:.1f} "
            f"NR last {nr[-1] if nr else math.nan:.3f} best {max(nr) if nr else math.nan:.3f}")


def _rows(run_dir: Path) -> list[dict]:
    try:
        return read_metrics(run_dir / METRICS_FILE)
    except (OSError, ValueError):
        return []


def find_runs(root: Path) -> list[Path]:
    return sorted(p.parent for p in root.glob(f"*/{METRICS_FILE}"))


def evaluate_run(run_dir: Path, device: str, episodes: int) -> dict:
    """Deterministic evaluation of the newest valid checkpoint, as the trainer evaluates (same env seed)."""
    from mimic.algos.evaluate import evaluate
    from mimic.algos.policy_io import load_policy, saved_config
    from mimic.envs.factory import make_env

    cfg = saved_config(run_dir)
    cfg.env.device = device
    env = make_env(cfg, num_envs=episodes, eval_mode=True, seed=int(cfg.seed) + 1)
    try:
        policy = load_policy(run_dir, env)
        env.set_seed(int(cfg.seed) + 1)
        result = evaluate(policy.actor, env)
        result.update(iteration=policy.iteration, samples=policy.samples, skill=str(cfg.skill.name),
                      horizon=env.eval_horizon_steps)
    finally:
        env.close()
    return result


def first_reaching(rows: list[dict], target: float) -> float | None:
    for r in rows:
        if r.get("eval_nr", -1.0) >= target:
            return r["samples"]
    return None


def cmd_report(args) -> int:
    root = Path(args.root)
    runs = find_runs(root)
    if not runs:
        raise SystemExit(f"no runs (*/{METRICS_FILE}) under {root}")
    paper = yaml.safe_load(PAPER_TABLE.read_text())
    lines = [
        "| run | skill | samples | training wall-clock | final NR (episode steps / horizon) | best eval NR (at samples) "
        "| samples to the paper's NR | paper NR | paper samples | video |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for run_dir in runs:
        rows = _rows(run_dir)
        evals = [r for r in rows if not math.isnan(r.get("eval_nr", math.nan))]
        try:
            final = evaluate_run(run_dir, args.device, args.eval_episodes)
        except CheckpointError as exc:
            print(f"{run_dir.name}: {exc}", flush=True)
            continue
        skill = final["skill"]
        ref = paper.get(skill, {})
        best = max(evals, key=lambda r: r["eval_nr"]) if evals else None
        reach = first_reaching(evals, ref["nr"]) if ref else None
        video = ""
        if args.videos:
            out = Path(args.videos) / f"skill_{run_dir.name}.mp4"
            script_main("replay")([f"run={run_dir}", f"out={out}", f"device={args.device}"])
            video = f"`{out}`"
        wall = rows[-1]["wall_s"] if rows else math.nan
        best_cell = f"{best['eval_nr']:.3f} ({best['samples'] / 1e6:.1f}M)" if best else "-"
        reach_cell = f"{reach / 1e6:.1f}M" if reach is not None else ("not reached" if ref and evals else "-")
        paper_samples = f"{ref['samples_m']}M" if ref else "-"
        lines.append(
            f"| {run_dir.name} | {skill} | {final['samples'] / 1e6:.1f}M | {wall / 60:.1f} min "
            f"| **{final['nr']:.3f}** ({final['episode_length']:.0f} / {final['horizon']}) | {best_cell} "
            f"| {reach_cell} | {ref.get('nr', '-')} | {paper_samples} | {video} |"
        )
        print(lines[-1], flush=True)
    header = [f"Measured by `scripts/bench_skills.py` on {args.card}" + (f", {len(runs)} runs sharing it" if
              args.shared else "") + f"; final NR: the newest checkpoint, deterministic, {args.eval_episodes} "
              "episodes from the clip start.", ""]
    write_table(args.out, header + lines)
    return 0


def write_table(out: str | None, lines: list[str]) -> None:
    """The markdown ``lines`` to the file ``out`` (None: nowhere; they were printed)."""
    if out:
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        Path(out).write_text("\n".join(lines) + "\n")
        print(f"wrote {out}")


def slim_checkpoint(path: Path) -> bytes:
    """What replay, export and the composite policy need (actor, critic, config, counters), float weights as float16
    (checksummed); the optimizer state is dropped, so a slim checkpoint replays but does not resume."""
    import torch

    from mimic.algos.checkpoint import checkpoint_bytes, load_checkpoint

    state = load_checkpoint(path, map_location="cpu")
    def half(weights: dict) -> dict:
        return {k: (v.half() if v.dtype == torch.float32 and v.dim() >= 2 else v) for k, v in weights.items()}

    slim = {k: state[k] for k in ("format_version", "iteration", "samples", "rng", "config") if k in state}
    slim.update(actor=half(state["actor"]), critic=half(state.get("critic", {})), optimizer={})
    return checkpoint_bytes(slim)


def cmd_pack(args) -> int:
    root, out = Path(args.root), Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    limit = args.max_mb * 2**20
    part, size, tar = 0, 0, None

    def add(name: str, data: bytes):
        nonlocal part, size, tar
        if tar is None or size + len(data) > limit:
            if tar is not None:
                tar.close()
            part += 1
            size = 0
            tar = tarfile.open(out / f"skills_{part}.tar.gz", "w:gz")
        info = tarfile.TarInfo(name)
        info.size = len(data)
        tar.addfile(info, io.BytesIO(data))
        size += len(data) // 2  # gzip of float16 weights and CSVs roughly halves them

    for run_dir in find_runs(root):
        n = run_dir.name
        for f in (METRICS_FILE, "config.yaml"):
            if (run_dir / f).exists():
                add(f"{n}/{f}", (run_dir / f).read_bytes())
        log = root / f"{n}.log"
        if log.exists():
            # The progress bar's carriage-return lines are most of a log; keep the rest.
            kept = [ln for ln in log.read_text(errors="replace").splitlines() if "\r" not in ln and "it/s" not in ln]
            add(f"{n}.log", "\n".join(kept[-200:]).encode())
        ckpts = list_checkpoints(run_dir)
        if ckpts:
            add(f"{n}/checkpoints/{ckpts[-1].name}", slim_checkpoint(ckpts[-1]))
    if tar is not None:
        tar.close()
    print(f"packed {len(find_runs(root))} runs into {part} part(s) under {out}")
    return 0


def split_overrides(argv=None) -> tuple[list[str], list[str]]:
    """(the script's own arguments, the train.py overrides after ``--``) of ``argv`` (None: the command line)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if "--" not in argv:
        return argv, []
    i = argv.index("--")
    return argv[:i], argv[i + 1:]


def main(argv=None) -> int:
    argv, common = split_overrides(argv)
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
    p.add_argument("--max-mb", type=float, default=15.0)
    args = parser.parse_args(argv)
    if args.command == "train":
        return cmd_train(args, common)
    if common:
        raise SystemExit(f"overrides after -- are for 'train' only, got {common}")
    return cmd_report(args) if args.command == "report" else cmd_pack(args)


if __name__ == "__main__":
    sys.exit(main())
