#!/usr/bin/env bash
# GPU: the three creatures with the heading task, 4096 envs each, concurrently on the one GPU; resumes.
# usage: creatures.sh TOTAL_TRAINING_SECONDS KILL_AFTER_SECONDS
S=$1; K=$2
mkdir -p /tmp/gpu
for c in trex dragon atlas; do
  extra=""; [ -f /tmp/gpu/$c/metrics.csv ] && extra="resume=/tmp/gpu/$c"
  OMP_NUM_THREADS=1 timeout -s INT $K python scripts/bench_learning.py --device cuda --num-envs 4096 \
    --steps-per-env 32 --seconds $S --eval-every 10 --run-dir /tmp/gpu/$c -- character=$c skill=walk task=heading \
    $extra >> /tmp/gpu/$c.log 2>&1 &
done
wait
