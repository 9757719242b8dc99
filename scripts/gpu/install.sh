#!/usr/bin/env bash
# Device side, first thing of the call that carries the last staged part (.gpu/N, after calls that carried
# .gpu/1 ... .gpu/N-1): unpack the staged packages and the clip shim, write ~/gpu-env.sh (source it in every later
# call) and record the machine in $OUT/gpu.txt.
last=$(ls -d .gpu/*/ 2>/dev/null | sort -V | tail -1)
[ -n "$last" ] && [ -f ${last}install.sh ] || { echo "no staged last part here: carry it (.gpu/N)"; exit 3; }
bash ${last}install.sh || exit 3
mkdir -p ~/pyb && cp -r ${last}pyb/* ~/pyb/
echo "export PYTHONPATH=\$HOME/pyb:\$PYTHONPATH PYTHONUNBUFFERED=1" >> ~/gpu-env.sh
source ~/gpu-env.sh
date +%s > /tmp/lease_t0
nvidia-smi --query-gpu=name,memory.total --format=csv,noheader | tee $OUT/gpu.txt
nproc | tee -a $OUT/gpu.txt; lscpu | grep "Model name" | tee -a $OUT/gpu.txt
python -c "import torch, warp, newton, torchrl; print('torch', torch.__version__, 'warp', warp.__version__, 'newton', newton.__version__, 'torchrl', torchrl.__version__)" | tee -a $OUT/gpu.txt
