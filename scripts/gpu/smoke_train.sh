#!/usr/bin/env bash
# Device side, before a set starts: two training iterations of the humanoid walk on CUDA with the options the set
# uses, 256 envs, so that a bug that only CUDA shows fails here in a minute instead of in every run of the set, and
# so that Warp's kernels are compiled once (the set's runs then find them in the kernel cache).
source ~/gpu-env.sh 2>/dev/null || [ -n "${LOCAL:-}" ] || { echo "not installed on this machine: start again from call 1"; exit 3; }
rm -rf /tmp/smoke
timeout ${SMOKE_S:-240} python scripts/train.py env.device=${DEVICE:-cuda} env.num_envs=256 train.max_iterations=2 \
  train.eval_every=2 train.log_every=1 run_dir=/tmp/smoke hydra.run.dir=/tmp/smoke/hydra "$@" 2>&1 \
  | grep -v "%|\|it/s\]\|samples/s\]" | tail -12
