"""Settings for the whole suite."""

import os

import torch
import warp

# The suite runs each CPU Warp kernel on a few envs for a few steps, so compiling it costs far more than running
# it, and CI starts every time from an empty kernel cache: without LLVM's optimisations a cold cache compiles in
# about half the time (tests/test_ball.py on a 2-core CPU: 58 s at Warp's default -O2, 31 s at -O0). The code
# compiled is the same; users' runs keep Warp's defaults. On a machine with CUDA (the gpu marker's tests, which
# time kernels) nothing changes.
if not torch.cuda.is_available():
    warp.config.optimization_level = 0


def _cores_per_worker() -> int | None:
    """The cores one pytest-xdist worker has to itself, or None outside xdist."""
    workers = os.environ.get("PYTEST_XDIST_WORKER_COUNT")
    if workers is None:
        return None
    return max(1, (os.cpu_count() or 1) // int(workers))


# Torch sizes its thread pool to the whole machine in every worker, so with one worker per core the workers'
# threads outnumber the cores and OpenMP's spin-waiting burns the difference: the 2-core box's suite took
# 225-250 s with two threads a worker and 174 s with one. The programs the tests start inherit the same share.
if (_threads := _cores_per_worker()) is not None:
    torch.set_num_threads(_threads)
    os.environ["OMP_NUM_THREADS"] = str(_threads)
