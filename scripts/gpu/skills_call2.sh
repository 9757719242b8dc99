#!/usr/bin/env bash
# call 2 (carry .gpu/2 and .old, right after call 1): install, start the Table 2 runs (skills.sh, detached), run
# the GPU tests beside them, then watch until WATCH seconds into the call. Later calls: skills_watch.sh, then
# skills_final.sh. env: GPU_SECONDS (training seconds per run, default 900), WATCH (default 560)
set -uo pipefail
T0=$(date +%s)
source scripts/gpu/install.sh || exit 3
echo $T0 > /tmp/lease_t0
# the idle-GPU measurements first (they also warm the kernel cache for the runs)
[ -z "${BENCH_FIRST:-}" ] || PART=bench bash scripts/gpu/skills_final.sh
bash scripts/gpu/skills.sh ${GPU_SECONDS:-900}
timeout 240 python -m pytest -m gpu -q -x -p no:cacheprovider --ignore tests/test_render.py --ignore tests/test_viewer.py --ignore tests/test_viewer_browser.py 2>&1 | tail -15 | tee $OUT/pytest_gpu.txt
bash scripts/gpu/skills_watch.sh $(( ${WATCH:-560} - ($(date +%s) - T0) ))
echo "call done at $(( $(date +%s) - T0 )) s" | tee -a $OUT/gpu.txt
