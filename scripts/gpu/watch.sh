#!/usr/bin/env bash
# Wait up to $1 seconds for the creature runs of creatures.sh, printing each run's latest metrics every minute;
# then pack the results (collect.sh). Runs that are still going are left running.
T0=$(date +%s)
while [ $(( $(date +%s) - T0 )) -lt $1 ] && pgrep -f bench_learning.py > /dev/null; do
  sleep 60
  for c in trex dragon atlas; do
    f=/tmp/gpu/$c/metrics.csv; [ -f $f ] || continue
    python - "$f" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
last = rows[-1]
nr = [r for r in rows if r.get("eval_nr")]
keys = ("iteration", "samples", "samples_per_s", "episode_length_mean", "reward_mean")
print(sys.argv[1].split("/")[-2], " ".join(f"{k}={last.get(k, '')}" for k in keys),
      "nr=" + (nr[-1]["eval_nr"] if nr else ""), "heading_err=" + (nr[-1].get("eval_heading_error_deg", "") if nr else ""))
PY
  done
done
bash scripts/gpu/collect.sh
# (pgrep would also count a run's forked helpers, which share its command line.)
echo "watched $(( $(date +%s) - T0 )) s; runs finished: $(cat /tmp/gpu/*.log 2>/dev/null | grep -c "final NR") of 3"
