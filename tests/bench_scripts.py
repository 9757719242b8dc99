"""Tiny run directories for the tests of the bench programs (mimic/commands/bench_*.py, mimic/bench/)."""

from pathlib import Path

from tests.tiny_run import write_run

# Untrained networks of 16 units, 2 envs, one checkpoint; evaluation horizons the tests set per run.
TINY = ["env.num_envs=2", "train.steps_per_env=4", "train.eval_every=0", "train.log_every=0",
        "algo.actor_hidden=[16]", "algo.critic_hidden=[16]", "algo.hidden_precision=float32"]
METRICS = (
    "iteration,samples,wall_s,samples_per_s,eval_nr,eval_episode_length\n"
    "1,100,60,10,,\n2,200,120,10,{nr},{length}\n"
)


def tiny_run(run_dir: Path, *overrides: str, nr: float = 0.5, length: int = 7) -> Path:
    """A run with one checkpoint of untrained networks and a metrics.csv whose last evaluation is ``nr``."""
    write_run(run_dir, *TINY, *overrides)
    (run_dir / "metrics.csv").write_text(METRICS.format(nr=nr, length=length))
    return run_dir
