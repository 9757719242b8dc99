#!/usr/bin/env bash
# GPU: the three creatures with the heading task, 4096 envs each, with the default (residual) action and with
# session 2's absolute one, all six runs concurrently on the one GPU; resumes runs that exist.
# usage: creatures.sh TOTAL_TRAINING_SECONDS KILL_AFTER_SECONDS
S=$1; K=$2
mkdir -p /tmp/gpu
declare -A VARIANT=([default]="" [absolute]="env.residual_action=false algo.action_std=0.03")
for c in trex dragon atlas; do
  for v in default absolute; do
    name=${c}_$v
    extra=""; [ -f /tmp/gpu/$name/metrics.csv ] && extra="resume=/tmp/gpu/$name"
    OMP_NUM_THREADS=1 timeout -s INT $K python scripts/bench_learning.py --device cuda --num-envs 4096 \
      --steps-per-env 32 --seconds $S --eval-every 10 --run-dir /tmp/gpu/$name -- character=$c skill=walk \
      task=heading ${VARIANT[$v]} $extra >> /tmp/gpu/$name.log 2>&1 &
  done
done
wait
