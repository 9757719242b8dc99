#!/usr/bin/env bash
# Last calls. PART=stop: wait until STOP_AT seconds into the lease (default 1000), Ctrl-C every training (each saves
# a checkpoint), pack the results for the trip back ($OUT/skills_*.tar.gz; render and report them here with
# bench_skills.py). PART=bench: measure on the now idle GPU (bench_env at 4,096 and 16,384 envs, the per-iteration
# profile; EVAL_COST=1: first bench_eval_cost.py; NO_BENCH=1: skip bench_env and the profile). PART=all (default):
# both, in one call.
set -uo pipefail
source ~/gpu-env.sh 2>/dev/null || { echo "not installed on this machine: start again from call 1"; exit 3; }
ROOT=${ROOT:-/tmp/skills}; L0=$(cat /tmp/lease_t0); PART=${PART:-all}
if [ $PART != bench ]; then
  while [ $(( $(date +%s) - L0 )) -lt ${STOP_AT:-1000} ] && pgrep -f "scripts/train.py" > /dev/null; do sleep 20; done
  pkill -INT -f "scripts/train.py"; sleep 2
  for i in $(seq 60); do pgrep -f "scripts/train.py" > /dev/null || break; sleep 2; done
  pkill -9 -f "scripts/train.py|bench_skills.py"
  echo "trainings stopped at $(( $(date +%s) - L0 )) s into the lease"
  tail -n 40 $ROOT/supervisor.log | grep ": it " | tail -n 16 > $OUT/final_progress.txt
  grep "^it " $ROOT/walk_before.log | tail -n 2 >> $OUT/final_progress.txt; cat $OUT/final_progress.txt
  python scripts/bench_skills.py pack --root $ROOT --out $OUT --max-mb 14
fi
if [ $PART != stop ] && [ -n "${EVAL_COST:-}" ]; then
  # issue 15's evaluation bar: the share of a run's wall-clock that evaluation takes, in the background
  timeout ${EVAL_COST_S:-240} python scripts/bench_eval_cost.py --device cuda --num-envs 4096 --iterations ${EVAL_COST_IT:-150} --modes ${EVAL_COST_MODES:-none background} 2>&1 | grep -v "^Module\|%|" | tee $OUT/eval_cost.txt
fi
if [ $PART != stop ] && [ -z "${NO_BENCH:-}" ]; then
  timeout ${BENCH_S:-170} python scripts/bench_env.py --device cuda --num-envs ${BENCH_ENVS:-4096 16384} --steps 200 2>&1 | grep -v "^Module" | tee $OUT/bench_env.txt
  timeout ${PROFILE_S:-110} python scripts/profile_iteration.py --device cuda --num-envs 4096 --warmup 2 --iterations 3 2>&1 | grep -v "^Module" | tee $OUT/profile.txt
fi
echo "final call ($PART) done at $(( $(date +%s) - L0 )) s into the lease"
