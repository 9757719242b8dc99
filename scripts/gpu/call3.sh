#!/usr/bin/env bash
# calls 3, 4, ... (same warm machine, nothing carried): watch the detached creature runs for WATCH seconds
# (default 560); if they died (a machine given back and started again has none), start them again from call 1.
set -uo pipefail
T0=$(date +%s)
source ~/gpu-env.sh || { echo "not installed on this machine: start again from call 1"; exit 3; }
bash scripts/gpu/watch.sh ${WATCH:-560}
echo "call done at $(( $(date +%s) - T0 )) s"
