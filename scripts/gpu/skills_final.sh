#!/usr/bin/env bash
# Last call: wait until STOP_AT seconds into the lease (default 1250), then Ctrl-C every training (each saves a
# checkpoint), measure on the now idle GPU (bench_env at 4,096 and 16,384 envs, the per-iteration profile), and
# pack the results for the trip back ($OUT/skills_*.tar.gz; render and report them here with bench_skills.py).
set -uo pipefail
source ~/gpu-env.sh 2>/dev/null || { echo "not installed on this machine: start again from call 1"; exit 3; }
ROOT=${ROOT:-/tmp/skills}; L0=$(cat /tmp/lease_t0)
while [ $(( $(date +%s) - L0 )) -lt ${STOP_AT:-1250} ] && pgrep -f "scripts/train.py" > /dev/null; do sleep 20; done
pkill -INT -f "scripts/train.py"; sleep 2
for i in $(seq 60); do pgrep -f "scripts/train.py" > /dev/null || break; sleep 2; done
pkill -9 -f "scripts/train.py|bench_skills.py"
echo "trainings stopped at $(( $(date +%s) - L0 )) s into the lease"
tail -n 25 $ROOT/supervisor.log | grep ": it " > $OUT/final_progress.txt; cat $OUT/final_progress.txt
python scripts/bench_skills.py pack --root $ROOT --out $OUT --max-mb 14
timeout ${BENCH_S:-200} python scripts/bench_env.py --device cuda --num-envs 4096 16384 --steps 200 2>&1 | grep -v "^Module" | tee $OUT/bench_env.txt
timeout ${PROFILE_S:-120} python scripts/profile_iteration.py --device cuda --num-envs 4096 --warmup 2 --iterations 3 2>&1 | grep -v "^Module" | tee $OUT/profile.txt
echo "final call done at $(( $(date +%s) - L0 )) s into the lease"
