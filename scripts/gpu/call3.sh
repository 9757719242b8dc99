#!/usr/bin/env bash
# call 3 (same warm machine, nothing carried): resume the sweep and the creature runs to their totals.
set -uo pipefail
T0=$(date +%s)
source ~/gpu-env.sh
export PYTHONPATH=$HOME/pyb:$PYTHONPATH PYTHONUNBUFFERED=1
bash scripts/gpu/sweep.sh ${SWEEP_SECONDS:-900} 550 &
SWEEP=$!
bash scripts/gpu/creatures.sh ${GPU_SECONDS:-780} 550
wait $SWEEP
bash scripts/gpu/collect.sh
echo "call done at $(( $(date +%s) - T0 )) s"
