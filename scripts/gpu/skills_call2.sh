#!/usr/bin/env bash
# call 2 (carry .gpu/2 and .old, right after call 1): install, start the Table 2 runs (skills.sh, detached), run
# the GPU tests beside them, then watch until WATCH seconds into the call. Later calls: skills_watch.sh, then
# skills_final.sh. env: GPU_SECONDS (training seconds per run, default 900), WATCH (default 560)
set -uo pipefail
T0=$(date +%s)
bash .gpu/2/install.sh || exit 3
mkdir -p ~/pyb && cp -r .gpu/2/pyb/* ~/pyb/
echo "export PYTHONPATH=\$HOME/pyb:\$PYTHONPATH PYTHONUNBUFFERED=1" >> ~/gpu-env.sh
source ~/gpu-env.sh
nvidia-smi --query-gpu=name,memory.total --format=csv,noheader | tee $OUT/gpu.txt
nproc | tee -a $OUT/gpu.txt; lscpu | grep "Model name" | tee -a $OUT/gpu.txt
python -c "import torch, warp, newton, torchrl; print('torch', torch.__version__, 'warp', warp.__version__, 'newton', newton.__version__, 'torchrl', torchrl.__version__)" | tee -a $OUT/gpu.txt
echo "install done at $(( $(date +%s) - T0 )) s" | tee -a $OUT/gpu.txt
echo $T0 > /tmp/lease_t0
if [ -n "${BENCH_FIRST:-}" ]; then  # the idle-GPU measurements first (they also warm the kernel cache for the runs)
  timeout ${BENCH_S:-150} python scripts/bench_env.py --device cuda --num-envs 4096 16384 --steps 200 2>&1 | grep -v "^Module" | tee $OUT/bench_env.txt
  timeout ${PROFILE_S:-100} python scripts/profile_iteration.py --device cuda --num-envs 4096 --warmup 2 --iterations 3 2>&1 | grep -v "^Module" | tee $OUT/profile.txt
  echo "benchmarks done at $(( $(date +%s) - T0 )) s" | tee -a $OUT/gpu.txt
fi
bash scripts/gpu/skills.sh ${GPU_SECONDS:-900}
timeout 240 python -m pytest -m gpu -q -x -p no:cacheprovider --ignore tests/test_render.py 2>&1 | tail -15 | tee $OUT/pytest_gpu.txt
bash scripts/gpu/skills_watch.sh $(( ${WATCH:-560} - ($(date +%s) - T0) ))
echo "call done at $(( $(date +%s) - T0 )) s" | tee -a $OUT/gpu.txt
