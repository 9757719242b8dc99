#!/usr/bin/env bash
# call 2 (carry .gpu/2, right after call 1): install, start the three creature runs (creatures.sh, detached),
# run the GPU tests beside them, then watch until the call's end. Later calls: `bash scripts/gpu/call3.sh`.
# env: GPU_SECONDS (training seconds per run, default 1200), WATCH (seconds this call watches, default 500)
set -uo pipefail
T0=$(date +%s)
source scripts/gpu/install.sh || exit 3
bash scripts/gpu/creatures.sh ${GPU_SECONDS:-1200}
# The GPU image's warp has no CPU compiler (runtime.llvm is None), so only GPU work runs there.
timeout 200 python -m pytest -m gpu -q -x -p no:cacheprovider --ignore tests/test_render.py 2>&1 | tail -15 | tee $OUT/pytest_gpu.txt
bash scripts/gpu/watch.sh $(( ${WATCH:-500} - ($(date +%s) - T0) ))
echo "call done at $(( $(date +%s) - T0 )) s" | tee -a $OUT/gpu.txt
