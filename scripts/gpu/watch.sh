#!/usr/bin/env bash
# Device side: print the runs' progress about once a minute for at most SECONDS (it returns inside them, so a call
# of SECONDS + the transfers stays under its limit), then leave a snapshot of every run's metrics, config and log
# tail in $OUT/snapshot.tar.gz: if the machine is lost before the final pack, the curves so far are not.
# usage: watch.sh SECONDS
set -uo pipefail
source ~/gpu-env.sh 2>/dev/null || [ -n "${LOCAL:-}" ] || { echo "not installed on this machine: start again from call 1"; exit 3; }
ROOT=${ROOT:-/tmp/runs}; T0=$(date +%s); W=${1:?usage: watch.sh SECONDS}; END=$(( T0 + W - 25 ))
lease() { echo "$(( $(date +%s) - $(cat /tmp/lease_t0 2>/dev/null || echo $T0) )) s into the lease"; }
while kill -0 $(cat $ROOT/supervisor.pid 2>/dev/null) 2>/dev/null; do
  left=$(( END - $(date +%s) )); [ $left -gt 0 ] || break
  sleep $(( left < 60 ? left : 60 ))
  echo "== $(lease)"
  nvidia-smi --query-gpu=utilization.gpu,memory.used --format=csv,noheader
  tail -n 60 $ROOT/supervisor.log | grep ": it \|exited\|no metrics\|failed" | tail -n 16
  grep -l "Error\|Traceback" $ROOT/*.log 2>/dev/null | head
done
stage=$(mktemp -d)
for r in $ROOT/*/; do n=$(basename $r); [ -f $r/metrics.csv ] || continue
  mkdir -p $stage/$n; cp $r/metrics.csv $r/config.yaml $stage/$n/ 2>/dev/null
  grep -v "it/s\]\|samples/s\]" $ROOT/$n.log 2>/dev/null | tail -n 40 > $stage/$n.log
done
tar -C $stage -czf $OUT/snapshot.tar.gz . && echo "snapshot: $(du -b $OUT/snapshot.tar.gz | cut -f1) bytes"
echo "watched $(( $(date +%s) - T0 )) s; $(lease)"
