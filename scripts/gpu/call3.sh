#!/usr/bin/env bash
# call 3 (same warm machine, nothing carried): resume the creature runs to their totals.
set -uo pipefail
T0=$(date +%s)
source ~/gpu-env.sh
export PYTHONPATH=$HOME/pyb:$PYTHONPATH PYTHONUNBUFFERED=1
bash scripts/gpu/creatures.sh ${GPU_SECONDS:-780} ${KILL_AFTER:-550}
bash scripts/gpu/collect.sh
echo "call done at $(( $(date +%s) - T0 )) s"
