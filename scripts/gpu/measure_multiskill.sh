#!/usr/bin/env bash
# Device side, the last call of a multiskill lease (sets/multiskill.txt): Ctrl-C the runs (each saves a checkpoint),
# measure the multi-skill bars with bench_multiskill.py on the GPU into $OUT/MULTISKILL.md (with MP4s), then pack.
set -uo pipefail
source ~/gpu-env.sh 2>/dev/null || [ -n "${LOCAL:-}" ] || { echo "not installed on this machine: start again from call 1"; exit 3; }
ROOT=${ROOT:-/tmp/runs}; DEVICE=${DEVICE:-cuda}
pgid=$(cat $ROOT/supervisor.pid 2>/dev/null)
[ -n "$pgid" ] && kill -INT -- -$pgid 2>/dev/null
for i in $(seq 90); do pgrep -f "scripts/train.py" > /dev/null || break; sleep 2; done
CARD=$(nvidia-smi --query-gpu=name --format=csv,noheader 2>/dev/null | head -1)
B="python scripts/bench_multiskill.py"; M=$OUT/MULTISKILL.md
$B heading --run $ROOT/heading_walk_turns --device $DEVICE --out $M --card "${CARD:-cpu}"
$B heading --run $ROOT/heading_walk_turns_sampled --device $DEVICE --out $M --card "${CARD:-cpu}"
$B selector --run $ROOT/selector --device $DEVICE --out $M --card "${CARD:-cpu}" --videos $OUT
$B composite walk_getup --root $ROOT --trials ${TRIALS:-64} --device $DEVICE --out $M --card "${CARD:-cpu}" --videos $OUT
python scripts/bench_skills.py pack --root $ROOT --out $OUT --max-mb 15 --max-files 4
