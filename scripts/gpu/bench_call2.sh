#!/usr/bin/env bash
# call 2 of a short lease (carry .gpu/2 and .new, right after call 1): install, then only the idle-GPU
# measurements of issue 15 (skills_final.sh's bench part: bench_env.py at 4,096 and 16,384 envs, mimic vs bare
# stepping in the same run, and profile_iteration.py at 4,096 envs). env: BENCH_S, PROFILE_S
set -uo pipefail
T0=$(date +%s)
source scripts/gpu/install.sh || exit 3
echo $T0 > /tmp/lease_t0
PART=bench bash scripts/gpu/skills_final.sh
