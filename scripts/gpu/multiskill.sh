#!/usr/bin/env bash
# GPU: issue 19's runs and its bars. After install.sh (call 2 of GPU.md's recipe; source ~/gpu-env.sh later):
#   PART=train bash scripts/gpu/multiskill.sh SECONDS   start the runs detached, all at once on the one GPU
#       (bench_skills.py train: one scripts/train.py each, resumed where its directory holds checkpoints):
#       the multi-clip heading run and its one-sampled-clip twin, the skill selector, and the composite's experts
#   PART=watch bash scripts/gpu/multiskill.sh SECONDS   print their progress for SECONDS
#   PART=report bash scripts/gpu/multiskill.sh          Ctrl-C them (each saves a checkpoint), measure the bars
#       with bench_multiskill.py on the GPU into $OUT/MULTISKILL.md, MP4s into $OUT, and pack the runs. Measure
#       here: the composite needs its experts' critics, which bench_skills.py pack drops.
# env: ROOT (default /tmp/multiskill), ENVS (envs per run, default 4096), TRIALS (composite trials, default 64)
set -uo pipefail
source ~/gpu-env.sh 2>/dev/null || { echo "not installed on this machine: start again from call 1"; exit 3; }
ROOT=${ROOT:-/tmp/multiskill}; PART=${PART:-train}
mkdir -p $ROOT
if [ $PART = train ]; then
  S=${1:?training seconds per run}
  OMP_NUM_THREADS=1 setsid nohup python scripts/bench_skills.py train --root $ROOT --device cuda --print-every 60 \
    --run "heading_walk_turns $S skill=walk_turns task=heading" \
    --run "heading_walk_turns_sampled $S skill=walk_turns skill.clip_reward=sampled task=heading" \
    --run "selector $S skill=walk_run_jump_kick task=skill_selector" \
    --run "walk $S" --run "getup_faceup $S" --run "getup_facedown $S" --run "run $S" \
    -- env.num_envs=${ENVS:-4096} train.eval_every=25 train.log_every=25 > $ROOT/supervisor.log 2>&1 < /dev/null &
  echo $! > $ROOT/supervisor.pid
  echo "started the supervisor (process group $(cat $ROOT/supervisor.pid)); logs in $ROOT"
elif [ $PART = watch ]; then
  T0=$(date +%s)
  while [ $(( $(date +%s) - T0 )) -lt ${1:-560} ] && kill -0 $(cat $ROOT/supervisor.pid) 2>/dev/null; do
    sleep 60
    nvidia-smi --query-gpu=utilization.gpu,memory.used --format=csv,noheader
    tail -n 30 $ROOT/supervisor.log | grep ": it \|exited\|no metrics" | tail -n 7
    grep -l "Error\|Traceback" $ROOT/*.log 2>/dev/null | head
  done
elif [ $PART = report ]; then
  # The supervisor leads its own process group (setsid): Ctrl-C reaches it and every training it started.
  kill -INT -- -$(cat $ROOT/supervisor.pid) 2>/dev/null
  for i in $(seq 90); do pgrep -g $(cat $ROOT/supervisor.pid) > /dev/null || break; sleep 2; done
  CARD=$(nvidia-smi --query-gpu=name --format=csv,noheader | head -1)
  B="python scripts/bench_multiskill.py"; M=$OUT/MULTISKILL.md
  $B heading --run $ROOT/heading_walk_turns --device cuda --out $M --card "$CARD"
  $B heading --run $ROOT/heading_walk_turns_sampled --device cuda --out $M --card "$CARD"
  $B selector --run $ROOT/selector --device cuda --out $M --card "$CARD" --videos $OUT
  $B composite walk_getup --root $ROOT --trials ${TRIALS:-64} --device cuda --out $M --card "$CARD" --videos $OUT
  python scripts/bench_skills.py pack --root $ROOT --out $OUT --max-mb 14
fi
