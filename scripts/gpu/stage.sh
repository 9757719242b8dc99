#!/usr/bin/env bash
# Here, before a lease: stage what the GPU machine lacks into .gpu/ (ignored by git), in parts that each fit one
# device call beside the working tree (64 MiB a call in all): the Python packages (../shared/gpu/stage.sh: .gpu/1,
# .gpu/2, ...) and, in the last part, the DeepMimic clips of pybullet_data, which that machine has no pybullet
# for (put on its PYTHONPATH by install.sh). usage (from the project root): bash scripts/gpu/stage.sh
set -euo pipefail
limit=$(( 64 * 1024 * 1024 ))
tree=$(git ls-files -z | xargs -0 du -cb | tail -1 | cut -f1)
# what travels besides the parts: the tracked tree, 2 MiB of clips and a margin for untracked files
part_mb=$(( (limit - tree) / 1048576 - 4 ))
[ $part_mb -ge 8 ] || { echo "the tracked tree ($tree bytes) leaves no room for staged parts in a call"; exit 2; }
PART_MB=${PART_MB:-$part_mb} bash ../shared/gpu/stage.sh
last=$(ls -d .gpu/*/ | sort -V | tail -1)
src=$(python -c "import pybullet_data; print(pybullet_data.getDataPath())")
dst=${last}pyb/pybullet_data
mkdir -p $dst/data && cp -r "$src/data/motions" $dst/data/
printf 'import os\n\n\ndef getDataPath():\n    return os.path.dirname(__file__)\n' > $dst/__init__.py
for part in $(ls -d .gpu/*/ | sort -V); do
  size=$(du -sb "$part" | cut -f1)
  echo "$part: $size bytes + the tracked tree $tree = $(( size + tree )) of $limit a call"
done
