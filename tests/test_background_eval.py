"""Evaluation in a second process: the same NR as in process, logged in the row of the iteration it measured, and a
failed worker that does not end the run."""

import math
import multiprocessing

from mimic.algos.logger import read_metrics
from mimic.algos.trainer import TIME_METRICS, Trainer
from mimic.envs.toy_env import make_toy_env
from tests.test_ppo import toy_cfg


def toy_env_whose_evaluation_fails(num_envs, eval_mode, seed):
    if eval_mode and multiprocessing.current_process().name == "mimic-eval":
        raise RuntimeError("this evaluation env cannot be built in the worker")
    return make_toy_env(num_envs=num_envs, eval_mode=eval_mode, seed=seed)


def _run(tmp_path, background: bool, env_fn=make_toy_env):
    cfg = toy_cfg(tmp_path, max_iterations=6, eval_every=2)
    cfg.train.eval_in_background = background
    trainer = Trainer(cfg, env_fn, progress=False)
    result = trainer.run()
    trainer.close()
    return result, read_metrics(tmp_path / "run" / "metrics.csv")


def _eval_columns(rows):
    return [{k: v for k, v in r.items() if k.startswith("eval_") and not math.isnan(v)} for r in rows]


def test_background_evaluation_matches_the_in_process_one(tmp_path):
    result_bg, rows_bg = _run(tmp_path / "bg", background=True)
    result_in, rows_in = _run(tmp_path / "in", background=False)
    # Every due evaluation ran (the worker may be busy when one is due, and then runs it later, from the weights
    # of a later iteration) and the run's last one is of its last iteration, with the in-process NR.
    evaluated = [int(r["eval_iteration"]) for r in rows_bg if not math.isnan(r.get("eval_iteration", math.nan))]
    assert evaluated and evaluated[-1] == 6 and evaluated == sorted(set(evaluated))
    assert all(int(r["iteration"]) == int(r["eval_iteration"]) for r in rows_bg if "eval_iteration" in r
               and not math.isnan(r["eval_iteration"]))
    by_iteration = {int(r["iteration"]): r for r in rows_in}
    for row in rows_bg:
        if not math.isnan(row.get("eval_iteration", math.nan)):
            assert _eval_columns([row]) == _eval_columns([by_iteration[int(row["iteration"])]])
    assert result_bg["eval_nr"] == result_in["eval_nr"]
    # training itself is untouched by where evaluation runs
    drop = set(TIME_METRICS) | {"time_eval_worker_s"}
    assert [{k: v for k, v in r.items() if k not in drop and not k.startswith("eval_")} for r in rows_bg] == \
        [{k: v for k, v in r.items() if k not in drop and not k.startswith("eval_")} for r in rows_in]


def test_a_failed_evaluation_process_falls_back_to_in_process_evaluation(tmp_path, caplog):
    """The worker cannot build its env; the run says so, evaluates in process instead and finishes."""
    result, rows = _run(tmp_path, background=True, env_fn=toy_env_whose_evaluation_fails)
    assert result["iteration"] == 6
    assert any("cannot be built" in rec.getMessage() for rec in caplog.records)
    evaluated = [int(r["iteration"]) for r in rows if not math.isnan(r.get("eval_nr", math.nan))]
    assert evaluated and evaluated[-1] == 6  # the in-flight one died with the worker; the last one ran here
