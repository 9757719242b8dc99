"""Table 2 of DeepMimic, measured: train a list of skills for a wall-clock budget each, then report their NR.

    # train (all runs at once on one device; a run whose directory holds checkpoints is resumed, so a lost machine
    # costs only the iterations since its last checkpoint):
    python scripts/bench_skills.py train --root /tmp/skills --device cuda --num-envs 4096 \\
        --run "walk 600" --run "run 900" --run "backflip_no_rsi 1800 skill=backflip env.rsi=false" -- train.eval_every=25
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
import copy
import functools
import gzip
import io
import math
import os
import re
import shlex
import subprocess
import sys
import tarfile
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from omegaconf import DictConfig, OmegaConf

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from mimic import CONF_DIR  # noqa: E402
from mimic.algos.checkpoint import CheckpointError, list_checkpoints  # noqa: E402
from mimic.algos.logger import METRICS_FILE, read_metrics  # noqa: E402
from mimic.cli import script_main  # noqa: E402
from mimic.config import run_config  # noqa: E402
from mimic.errors import ConfigError  # noqa: E402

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


# ------------------------------------------------------------------------------------------------ evaluation
# The imitation rewards every run is scored under, whatever it trained with (conf/reward/<name>.yaml), so runs
# trained with different rewards compare on the same yardsticks.
YARDSTICKS = ("paper", "deepmimic_release")
# The released reward's terms, in the order of the report's column.
RELEASE_TERMS = ("pose", "velocity", "end_effector", "root", "com")


def _task_name(saved: Mapping) -> str:
    task = saved.get("task")
    return str(task.get("name", "none")) if isinstance(task, Mapping) else "none"


@functools.cache
def _composed_reward(reward: str, task: str) -> dict:
    from mimic.config import compose_config

    cfg = compose_config(f"reward={reward}", f"task={task}")
    return OmegaConf.to_container(cfg.reward, resolve=True)


def yardstick_reward(reward: str, task: str) -> dict:
    """The reward section of ``reward=<reward>`` with ``task=<task>``'s reward options (a task yaml may set some,
    e.g. the heading frames of conf/task/heading.yaml), as a plain mapping."""
    if not (CONF_DIR / "reward" / f"{reward}.yaml").is_file():
        raise SystemExit(f"no imitation reward '{reward}' (conf/reward/{reward}.yaml)")
    return copy.deepcopy(_composed_reward(reward, task))


def yardstick_config(saved: Mapping, reward: str) -> DictConfig:
    """A run's saved config (plain) scored under ``reward``: its reward section replaced by the yardstick's and the
    reference's horizontal root re-synced at each new cycle of a looping clip, as DeepMimic's release evaluates."""
    plain = copy.deepcopy(dict(saved))
    plain["reward"] = yardstick_reward(reward, _task_name(saved))
    plain["env"] = {**plain.get("env", {}), "sync_root_position": True}
    return run_config(plain)


def trained_reward(saved: Mapping) -> str:
    """The name of the imitation reward a run trained with (conf/reward/<name>.yaml with its task's options), or
    ``custom`` when its reward section is none of them (an override changed a term)."""
    own = OmegaConf.to_container(run_config(saved).reward, resolve=True)
    for path in sorted((CONF_DIR / "reward").glob("*.yaml")):
        if own == OmegaConf.to_container(yardstick_config(saved, path.stem).reward, resolve=True):
            return path.stem
    return "custom"


def _evaluate(cfg: DictConfig, run_dir: Path, device: str, episodes: int, policy=None) -> tuple[dict, object]:
    """(deterministic evaluation of ``cfg``'s env with the run's newest checkpoint, the loaded policy); ``policy``
    reuses an actor already loaded for an env of the same observation and action sizes."""
    from mimic.algos.evaluate import evaluate
    from mimic.algos.policy_io import load_policy
    from mimic.envs.factory import make_env

    cfg.env.device = device
    env = make_env(cfg, num_envs=episodes, eval_mode=True, seed=int(cfg.seed) + 1)
    try:
        policy = policy or load_policy(run_dir, env)
        env.set_seed(int(cfg.seed) + 1)  # as the trainer evaluates
        result = evaluate(policy.actor, env)
        result.update(iteration=policy.iteration, samples=policy.samples, skill=str(cfg.skill.name),
                      character=str(cfg.character.name), horizon=env.eval_horizon_steps)
    finally:
        env.close()
    return result, policy


def evaluate_run(run_dir: Path, device: str, episodes: int) -> dict:
    """Deterministic evaluation of the newest valid checkpoint under the run's own config, as the trainer
    evaluates (same env seed)."""
    from mimic.algos.policy_io import saved_config

    return _evaluate(saved_config(run_dir), run_dir, device, episodes)[0]


def evaluate_yardsticks(run_dir: Path, saved: Mapping, device: str, episodes: int) -> dict[str, dict | str]:
    """Yardstick name -> the newest checkpoint's evaluation under it (one env build each; ``saved``: the run's
    saved config), or why it could not be scored (a yardstick that does not fit the character)."""
    results: dict[str, dict | str] = {}
    policy = None
    for reward in YARDSTICKS:
        try:
            results[reward], policy = _evaluate(yardstick_config(saved, reward), run_dir, device, episodes, policy)
        except ConfigError as exc:
            results[reward] = str(exc)
    return results


# ------------------------------------------------------------------------------------------------ report
def first_reaching(rows: list[dict], target: float) -> float | None:
    for r in rows:
        if r.get("eval_nr", -1.0) >= target:
            return r["samples"]
    return None


def load_paper_table(path: Path = PAPER_TABLE) -> dict:
    """Table 2 as ``{character: {skill: {nr, samples_m}}}`` (benchmarks/paper_table2.yaml)."""
    table = yaml.safe_load(path.read_text()) or {}
    for character, skills in table.items():
        if not isinstance(skills, Mapping) or not all(isinstance(row, Mapping) and {"nr", "samples_m"} <= set(row)
                                                      for row in skills.values()):
            raise SystemExit(f"{path}: '{character}' must map skill -> {{nr: ..., samples_m: ...}}")
    return table


def paper_row(paper: Mapping, character: str, skill: str, task: str = "none") -> dict:
    """Table 2's numbers (``nr``, ``samples_m``) for ``skill`` of ``character``; empty where the paper has none:
    its table is the humanoid's only, and of pure imitation (a task's reward is not in its NR)."""
    if task != "none":
        return {}
    return dict((paper.get(character) or {}).get(skill) or {})


def _nr_cell(result: Mapping | None) -> str:
    if not result:
        return "-"
    length = result.get("episode_length", math.nan)
    return f"{result['nr']:.3f}" + ("" if math.isnan(length) else f" ({length:.0f})")


def terms_cell(result: Mapping | str | None) -> str:
    """Mean per step of each of :data:`RELEASE_TERMS` ("-" for a term the evaluation did not report)."""
    if not isinstance(result, Mapping):
        return "-"
    values = [result.get(f"reward_{term}", math.nan) for term in RELEASE_TERMS]
    return " / ".join("-" if math.isnan(v) else f"{v:.2f}" for v in values)


def own_reward_result(run_dir: Path, rows: list[dict], device: str, episodes: int) -> dict:
    """The run's NR under its own reward (``nr``, ``episode_length``, ``samples``): its last evaluation in
    training (metrics.csv), else the newest checkpoint evaluated."""
    evals = [r for r in rows if not math.isnan(r.get("eval_nr", math.nan))]
    if evals:
        last = evals[-1]
        return {"nr": last["eval_nr"], "episode_length": last.get("eval_episode_length", math.nan),
                "samples": last["samples"]}
    return evaluate_run(run_dir, device, episodes)


def own_cell(own: Mapping, checkpoint_samples: float) -> str:
    """The own-reward NR cell; an evaluation older than the newest checkpoint says its samples."""
    older = own["samples"] != checkpoint_samples
    return _nr_cell(own) + (f" at {own['samples'] / 1e6:.1f}M" if older else "")


def render_video(run_dir: Path, out: Path, device: str) -> str:
    """An MP4 of the run's newest checkpoint (replay.py, the reference as a ghost); its table cell."""
    script_main("replay")([f"run={run_dir}", f"out={out}", f"device={device}"])
    return f"`{out}`"


REPORT_COLUMNS = ("run", "character", "skill", "task", "trained with", "samples", "training wall-clock",
                  "horizon (steps)", "NR, own reward", "NR, paper", "NR, deepmimic_release",
                  "release terms: " + " / ".join(RELEASE_TERMS), "best own eval NR (at samples)",
                  "samples to the paper's NR", "paper NR", "paper samples", "video")


def _yardstick_cells(scored: Mapping[str, dict | str]) -> list[str]:
    """NR under each yardstick (the release's in bold: the number Table 2 compares with) and the release's terms."""
    paper, release = (r if isinstance(r, Mapping) else None for r in (scored["paper"], scored["deepmimic_release"]))
    return [_nr_cell(paper), f"**{_nr_cell(release)}**" if release else "-", terms_cell(release)]


def _paper_cells(ref: Mapping, rows: list[dict]) -> list[str]:
    """Best evaluation in training, the samples it first took to reach the paper's NR, the paper's NR and
    samples ("-" where the paper has no row)."""
    evals = [r for r in rows if not math.isnan(r.get("eval_nr", math.nan))]
    best = max(evals, key=lambda r: r["eval_nr"]) if evals else None
    reach = first_reaching(evals, ref["nr"]) if ref else None
    return [f"{best['eval_nr']:.3f} ({best['samples'] / 1e6:.1f}M)" if best else "-",
            f"{reach / 1e6:.1f}M" if reach is not None else ("not reached" if ref and evals else "-"),
            str(ref.get("nr", "-")), f"{ref['samples_m']}M" if ref else "-"]


def report_row(run_dir: Path, args, paper: Mapping) -> str | None:
    """The table row of one run (None: no valid checkpoint, said on stdout)."""
    from mimic.algos.policy_io import load_run_state

    try:
        state = load_run_state(run_dir)[1]
        scored = evaluate_yardsticks(run_dir, state["config"], args.device, args.eval_episodes)
    except CheckpointError as exc:
        print(f"{run_dir.name}: {exc}", flush=True)
        return None
    for reward, result in scored.items():
        if isinstance(result, str):
            print(f"{run_dir.name}: not scored under {reward}: {result}", flush=True)
    saved, rows = state["config"], _rows(run_dir)
    cfg, task = run_config(saved), _task_name(saved)
    character, skill = str(cfg.character.name), str(cfg.skill.name)
    horizon = next((str(r["horizon"]) for r in scored.values() if isinstance(r, Mapping)), "-")
    wall = rows[-1]["wall_s"] if rows else math.nan
    video = ""
    if args.videos:
        video = render_video(run_dir, Path(args.videos) / f"skill_{run_dir.name}.mp4", args.device)
    own = own_reward_result(run_dir, rows, args.device, args.eval_episodes)
    cells = [run_dir.name, character, skill, task, trained_reward(saved), f"{state['samples'] / 1e6:.1f}M",
             f"{wall / 60:.1f} min", horizon, own_cell(own, state["samples"]), *_yardstick_cells(scored),
             *_paper_cells(paper_row(paper, character, skill, task), rows), video]
    return "| " + " | ".join(cells) + " |"


def report_header(args, runs: int) -> list[str]:
    shared = f", {runs} runs sharing it" if args.shared else ""
    text = (
        f"Measured by `scripts/bench_skills.py report`: trained on {args.card}{shared}; the newest checkpoint of each "
        f"run evaluated on {args.device}, deterministic, {args.eval_episodes} episodes from the clip start. "
        "NR (episode steps of the horizon) under both imitation rewards, `paper` and `deepmimic_release` "
        "(conf/reward/), whatever the run trained with, each with the run's task's reward options, and with "
        "`env.sync_root_position=true` (DeepMimic's released evaluation: the reference's horizontal root re-synced "
        "to the character at each new cycle of a looping clip); a task run's NR includes its task reward. "
        "NR, own reward: the run's last evaluation in training, under its own config (at its samples, where older "
        "than the checkpoint; without one: the newest checkpoint evaluated so). Release terms: the mean per step of each term of the `deepmimic_release` "
        f"evaluation, {' / '.join(RELEASE_TERMS)}. Best eval NR and samples to the paper's NR: the evaluations in "
        "training. Paper: Table 2 (benchmarks/paper_table2.yaml), the humanoid's pure imitation only. "
        "'-' under a reward: it does not fit the character.")
    return [text, ""]


def cmd_report(args) -> int:
    root = Path(args.root)
    runs = find_runs(root)
    if not runs:
        raise SystemExit(f"no runs (*/{METRICS_FILE}) under {root}")
    paper = load_paper_table()
    lines = ["| " + " | ".join(REPORT_COLUMNS) + " |", "|" + "---|" * len(REPORT_COLUMNS)]
    for run_dir in runs:
        row = report_row(run_dir, args, paper)
        if row is not None:
            lines.append(row)
            print(row, flush=True)
    write_table(args.out, report_header(args, len(runs)) + lines)
    return 0


def write_table(out: str | None, lines: list[str]) -> None:
    """The markdown ``lines`` to the file ``out`` (None: nowhere; they were printed)."""
    if out:
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        Path(out).write_text("\n".join(lines) + "\n")
        print(f"wrote {out}")


# ------------------------------------------------------------------------------------------------ pack / unpack
# Each part is a valid .tar.gz on its own (so a lost part loses only its own files) whose size is known exactly
# before it is written: every tar member is gzip-compressed as its own gzip member, and concatenated gzip members
# are one gzip stream to every reader (gzip -d, tar xz, Python's tarfile), so a part's size is the sum of its
# members' compressed sizes. A member larger than the limit alone goes into a tarball of its own, cut into byte
# chunks NAME.tar.gz.001of003 ... that `cat` rejoins in name order.
PART_PREFIX = "skills"
_TAR_END = gzip.compress(b"\0" * (2 * tarfile.BLOCKSIZE), mtime=0)  # a tar archive ends with two zero blocks
_CHUNK = re.compile(r"^(?P<stem>.+\.tar\.gz)\.(?P<k>\d{3})of(?P<n>\d{3})$")


def gz_member(name: str, data: bytes, mtime: float) -> bytes:
    """One file as a gzip-compressed tar member (header, data, padding to the tar block size)."""
    info = tarfile.TarInfo(name)
    info.size, info.mtime, info.mode = len(data), int(mtime), 0o644
    block = info.tobuf(tarfile.GNU_FORMAT) + data + b"\0" * (-len(data) % tarfile.BLOCKSIZE)
    return gzip.compress(block, compresslevel=6, mtime=0)


def plan_parts(members: list[bytes], limit: int) -> list[list[int]]:
    """Members (their indices, in order) of each part: a part closes before the next member would take it over
    ``limit`` bytes; a member too large for any part is a part alone (written in chunks)."""
    parts: list[list[int]] = []
    size = limit + 1  # no part open
    for i, blob in enumerate(members):
        if size + len(blob) > limit:
            parts.append([])
            size = len(_TAR_END)
        parts[-1].append(i)
        size += len(blob)
    return parts


def part_files(parts: list[list[int]], members: list[bytes], limit: int) -> list[tuple[str, bytes]]:
    """(file name, content) of every file the parts take: one .tar.gz per part, or a part's chunks."""
    files = []
    for number, indices in enumerate(parts, start=1):
        name = f"{PART_PREFIX}_{number}.tar.gz"
        data = b"".join(members[i] for i in indices) + _TAR_END
        if len(data) <= limit:
            files.append((name, data))
            continue
        chunks = [data[k:k + limit] for k in range(0, len(data), limit)]
        files.extend((f"{name}.{k:03d}of{len(chunks):03d}", c) for k, c in enumerate(chunks, start=1))
    return files


def run_files(root: Path, run_dir: Path) -> list[tuple[str, bytes, float]]:
    """(name in the archive, content, mtime) of what travels back of one run: metrics, config, the log's tail and
    a slim checkpoint (actor and critic, float16 weights) of its newest checkpoint."""
    n = run_dir.name
    out = [(f"{n}/{f}", (run_dir / f).read_bytes(), (run_dir / f).stat().st_mtime)
           for f in (METRICS_FILE, "config.yaml") if (run_dir / f).exists()]
    log = root / f"{n}.log"
    if log.exists():
        # The progress bar's carriage-return lines are most of a log; keep the rest.
        kept = [ln for ln in log.read_text(errors="replace").splitlines() if "\r" not in ln and "it/s" not in ln]
        out.append((f"{n}.log", "\n".join(kept[-200:]).encode(), log.stat().st_mtime))
    ckpts = list_checkpoints(run_dir)
    if ckpts:
        out.append((f"{n}/checkpoints/{ckpts[-1].name}", slim_checkpoint(ckpts[-1]), ckpts[-1].stat().st_mtime))
    return out


def slim_checkpoint(path: Path) -> bytes:
    from mimic.algos.checkpoint import load_checkpoint, slim_checkpoint_bytes

    return slim_checkpoint_bytes(load_checkpoint(path, map_location="cpu"))


def cmd_pack(args) -> int:
    root, out = Path(args.root), Path(args.out)
    runs = find_runs(root)
    if not runs:
        raise SystemExit(f"no runs (*/{METRICS_FILE}) under {root}")
    limit = int(args.max_mb * 2**20)
    if limit <= len(_TAR_END):
        raise SystemExit(f"--max-mb {args.max_mb}: too small for any tarball")
    members = [gz_member(name, data, mtime) for run_dir in runs for name, data, mtime in run_files(root, run_dir)]
    files = part_files(plan_parts(members, limit), members, limit)
    if len(files) > args.max_files:
        total = sum(len(data) for _, data in files) / 2**20
        raise SystemExit(f"packing {len(runs)} runs ({total:.1f} MiB compressed) needs {len(files)} files of at most "
                         f"{args.max_mb:g} MiB, more than --max-files {args.max_files}: raise --max-mb or pack a --root "
                         "with fewer runs")
    stale = sorted(out.glob(f"{PART_PREFIX}_*"))
    if stale:  # their parts would mix with these when unpacked together
        raise SystemExit(f"{out} already holds packed parts ({stale[0].name} ...): pack into an empty --out")
    out.mkdir(parents=True, exist_ok=True)
    for name, data in files:
        (out / name).write_bytes(data)
        print(f"{out / name}  {len(data) / 2**20:.3f} MiB")
    print(f"packed {len(runs)} runs into {len(files)} file(s) under {out} (each <= {args.max_mb:g} MiB); unpack: "
          f"python scripts/bench_skills.py unpack --parts {out}/{PART_PREFIX}_* --into DIR")
    return 0


def archives(parts: list[Path]) -> list[tuple[str, bytes]]:
    """(name, tar.gz content) of each archive among ``parts``: a .tar.gz as it is, chunks joined in order (all of
    them must be there)."""
    whole, chunks = [], {}
    for path in parts:
        match = _CHUNK.match(path.name)
        if match:
            chunks.setdefault(str(path.parent / match["stem"]), {})[int(match["k"])] = (int(match["n"]), path)
        elif path.name.endswith(".tar.gz"):
            whole.append((str(path), path.read_bytes()))
        else:
            raise SystemExit(f"{path}: not a part that pack writes (*.tar.gz or *.tar.gz.NNNofNNN)")
    for stem, found in sorted(chunks.items()):
        count = next(iter(found.values()))[0]
        if sorted(found) != list(range(1, count + 1)):
            missing = sorted(set(range(1, count + 1)) - set(found))
            raise SystemExit(f"{stem}: chunks {missing} of {count} are missing")
        whole.append((stem, b"".join(found[k][1].read_bytes() for k in range(1, count + 1))))
    return sorted(whole)


def cmd_unpack(args) -> int:
    into = Path(args.into)
    into.mkdir(parents=True, exist_ok=True)
    for name, data in archives([Path(p) for p in args.parts]):
        try:
            with tarfile.open(fileobj=io.BytesIO(data), mode="r:gz") as tar:
                tar.extractall(into, filter="data")  # refuses absolute paths and links out of ``into``
        except (tarfile.TarError, OSError, EOFError) as exc:
            raise SystemExit(f"{name}: not a readable tarball ({exc})") from None
        print(f"unpacked {name} into {into}")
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
    p.add_argument("--max-mb", type=float, default=15.0, help="the largest file written, in MiB (exact)")
    p.add_argument("--max-files", type=int, default=8, help="refuse to pack into more files than this")
    u = sub.add_parser("unpack", help="unpack the files that pack wrote (chunks rejoined)")
    u.add_argument("--parts", nargs="+", required=True, help="every file pack wrote (skills_*)")
    u.add_argument("--into", required=True, help="folder to unpack the runs into")
    args = parser.parse_args(argv)
    if args.command == "train":
        return cmd_train(args, common)
    if common:
        raise SystemExit(f"overrides after -- are for 'train' only, got {common}")
    return {"report": cmd_report, "pack": cmd_pack, "unpack": cmd_unpack}[args.command](args)


if __name__ == "__main__":
    sys.exit(main())
