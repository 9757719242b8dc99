#!/usr/bin/env bash
# Device side, the lease's last call: Ctrl-C every training (each finishes its iteration and saves a checkpoint),
# then pack metrics, configs, log tails and slim checkpoints into $OUT in parts of at most 15 MiB (the machine
# sends back files of 16 MiB at most, 8 files in all); here: bench_skills.py unpack --parts <files> --into <folder>.
# usage: stop_and_pack.sh
set -uo pipefail
source ~/gpu-env.sh 2>/dev/null || [ -n "${LOCAL:-}" ] || { echo "not installed on this machine: start again from call 1"; exit 3; }
ROOT=${ROOT:-/tmp/runs}
pgid=$(cat $ROOT/supervisor.pid 2>/dev/null)
[ -n "$pgid" ] && kill -INT -- -$pgid 2>/dev/null
for i in $(seq 60); do pgrep -f "scripts/train.py" > /dev/null || break; sleep 2; done
pkill -9 -f "scripts/train.py|bench_skills.py train" 2>/dev/null
tail -n 80 $ROOT/supervisor.log | grep ": it " | tail -n 20 | tee $OUT/final_progress.txt
python scripts/bench_skills.py pack --root $ROOT --out $OUT --max-mb 15 --max-files 7
ls -l $OUT
