#!/usr/bin/env bash
# call 2 (carry .gpu/2): install, bench_env on the GPU, then the GPU tests next to the three creatures' heading
# runs. Everything stops by ~500 s (KILL_AT) with a checkpoint.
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
# The GPU image's warp has no CPU compiler (runtime.llvm is None), so only GPU work runs there.
timeout -s INT ${ENV_SECONDS:-300} python scripts/bench_env.py --device cuda --num-envs 4096 16384 --steps 200 2>&1 | grep -v "^Module" | tee $OUT/bench_env.txt
(timeout 150 python -m pytest -m gpu -q -x -p no:cacheprovider --ignore tests/test_render.py 2>&1 | tail -15 > $OUT/pytest_gpu.txt) &
TESTS=$!
LEFT=$(( ${TRAIN_UNTIL:-430} - ($(date +%s) - T0) ))
echo "creature runs get $LEFT s" | tee -a $OUT/gpu.txt
bash scripts/gpu/creatures.sh $LEFT $(( ${KILL_AT:-490} - ($(date +%s) - T0) ))
wait $TESTS
bash scripts/gpu/collect.sh
echo "call done at $(( $(date +%s) - T0 )) s" | tee -a $OUT/gpu.txt
