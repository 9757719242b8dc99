"""Settings for the whole suite."""

import torch
import warp

# The suite runs each CPU Warp kernel on a few envs for a few steps, so compiling it costs far more than running
# it, and CI starts every time from an empty kernel cache: without LLVM's optimisations a cold cache compiles in
# about half the time (tests/test_ball.py on a 2-core CPU: 58 s at Warp's default -O2, 31 s at -O0). The code
# compiled is the same; users' runs keep Warp's defaults. On a machine with CUDA (the gpu marker's tests, which
# time kernels) nothing changes.
if not torch.cuda.is_available():
    warp.config.optimization_level = 0
