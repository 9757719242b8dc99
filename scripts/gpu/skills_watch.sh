#!/usr/bin/env bash
# Watch the Table 2 runs for $1 seconds (default 560): the supervisor's progress lines once a minute and the GPU's
# load. Runs keep going after the call. A machine given back and started again has none: start from call 1.
set -uo pipefail
source ~/gpu-env.sh 2>/dev/null || { echo "not installed on this machine: start again from call 1"; exit 3; }
ROOT=${ROOT:-/tmp/skills}; T0=$(date +%s); W=${1:-560}
while [ $(( $(date +%s) - T0 )) -lt $W ] && pgrep -f "bench_skills.py train|scripts/train.py" > /dev/null; do
  sleep 60
  echo "== $(( $(date +%s) - $(cat /tmp/lease_t0) )) s into the lease"
  nvidia-smi --query-gpu=utilization.gpu,memory.used --format=csv,noheader
  tail -n 40 $ROOT/supervisor.log | grep ": it \|exited\|no metrics" | tail -n 17
  tail -n 3 $ROOT/walk_before.log 2>/dev/null | grep "^it " | tail -1 | sed 's/^/walk_before: /'
  grep -l "Error\|Traceback" $ROOT/*.log 2>/dev/null | head
done
echo "watched $(( $(date +%s) - T0 )) s"
