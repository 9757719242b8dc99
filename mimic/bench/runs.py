"""The run directories under a bench's root (``ROOT/NAME/``, each as scripts/train.py writes it): finding them,
reading their metrics, evaluating and filming their newest checkpoint, and writing a table of them."""

from __future__ import annotations

from pathlib import Path

from omegaconf import DictConfig

from mimic.algos.logger import METRICS_FILE, read_metrics

__all__ = ["evaluate_config", "evaluate_run", "find_runs", "run_metrics", "run_video", "write_table"]


def find_runs(root: Path) -> list[Path]:
    """The runs directly below ``root`` (folders with a metrics.csv), sorted."""
    return sorted(p.parent for p in Path(root).glob(f"*/{METRICS_FILE}"))


def run_metrics(run_dir: Path) -> list[dict]:
    """The run's metrics rows, oldest first; none while it has no readable metrics.csv (a run that is still
    starting, or one that never wrote a row)."""
    try:
        return read_metrics(Path(run_dir) / METRICS_FILE)
    except (OSError, ValueError):
        return []


def evaluate_config(cfg: DictConfig, run_dir: Path, device: str, episodes: int, policy=None) -> tuple[dict, object]:
    """(deterministic evaluation of ``cfg``'s env with the run's newest checkpoint, the loaded policy) with the
    trainer's evaluation seed; ``policy`` reuses an actor already loaded for an env of the same observation and
    action sizes."""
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

    return evaluate_config(saved_config(run_dir), run_dir, device, episodes)[0]


def run_video(run_dir: Path, out: Path, device: str) -> str:
    """An MP4 of the run's newest checkpoint (:func:`mimic.replay.replay_run`, the reference as a ghost); its
    table cell."""
    from mimic.replay import replay_run

    replay_run(run_dir, out, device=device)
    return f"`{out}`"


def write_table(out: str | Path | None, lines: list[str]) -> None:
    """The markdown ``lines`` to the file ``out`` (None: nowhere; they were printed)."""
    if out:
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        Path(out).write_text("\n".join(lines) + "\n")
        print(f"wrote {out}")
