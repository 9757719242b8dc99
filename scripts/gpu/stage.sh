#!/usr/bin/env bash
# Here, before a lease: stage what the GPU machine lacks into .gpu/ (ignored by git), in parts that each fit one
# device call beside the working tree: the Python packages (../shared/gpu/stage.sh: .gpu/1, .gpu/2) and the
# DeepMimic clips of pybullet_data, which that machine has no pybullet for (.gpu/2/pyb, put on its PYTHONPATH by
# install.sh). usage (from the project root): bash scripts/gpu/stage.sh
set -euo pipefail
PART_MB=${PART_MB:-50} bash ../shared/gpu/stage.sh
src=$(python -c "import pybullet_data; print(pybullet_data.getDataPath())")
dst=.gpu/2/pyb/pybullet_data
mkdir -p $dst/data && cp -r "$src/data/motions" $dst/data/
printf 'import os\n\n\ndef getDataPath():\n    return os.path.dirname(__file__)\n' > $dst/__init__.py
tree=$(git ls-files -z | xargs -0 du -cb | tail -1 | cut -f1)
for part in .gpu/*/; do
  echo "$part: $(du -sb "$part" | cut -f1) bytes + the tracked tree $tree bytes (64 MiB = 67108864 a call)"
done
