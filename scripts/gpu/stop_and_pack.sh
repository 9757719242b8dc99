#!/usr/bin/env bash
# Device side, the lease's last call: Ctrl-C every training (each finishes its iteration and saves a checkpoint),
# then pack metrics, configs, log tails and slim checkpoints into $OUT as one tarball cut into parts of exactly
# 15 MiB at most (the machine sends back files of 16 MiB at most, 8 files in all); here:
# cat skills_*.part* | tar -xz -C <folder>. usage: stop_and_pack.sh
set -uo pipefail
source ~/gpu-env.sh 2>/dev/null || [ -n "${LOCAL:-}" ] || { echo "not installed on this machine: start again from call 1"; exit 3; }
ROOT=${ROOT:-/tmp/runs}
pgid=$(cat $ROOT/supervisor.pid 2>/dev/null)
[ -n "$pgid" ] && kill -INT -- -$pgid 2>/dev/null
for i in $(seq 60); do pgrep -f "scripts/train.py" > /dev/null || break; sleep 2; done
pkill -9 -f "scripts/train.py|bench_skills.py train" 2>/dev/null
tail -n 80 $ROOT/supervisor.log | grep ": it " | tail -n 20 | tee $OUT/final_progress.txt
packed=$(mktemp -d)
python scripts/bench_skills.py pack --root $ROOT --out $packed --max-mb 10000
for f in $packed/*.tar.gz; do split -b 15M -d -a 2 $f $OUT/$(basename $f).part; done
ls -l $OUT
