#!/usr/bin/env bash
# here, after the GPU staging step (outside this repository) wrote .gpu/1 and .gpu/2: the GPU image has no
# pybullet, so put its DeepMimic clips and a getDataPath() into the last staged part (.gpu/2/pyb), which call2.sh
# puts on the device's PYTHONPATH.
set -euo pipefail
src=$(python -c "import pybullet_data; print(pybullet_data.getDataPath())")
dst=.gpu/2/pyb/pybullet_data
mkdir -p $dst/data && cp -r $src/data/motions $dst/data/
printf 'import os\n\ndef getDataPath():\n    return os.path.dirname(__file__)\n' > $dst/__init__.py
du -sh .gpu/2/pyb
