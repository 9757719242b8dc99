#!/usr/bin/env bash
# call 2 of a short lease (carry .gpu/2 and .new, right after call 1): install, then only the idle-GPU
# measurements of issue 15: bench_env.py at 4,096 and 16,384 envs (mimic vs bare stepping, same run) and
# profile_iteration.py at 4,096 envs. env: BENCH_S (default 200), PROFILE_S (default 150)
set -uo pipefail
T0=$(date +%s)
bash .gpu/2/install.sh || exit 3
mkdir -p ~/pyb && cp -r .gpu/2/pyb/* ~/pyb/
echo "export PYTHONPATH=\$HOME/pyb:\$PYTHONPATH PYTHONUNBUFFERED=1" >> ~/gpu-env.sh
source ~/gpu-env.sh
nvidia-smi --query-gpu=name,memory.total --format=csv,noheader | tee $OUT/gpu.txt
echo "install done at $(( $(date +%s) - T0 )) s" | tee -a $OUT/gpu.txt
timeout ${BENCH_S:-200} python scripts/bench_env.py --device cuda --num-envs 4096 16384 --steps 200 2>&1 | grep -v "^Module" | tee $OUT/bench_env.txt
echo "bench_env done at $(( $(date +%s) - T0 )) s" | tee -a $OUT/gpu.txt
timeout ${PROFILE_S:-150} python scripts/profile_iteration.py --device cuda --num-envs 4096 --warmup 2 --iterations 3 2>&1 | grep -v "^Module" | tee $OUT/profile.txt
echo "call done at $(( $(date +%s) - T0 )) s" | tee -a $OUT/gpu.txt
