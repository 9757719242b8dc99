#!/usr/bin/env bash
# Pack metrics, configs and filtered logs (not checkpoints) of /tmp/sweep and /tmp/gpu into $OUT/results.tar.gz
# (a call returns at most 8 files), and print the summary lines of every log.
stage=$(mktemp -d)
for d in /tmp/sweep /tmp/gpu; do
  [ -d $d ] || continue
  for r in $d/*/; do n=$(basename $r); mkdir -p $stage/$(basename $d)/$n; cp $r/metrics.csv $r/config.yaml $stage/$(basename $d)/$n/ 2>/dev/null; done
  for l in $d/*.log; do
    { grep "before training" $l; grep -v "^Module\|it/s\]\|samples/s\]" $l | tail -40; } > $stage/$(basename $d)/$(basename $l)
    echo "== $l"; grep "before training\|training episode length\|stochastic training\|final NR\|Error" $l | tail -5
  done
done
tar -C $stage -czf $OUT/results.tar.gz .
