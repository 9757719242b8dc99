"""Evaluation in a second process, so that training does not wait for it.

An evaluation plays ``eval_horizon_steps`` (300) policy steps one after another. On a GPU each step of a few envs
costs about as much as a step of thousands (kernel launches and Python, not arithmetic), so one evaluation of
8 envs took as long as 4.6 training iterations of 4,096 envs (benchmarks/GPU.md). Here the trainer hands a copy
of the actor's weights to a worker process that owns its own evaluation envs and runs the very same
:func:`mimic.algos.evaluate.evaluate` (same env seed, same NR); the result comes back some iterations later and
is logged with ``eval_iteration``, the iteration whose weights it measured. At most one evaluation is in flight:
a due evaluation waits for the worker to be free. At the end of a run the one in flight is awaited, and the last
iteration's own evaluation (when one was due) runs after it and is the one the last row holds.
"""

from __future__ import annotations

import copy
import queue
import signal
import time
import traceback
from collections.abc import Callable

import torch
import torch.multiprocessing as mp

from mimic.algos.evaluate import evaluate

# How long the trainer waits for the worker to build its envs and finish the evaluation in flight at the end of a
# run; a worker that needs longer is stuck, and the run says so instead of hanging.
_FINAL_WAIT_S = 900.0


class EvaluationWorkerError(RuntimeError):
    """The evaluation process failed; the message holds its traceback."""


def _worker(env_fn: Callable, num_envs: int, seed: int, actor, jobs, results) -> None:
    # Ctrl-C reaches the whole process group; the trainer decides when this process stops.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        torch.set_flush_denormal(True)
        env = env_fn(num_envs=num_envs, eval_mode=True, seed=seed)
        actor = actor.to(env.device)
        while True:
            job = jobs.get()
            if job is None:
                break
            iteration, weights = job
            t0 = time.perf_counter()
            actor.load_state_dict(weights)
            env.set_seed(seed)  # as the in-process evaluation: successive evaluations differ only by the policy
            metrics = evaluate(actor, env)
            results.put(("ok", iteration, metrics, time.perf_counter() - t0))
        env.close()
    except BaseException:  # noqa: BLE001  (everything goes back to the trainer, which raises it)
        results.put(("error", -1, traceback.format_exc(), 0.0))


class BackgroundEvaluator:
    """One evaluation worker process. ``submit`` hands it the actor's current weights (returns False while it is
    busy); ``poll`` returns the finished evaluations as ``(iteration, metrics, seconds)``."""

    def __init__(self, env_fn: Callable, actor: torch.nn.Module, num_envs: int, seed: int):
        # spawn, not fork: a forked child cannot use the parent's CUDA context.
        context = mp.get_context("spawn")
        self._jobs = context.Queue()
        self._results = context.Queue()
        cpu_actor = copy.deepcopy(actor).to("cpu")
        self._process = context.Process(target=_worker, args=(env_fn, num_envs, seed, cpu_actor, self._jobs,
                                                              self._results), daemon=True, name="mimic-eval")
        self._process.start()
        self._in_flight: int | None = None

    @property
    def busy(self) -> bool:
        return self._in_flight is not None

    def submit(self, iteration: int, actor: torch.nn.Module) -> bool:
        if self.busy:
            return False
        self._check_alive()
        weights = {k: v.detach().to("cpu", copy=True) for k, v in actor.state_dict().items()}
        self._jobs.put((iteration, weights))
        self._in_flight = iteration
        return True

    def poll(self, wait_s: float = 0.0) -> list[tuple[int, dict, float]]:
        """Finished evaluations; with ``wait_s`` > 0, wait up to that long for the one in flight."""
        done = []
        deadline = time.monotonic() + wait_s
        while self.busy:
            try:
                timeout = max(0.0, deadline - time.monotonic())
                item = self._results.get(timeout=timeout) if timeout > 0 else self._results.get_nowait()
            except queue.Empty:
                self._check_alive()
                break
            status, iteration, payload, seconds = item
            if status == "error":
                self._in_flight = None
                raise EvaluationWorkerError(f"the evaluation process failed:\n{payload}")
            self._in_flight = None
            done.append((iteration, payload, seconds))
        return done

    def wait(self) -> list[tuple[int, dict, float]]:
        """The evaluation in flight, waited for."""
        in_flight = self._in_flight
        done = self.poll(wait_s=_FINAL_WAIT_S) if self.busy else []
        if self.busy:
            raise EvaluationWorkerError(f"the evaluation of iteration {in_flight} did not finish in "
                                        f"{_FINAL_WAIT_S:.0f} s")
        return done

    def finish(self) -> list[tuple[int, dict, float]]:
        """The evaluation in flight (waited for), then the worker stopped."""
        try:
            return self.wait()
        finally:
            self.close()

    def close(self) -> None:
        if self._process.is_alive():
            self._jobs.put(None)
            self._process.join(timeout=30)
            if self._process.is_alive():
                self._process.terminate()
                self._process.join(timeout=5)

    def _check_alive(self) -> None:
        if not self._process.is_alive():
            # an error put just before exiting is still worth reading
            try:
                status, _, payload, _ = self._results.get(timeout=1.0)
            except queue.Empty:
                status, payload = "", ""
            raise EvaluationWorkerError(f"the evaluation process exited (code {self._process.exitcode})"
                                        + (f":\n{payload}" if status == "error" else ""))
