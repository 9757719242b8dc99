#!/usr/bin/env bash
# Device side: start every run of scripts/gpu/sets/SET.txt at once on the one GPU, detached (setsid: they outlive
# the call), under one bench_skills.py supervisor; a run whose directory holds checkpoints resumes.
# usage: train_set.sh SET [OVERRIDE ...]   (overrides after the set's own common line apply to every run)
# A set file: '#' comments, one line 'common: OVERRIDE ...', then one run per line: NAME SECONDS [OVERRIDE ...].
set -uo pipefail
source ~/gpu-env.sh 2>/dev/null || [ -n "${LOCAL:-}" ] || { echo "not installed on this machine: start again from call 1"; exit 3; }
SET=${1:?usage: train_set.sh SET [OVERRIDE ...]}; shift
FILE=scripts/gpu/sets/$SET.txt; [ -f $FILE ] || { echo "no run set $FILE"; exit 2; }
ROOT=${ROOT:-/tmp/runs}; mkdir -p $ROOT
common=$(sed -n 's/^common: *//p' $FILE)
runs=(); while read -r line; do runs+=(--run "$line"); done < <(grep -v '^#\|^common:\|^ *$' $FILE)
OMP_NUM_THREADS=1 setsid nohup python scripts/bench_skills.py train --root $ROOT --device ${DEVICE:-cuda} --print-every ${PRINT_EVERY:-60} \
  "${runs[@]}" -- $common "$@" > $ROOT/supervisor.log 2>&1 < /dev/null &
echo $! > $ROOT/supervisor.pid
echo "started $(( ${#runs[@]} / 2 )) runs of $SET (supervisor process group $(cat $ROOT/supervisor.pid)); logs in $ROOT"
