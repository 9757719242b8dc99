#!/usr/bin/env bash
# Pack metrics, configs and filtered logs (not checkpoints) of the runs in /tmp/gpu into $OUT/results.tar.gz
# (a call returns at most 8 files), and print the summary lines of every log.
stage=$(mktemp -d)/gpu
mkdir -p $stage
for r in /tmp/gpu/*/; do n=$(basename $r); mkdir -p $stage/$n; cp $r/metrics.csv $r/config.yaml $stage/$n/ 2>/dev/null; done
for l in /tmp/gpu/*.log; do
  { grep "before training" $l; grep -v "^Module\|it/s\]\|samples/s\]" $l | tail -40; } > $stage/$(basename $l)
  echo "== $l"; grep "before training\|training episode length\|stochastic training\|final NR\|Error" $l | tail -5
done
tar -C $(dirname $stage) -czf $OUT/results.tar.gz gpu
