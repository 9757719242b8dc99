"""Table 2 of DeepMimic, reported: each run's newest checkpoint evaluated deterministically from the clip start (a
non-looping clip for its whole length, a looping one for ``env.eval_horizon_s``) and scored under both imitation
rewards (``paper`` and ``deepmimic_release``, with the root re-synced at each cycle, as the release evaluates)
whatever the run trained with; the release's per-term means, the run's own-reward NR, its best evaluation in
training, samples, wall-clock, and the paper's numbers for the humanoid (benchmarks/paper_table2.yaml) beside them."""

from __future__ import annotations

import copy
import functools
import math
from collections.abc import Mapping
from pathlib import Path

import yaml
from omegaconf import DictConfig, OmegaConf

from mimic import CONF_DIR, PROJECT_ROOT
from mimic.algos.checkpoint import CheckpointError
from mimic.algos.logger import METRICS_FILE
from mimic.bench.runs import evaluate_config, evaluate_run, find_runs, run_metrics, run_video, write_table
from mimic.config import run_config
from mimic.errors import ConfigError

PAPER_TABLE = PROJECT_ROOT / "benchmarks" / "paper_table2.yaml"
# The imitation rewards every run is scored under, whatever it trained with (conf/reward/<name>.yaml), so runs
# trained with different rewards compare on the same yardsticks.
YARDSTICKS = ("paper", "deepmimic_release")
# The released reward's terms, in the order of the report's column.
RELEASE_TERMS = ("pose", "velocity", "end_effector", "root", "com")
REPORT_COLUMNS = ("run", "character", "skill", "task", "trained with", "samples", "training wall-clock",
                  "horizon (steps)", "NR, own reward", "NR, paper", "NR, deepmimic_release",
                  "release terms: " + " / ".join(RELEASE_TERMS), "best own eval NR (at samples)",
                  "samples to the paper's NR", "paper NR", "paper samples", "video")


# ------------------------------------------------------------------------------------------------ yardsticks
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


def evaluate_yardsticks(run_dir: Path, saved: Mapping, device: str, episodes: int) -> dict[str, dict | str]:
    """Yardstick name -> the newest checkpoint's evaluation under it (one env build each; ``saved``: the run's
    saved config), or why it could not be scored (a yardstick that does not fit the character)."""
    results: dict[str, dict | str] = {}
    policy = None
    for reward in YARDSTICKS:
        try:
            results[reward], policy = evaluate_config(yardstick_config(saved, reward), run_dir, device, episodes,
                                                      policy)
        except ConfigError as exc:
            results[reward] = str(exc)
    return results


# ------------------------------------------------------------------------------------------------ the paper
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


# ------------------------------------------------------------------------------------------------ cells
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


# ------------------------------------------------------------------------------------------------ the report
def report_row(run_dir: Path, paper: Mapping, device: str, episodes: int, videos: str | Path | None = None
               ) -> str | None:
    """The table row of one run (None: no valid checkpoint, said on stdout); ``videos``: a folder for its MP4."""
    from mimic.algos.policy_io import load_run_state

    try:
        state = load_run_state(run_dir)[1]
        scored = evaluate_yardsticks(run_dir, state["config"], device, episodes)
    except CheckpointError as exc:
        print(f"{run_dir.name}: {exc}", flush=True)
        return None
    for reward, result in scored.items():
        if isinstance(result, str):
            print(f"{run_dir.name}: not scored under {reward}: {result}", flush=True)
    saved, rows = state["config"], run_metrics(run_dir)
    cfg, task = run_config(saved), _task_name(saved)
    character, skill = str(cfg.character.name), str(cfg.skill.name)
    horizon = next((str(r["horizon"]) for r in scored.values() if isinstance(r, Mapping)), "-")
    wall = rows[-1]["wall_s"] if rows else math.nan
    video = run_video(run_dir, Path(videos) / f"skill_{run_dir.name}.mp4", device) if videos else ""
    own = own_reward_result(run_dir, rows, device, episodes)
    cells = [run_dir.name, character, skill, task, trained_reward(saved), f"{state['samples'] / 1e6:.1f}M",
             f"{wall / 60:.1f} min", horizon, own_cell(own, state["samples"]), *_yardstick_cells(scored),
             *_paper_cells(paper_row(paper, character, skill, task), rows), video]
    return "| " + " | ".join(cells) + " |"


def report_header(card: str, device: str, episodes: int, runs: int, shared: bool = False) -> list[str]:
    """The lines above the table: where the runs trained (``shared``: ``runs`` of them on one device) and how
    each column was measured."""
    shared_text = f", {runs} runs sharing it" if shared else ""
    text = (
        f"Measured by `scripts/bench_skills.py report`: trained on {card}{shared_text}; the newest checkpoint of each "
        f"run evaluated on {device}, deterministic, {episodes} episodes from the clip start. "
        "NR (episode steps of the horizon) under both imitation rewards, `paper` and `deepmimic_release` "
        "(conf/reward/), whatever the run trained with, each with the run's task's reward options, and with "
        "`env.sync_root_position=true` (DeepMimic's released evaluation: the reference's horizontal root re-synced "
        "to the character at each new cycle of a looping clip); a task run's NR includes its task reward. "
        "NR, own reward: the run's last evaluation in training, under its own config (at its samples, where older "
        "than the checkpoint; without one: the newest checkpoint evaluated so). Release terms: the mean per step of "
        "each term of the `deepmimic_release` "
        f"evaluation, {' / '.join(RELEASE_TERMS)}. Best eval NR and samples to the paper's NR: the evaluations in "
        "training. Paper: Table 2 (benchmarks/paper_table2.yaml), the humanoid's pure imitation only. "
        "'-' under a reward: it does not fit the character.")
    return [text, ""]


def write_report(root: Path, out: str | Path | None, device: str = "cpu", episodes: int = 8,
                 card: str = "this machine's CPU", shared: bool = False, videos: str | Path | None = None) -> int:
    """Evaluate every run under ``root``, print each row and write the table to ``out`` (None: print only)."""
    root = Path(root)
    runs = find_runs(root)
    if not runs:
        raise SystemExit(f"no runs (*/{METRICS_FILE}) under {root}")
    paper = load_paper_table()
    lines = ["| " + " | ".join(REPORT_COLUMNS) + " |", "|" + "---|" * len(REPORT_COLUMNS)]
    for run_dir in runs:
        row = report_row(run_dir, paper, device, episodes, videos)
        if row is not None:
            lines.append(row)
            print(row, flush=True)
    write_table(out, report_header(card, device, episodes, len(runs), shared) + lines)
    return 0
