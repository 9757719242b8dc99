#!/usr/bin/env bash
# CPU learning sweep: humanoid walk, default 128 envs x 16 steps unless set, one job per 2 cores; resumes jobs that exist.
# usage: sweep.sh TOTAL_TRAINING_SECONDS KILL_AFTER_SECONDS
S=$1; K=$2
mkdir -p /tmp/sweep
declare -A CFG=(
  [C_default]=""
  [D_kl01]="algo.desired_kl=0.01"
  [E_std02]="algo.action_std=0.02"
  [G_learnstd]="algo.learn_std=true"
  [H_kl06]="algo.desired_kl=0.06"
  [I_epochs6]="algo.num_epochs=6"
  [J_256x16]="env.num_envs=256"
)
for name in "${!CFG[@]}"; do
  extra=""; [ -f /tmp/sweep/$name/metrics.csv ] && extra="resume=/tmp/sweep/$name"
  OMP_NUM_THREADS=2 timeout -s INT $K python scripts/bench_learning.py --seconds $S --eval-every 20 \
    --run-dir /tmp/sweep/$name -- env.sim_threads=2 ${CFG[$name]} $extra >> /tmp/sweep/$name.log 2>&1 &
done
wait
