#!/usr/bin/env bash
# call 2 of a short lease (carry .gpu/2 and .new, right after calls 1a / 1b): install, `pytest -m gpu` on this
# snapshot, issue 15's evaluation cost on the idle GPU, then one T-Rex heading run alone on the GPU for
# HEADING_S seconds (issue 18's heading bar); its metrics come back in $OUT. env: HEADING_S (default 240)
set -uo pipefail
T0=$(date +%s)
source scripts/gpu/install.sh || exit 3
echo $T0 > /tmp/lease_t0
timeout 150 python -m pytest -m gpu -q -x -p no:cacheprovider --ignore tests/test_render.py --ignore tests/test_viewer.py \
  --ignore tests/test_viewer_browser.py 2>&1 | tail -15 | tee $OUT/pytest_gpu.txt
echo "pytest done at $(( $(date +%s) - T0 )) s" | tee -a $OUT/gpu.txt
[ "${EVAL_COST_IT:-100}" -gt 0 ] && timeout ${EVAL_COST_S:-200} python scripts/bench_eval_cost.py --device cuda --num-envs 4096 --iterations ${EVAL_COST_IT:-100} \
  --modes none background 2>&1 | grep -v "^Module\|%|" | tee $OUT/eval_cost.txt
echo "eval cost done at $(( $(date +%s) - T0 )) s" | tee -a $OUT/gpu.txt
[ "${HEADING_S:-240}" -gt 0 ] || { echo "call done at $(( $(date +%s) - T0 )) s" | tee -a $OUT/gpu.txt; exit 0; }
R=/tmp/heading/heading_trex
timeout $(( ${HEADING_S:-240} + 90 )) python scripts/train.py character=trex skill=walk task=heading env.device=cuda \
  env.num_envs=4096 train.max_wall_seconds=${HEADING_S:-240} train.eval_every=10 train.log_every=20 run_dir=$R \
  hydra.run.dir=$R/hydra 2>&1 | grep -v "%|" | tail -25 | tee $OUT/heading_trex.txt
cp $R/metrics.csv $OUT/heading_trex_metrics.csv 2>/dev/null
python - <<'P' 2>&1 | tee -a $OUT/heading_trex.txt
import csv, math
rows = [r for r in csv.DictReader(open("/tmp/heading/heading_trex/metrics.csv")) if r.get("eval_nr")]
for r in rows[-6:]:
    print({k: r[k] for k in ("iteration", "samples", "wall_s", "eval_nr", "eval_heading_error_deg",
                             "eval_speed", "eval_speed_error", "eval_episode_length") if k in r})
P
# its slim checkpoint comes back too, for probe_heading.py --run and replay here
python scripts/bench_skills.py pack --root /tmp/heading --out $OUT --max-mb 14
echo "call done at $(( $(date +%s) - T0 )) s" | tee -a $OUT/gpu.txt
