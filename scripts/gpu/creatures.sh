#!/usr/bin/env bash
# GPU: the three creatures with the heading task at the default settings, 4096 envs each, all three at once on
# the one GPU. Each run starts in its own process session (setsid) so that it outlives the call that started it:
# the device kills a call's other processes when the call returns, and later calls only watch (watch.sh).
# usage: creatures.sh TRAINING_SECONDS   (env: STEPS_PER_ENV, default 16)
S=$1
mkdir -p /tmp/gpu
for c in trex dragon atlas; do
  extra=""; [ -f /tmp/gpu/$c/metrics.csv ] && extra="resume=/tmp/gpu/$c"
  OMP_NUM_THREADS=2 setsid nohup python scripts/bench_learning.py --device cuda --num-envs 4096 \
    --steps-per-env ${STEPS_PER_ENV:-16} --seconds $S --eval-every 10 --run-dir /tmp/gpu/$c -- character=$c \
    skill=walk task=heading $extra >> /tmp/gpu/$c.log 2>&1 < /dev/null &
done
