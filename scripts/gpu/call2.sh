#!/usr/bin/env bash
# call 2 (carry .gpu/2): install, then in parallel: CPU learning sweep on the host's cores, and on the GPU
# bench_env followed by the three creatures' heading runs. Everything stops by ~570 s with a checkpoint.
set -uo pipefail
T0=$(date +%s)
bash .gpu/2/install.sh || exit 3
mkdir -p ~/pyb && cp -r .gpu/2/pyb/* ~/pyb/
source ~/gpu-env.sh
export PYTHONPATH=$HOME/pyb:$PYTHONPATH PYTHONUNBUFFERED=1
nvidia-smi --query-gpu=name,memory.total --format=csv,noheader | tee $OUT/gpu.txt
nproc | tee -a $OUT/gpu.txt; lscpu | grep "Model name" | tee -a $OUT/gpu.txt
python -c "import torch, warp, newton, torchrl; print('torch', torch.__version__, 'warp', warp.__version__, 'newton', newton.__version__, 'torchrl', torchrl.__version__)" | tee -a $OUT/gpu.txt
echo "install done at $(( $(date +%s) - T0 )) s" | tee -a $OUT/gpu.txt
bash scripts/gpu/sweep.sh ${SWEEP_SECONDS:-400} $(( 540 - ($(date +%s) - T0) )) &
SWEEP=$!
timeout -s INT ${ENV_SECONDS:-150} python scripts/bench_env.py --device cuda --num-envs 1024 4096 16384 --steps 200 2>&1 | grep -v "^Module" | tee $OUT/bench_env.txt
LEFT=$(( 480 - ($(date +%s) - T0) ))
echo "creature runs get $LEFT s" | tee -a $OUT/gpu.txt
bash scripts/gpu/creatures.sh $LEFT $(( 550 - ($(date +%s) - T0) ))
wait $SWEEP
bash scripts/gpu/collect.sh
echo "call done at $(( $(date +%s) - T0 )) s" | tee -a $OUT/gpu.txt
