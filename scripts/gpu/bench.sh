#!/usr/bin/env bash
# Device side, on an idle GPU (no run of a set going): env throughput against bare stepping, the training
# iteration's profile and evaluation's share of wall-clock, into $OUT. env: BENCH_ENVS (default "4096 16384")
set -uo pipefail
source ~/gpu-env.sh 2>/dev/null || [ -n "${LOCAL:-}" ] || { echo "not installed on this machine: start again from call 1"; exit 3; }
timeout ${BENCH_S:-170} python scripts/bench_env.py --device cuda --num-envs ${BENCH_ENVS:-4096 16384} --steps 200 2>&1 | grep -v "^Module" | tee $OUT/bench_env.txt
timeout ${PROFILE_S:-110} python scripts/profile_iteration.py --device cuda --num-envs 4096 --warmup 2 --iterations 3 2>&1 | grep -v "^Module" | tee $OUT/profile.txt
[ -z "${EVAL_COST:-}" ] || timeout ${EVAL_COST_S:-240} python scripts/bench_eval_cost.py --device cuda --num-envs 4096 --iterations ${EVAL_COST_IT:-150} --modes none background 2>&1 | grep -v "^Module\|%|" | tee $OUT/eval_cost.txt
