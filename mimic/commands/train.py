"""Train a DeepMimic policy with PPO.

    python scripts/train.py                                   # humanoid walk, CPU defaults
    python scripts/train.py env.num_envs=4096 env.device=cuda:0
    python scripts/train.py -m env.rsi=true,false env.et=true,false   # RSI / ET ablation, 4 seeded jobs
    python scripts/train.py resume=outputs/2026-01-01/12-00-00      # continue a run (dir or checkpoint file)
    torchrun --nproc_per_node=4 scripts/train.py env.device=cuda env.num_envs=4096   # data-parallel, 4 GPUs

Under torchrun each rank runs ``env.num_envs`` envs (on ``cuda:LOCAL_RANK`` when env.device is cuda, NCCL; gloo on
CPU); rank 0 alone logs, evaluates and writes the run directory (Hydra's files included). No ``-m`` sweeps under
torchrun. A run may be resumed with any number of processes.

Logs (``train.log``), checkpoints and the resolved config go to the run directory (``run_dir``, default Hydra's
output dir). A resumed run continues in its own directory with its own config: the command line may change only
``mimic.config.RESUME_SAFE_KEYS`` (budgets, evaluation, logging, checkpointing, device), and the budgets are totals
over the whole run. Ctrl-C saves a checkpoint and exits; a second Ctrl-C exits at once. Errors a user can fix are
one line on stderr and exit status 1 (``--debug`` or ``HYDRA_FULL_ERROR=1`` shows the traceback); a failed or empty
invocation leaves no run directory.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import hydra

from mimic import CONF_DIR
from mimic.algos.run_start import check_resume_target, refuse_reached_budget, resolve_resume_point, resumed_config
from mimic.cli import one_line_errors, remove_empty_run_dir, run_logging, run_program
from mimic.config import register_configs, resume_run_dir, validate_config
from mimic.errors import Aborted

# Ranks other than 0 must not write Hydra's output directory (.hydra/, the job log): point it at the launch
# directory, which exists, and switch its files off. Hydra lets the last of repeated overrides win.
_SILENT_HYDRA = ("hydra.output_subdir=null", "hydra/job_logging=disabled", "hydra/hydra_logging=disabled")


def train(cfg) -> float | None:
    """The Hydra task: one run (one job of a sweep). Returns the last evaluation's NR (what sweepers optimise)."""
    with one_line_errors():
        return _train(cfg)


def _train(cfg) -> float | None:
    """Each check before what it protects (``mimic.algos.run_start``): the config's values before anything is
    printed, the resume target before a run directory is made, the run's own config and an unspent budget before
    envs are built; the trainer is then told (``checked=True``) and checks none of it again. Every rank runs this
    under torchrun; ranks other than 0 write no files and print only warnings."""
    import functools
    import logging

    from hydra.core.hydra_config import HydraConfig

    log = logging.getLogger("mimic.train")
    hydra_cfg = HydraConfig.get()
    output_dir = Path(hydra_cfg.runtime.output_dir)
    rank = int(os.environ.get("RANK", "0"))
    run_dir = Path(cfg.run_dir) if cfg.run_dir else (resume_run_dir(cfg.resume) if cfg.resume else output_dir)
    fresh_output_dir = not cfg.run_dir and not cfg.resume  # Hydra's outputs/<date>/<time>, made for this call
    run_log = trainer = ctx = None
    started = finished = False
    try:
        validate_config(cfg)  # before anything is printed or made: values where declared, unknown keys
        check_resume_target(cfg.resume)  # before run_logging makes the directory it names
        run_log = run_logging(run_dir if rank == 0 else None, rank=rank)
        log.debug("command: %s", " ".join(sys.argv))
        log.info("%s %s; loading torch, TorchRL and the simulator ...",
                 "resuming the run in" if cfg.resume else "run directory", run_dir)
        resume, counters = None, (0, 0, 0.0)
        if cfg.resume:
            resume = resolve_resume_point(cfg.resume)
            cfg = resumed_config(resume, cfg, list(hydra_cfg.overrides.task))
            run_dir, counters = resume.run_dir, resume.counters
        refuse_reached_budget(cfg.train, *counters)  # before envs are built

        from mimic.algos.distributed import init_distributed
        from mimic.algos.trainer import Trainer
        from mimic.envs.factory import make_env

        ctx = init_distributed(cfg.env.device)
        # cuda:LOCAL_RANK under torchrun. Hydra gives each job a copy of its config (.hydra/ is written already).
        cfg.env.device = ctx.device
        if not cfg.resume:
            run_dir = Path(ctx.broadcast_object(str(run_dir)))  # Hydra's timestamped directory may differ by rank
        trainer = Trainer(cfg, functools.partial(make_env, cfg), run_dir=run_dir, ctx=ctx, resume=resume,
                          checked=True)
        started = True
        result = trainer.run()
        if ctx.is_main:
            log.info("done: %s", trainer.final_summary(result))
        finished = True
        return result.get("eval_nr")
    except KeyboardInterrupt as exc:
        if isinstance(exc, Aborted):
            raise
        if not started:
            raise Aborted("Ctrl-C during start-up: stopped before training; nothing was saved") from None
        raise Aborted(f"Ctrl-C: stopped; the run's checkpoints are in {run_dir}") from None
    except BaseException as exc:
        if run_log is not None:
            log.debug("failed", exc_info=exc)  # the traceback, for train.log only
        raise
    finally:
        try:
            if trainer is not None:
                trainer.close()
            if ctx is not None:
                ctx.close()
        finally:
            if run_log is not None:
                run_log.close()
            if not finished and rank == 0:  # nothing worth keeping: no directory left behind
                parents = 2 if fresh_output_dir else 0  # outputs/<date>/<time>
                remove_empty_run_dir(run_dir, empty_parents=parents)
                if output_dir != run_dir:
                    remove_empty_run_dir(output_dir, empty_parents=parents)


def _hydra_main(argv: list[str]) -> None:
    """Hydra's command line: overrides, ``-m`` for a sweep, ``--help``."""
    if int(os.environ.get("WORLD_SIZE", "1")) > 1 and int(os.environ.get("RANK", "0")) > 0:
        argv = [*argv, *_SILENT_HYDRA, f"hydra.run.dir={os.getcwd()}"]
    sys.argv = [sys.argv[0], *argv]  # where Hydra reads its arguments
    register_configs()  # conf/config.yaml starts from base_config and names the run-directory resolvers
    hydra.main(version_base="1.3", config_path=str(CONF_DIR), config_name="config")(train)()


def main(argv: list[str] | None = None) -> int:
    return run_program(_hydra_main, argv)


if __name__ == "__main__":
    raise SystemExit(main())
