#!/usr/bin/env bash
# copy logs and metrics (not checkpoints) to $OUT
for d in /tmp/sweep /tmp/gpu; do
  [ -d $d ] || continue
  for r in $d/*/; do n=$(basename $r); mkdir -p $OUT/$(basename $d)/$n; cp $r/metrics.csv $r/config.yaml $OUT/$(basename $d)/$n/ 2>/dev/null; done
  for l in $d/*.log; do grep -v "^Module\|it/s\]\|samples/s\]" $l | tail -40 > $OUT/$(basename $d)/$(basename $l); done
done
