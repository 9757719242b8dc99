"""When a training run evaluates its policy, and where: every ``train.eval_every`` iterations, in this process or
in a worker process (``mimic.algos.background_eval``; ``train.eval_in_background``, default on CUDA).

In this process an evaluation's numbers go into the row of the iteration that triggered it. In the worker they
come back some iterations later and are written into the row of the iteration whose weights they measured; a due
evaluation waits while the worker is busy, and the end of the run waits for the one in flight and runs the last
due one. A failed worker is reported and the run goes on evaluating in this process: a long run should not die
of its evaluation.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable

import torch

from mimic.algos.background_eval import BackgroundEvaluator, EvaluationWorkerError
from mimic.algos.logger import RunLogger


class EvaluationSchedule:
    """The evaluations of one run (rank 0).

    Args:
        train_cfg: the run's ``train`` section, read at each iteration (a caller may switch
            ``eval_in_background`` before the run starts).
        device: the training device; ``eval_in_background: null`` means "in the background on CUDA".
        evaluate: the in-process evaluation (``Trainer.evaluate``): ``eval_*`` metrics.
        env_fn, actor, seed: what the worker builds its evaluation envs from, the policy whose weights it gets,
            its env seed (the in-process evaluation's).
        logger: where the worker's late results are written (None: nowhere).
        say: messages for the user.
    """

    def __init__(self, train_cfg, device: torch.device, evaluate: Callable[[], dict], env_fn: Callable,
                 actor: torch.nn.Module, seed: int, logger: RunLogger | None, say: Callable[..., None]):
        self._train = train_cfg
        self._device = device
        self._evaluate = evaluate
        self._env_fn = env_fn
        self._actor = actor
        self._seed = seed
        self._logger = logger
        self._say = say
        self.last_nr = math.nan  # the newest evaluation's NR
        self._worker: BackgroundEvaluator | None = None
        self._due = False  # an evaluation is due and waits for the worker to be free
        self._samples: dict[int, int] = {}  # iteration handed to the worker -> its sample count
        self._worker_failed = False

    def after_iteration(self, metrics: dict, iteration: int, samples: int) -> None:
        """Evaluate when due; ``metrics`` (the iteration's row) gets what finished now and ``time_eval_s``."""
        every = self._train.eval_every
        due = bool(every) and iteration % every == 0
        if self._in_background() and (due or self._worker is not None):
            self._background(metrics, due, iteration, samples)
        elif due:
            t_eval = time.perf_counter()
            metrics.update(self._evaluate())
            metrics["eval_iteration"] = iteration
            metrics["time_eval_s"] = time.perf_counter() - t_eval
            self.last_nr = metrics["eval_nr"]

    def finish(self, iteration: int, samples: int) -> None:
        """The end of the run: wait for the worker's evaluation in flight, run the due one, stop the worker."""
        if self._worker is not None and (self._worker.busy or self._due):
            self._background({}, False, iteration, samples, final=True)

    def close(self) -> None:
        if self._worker is not None:
            self._worker.close()

    def _in_background(self) -> bool:
        if self._worker_failed:
            return False
        choice = self._train.get("eval_in_background")
        return bool(self._device.type == "cuda" if choice is None else choice)

    def _background(self, metrics: dict, due: bool, iteration: int, samples: int, final: bool = False) -> None:
        t_eval = time.perf_counter()
        try:
            nr = self._exchange(due, iteration, samples, final)
        except EvaluationWorkerError as exc:
            nr = self._fall_back(exc, metrics, due, iteration, samples, final)
        finally:
            metrics["time_eval_s"] = time.perf_counter() - t_eval  # what training waited for
        self.last_nr = self.last_nr if nr is None else nr

    def _exchange(self, due: bool, iteration: int, samples: int, final: bool) -> float | None:
        """Hand the worker the weights when an evaluation is due and it is free (``final``: after waiting for the
        one in flight, then stop it); log what it finished. Returns the newest NR, or None."""
        if self._worker is None:
            self._say(f"starting the evaluation process ({self._train.eval_episodes} envs) ...")
            self._worker = BackgroundEvaluator(self._env_fn, self._actor, int(self._train.eval_episodes), self._seed)
        self._due |= due
        done = []
        if final and self._due and self._worker.busy:
            done += self._worker.wait()  # the run's last evaluation must not be skipped
        if self._due and self._worker.submit(iteration, self._actor):
            self._due = False
            self._samples[iteration] = samples
        done += self._worker.finish() if final else self._worker.poll()
        for measured, result, seconds in done:
            row = {f"eval_{k}": v for k, v in result.items()}
            row.update(eval_iteration=measured, time_eval_worker_s=seconds)
            if self._logger is not None:
                self._logger.amend(measured, row, step=self._samples.pop(measured))
        return done[-1][1]["nr"] if done else None

    def _fall_back(self, exc: EvaluationWorkerError, metrics: dict, due: bool, iteration: int, samples: int,
                   final: bool) -> float | None:
        """Report the failed worker, evaluate in this process from now on, and run the due evaluation here."""
        self._say(f"{exc}\nevaluating in this process from now on", logging.WARNING)
        self._worker_failed = True
        if self._worker is not None:
            self._worker.close()
        self._worker = None
        self._samples.clear()
        if not (due or self._due or final):
            return None
        self._due = False
        result = self._evaluate()
        if final and self._logger is not None:  # the last row is written already
            self._logger.amend(iteration, {**result, "eval_iteration": iteration}, step=samples)
        else:
            metrics.update(result, eval_iteration=iteration)
        return result["eval_nr"]
