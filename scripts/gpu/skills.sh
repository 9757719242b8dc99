#!/usr/bin/env bash
# GPU: issue 14's Table 2 runs, all at once on the one GPU, each in its own process under one bench_skills.py
# supervisor started in its own session (setsid) so it outlives the call that started it; later calls only watch.
# A run whose directory holds checkpoints resumes. The old code's walk (carried as .old/, a `git archive` of the
# commit before the trust-region fix) trains beside them for the before/after curve.
# usage: skills.sh SECONDS   (training seconds per run; env: ROOT, default /tmp/skills; SET=heading2: 2 T-Rex heading runs; SET=short: 7 runs; SET=small: 5 runs + the old
# walk; SET=core: 7 headline clips and three heading runs (T-Rex before/after the reward change, humanoid), 10 runs
# + the old walk, so each gets ~1/11 of the GPU)
S=$1; ROOT=${ROOT:-/tmp/skills}
mkdir -p $ROOT
common="train.eval_every=25 train.log_every=25"
big=4096; small=1024
if [ "${SET:-all}" = small ]; then
  # a short lease: the walk comparison (new defaults, desired_kl 0.1, the old code below) and the backflip ablation
  OMP_NUM_THREADS=1 setsid nohup python scripts/bench_skills.py train --root $ROOT --device cuda --print-every 60 \
    --run "walk $S env.num_envs=$big" --run "walk_kl01 $S skill=walk algo.desired_kl=0.1 env.num_envs=$big" \
    --run "backflip $S env.num_envs=$big" --run "backflip_no_rsi $S skill=backflip env.rsi=false env.num_envs=$big" \
    --run "run $S env.num_envs=$big" -- $common > $ROOT/supervisor.log 2>&1 < /dev/null &
elif [ "${SET:-all}" = heading2 ]; then
  # what a few minutes after the idle benchmarks can show: the T-Rex's heading, the paper's reward against the new one
  OMP_NUM_THREADS=1 setsid nohup python scripts/bench_skills.py train --root $ROOT --device cuda --print-every 60 \
    --run "heading_trex $S character=trex skill=walk task=heading env.num_envs=$big" \
    --run "heading_trex_paper $S character=trex skill=walk task=heading task.reward_form=paper task.velocity=root task.speed_reference=absolute env.num_envs=$big" \
    -- train.eval_every=10 train.log_every=10 > $ROOT/supervisor.log 2>&1 < /dev/null &
  touch $ROOT/no_old
elif [ "${SET:-all}" = brief ]; then
  # a lease of ~12 minutes: the heading bar (T-Rex), walk (learning per sample, a policy to ship) and strike
  OMP_NUM_THREADS=1 setsid nohup python scripts/bench_skills.py train --root $ROOT --device cuda --print-every 60 \
    --run "heading_trex $S character=trex skill=walk task=heading env.num_envs=$big" --run "walk $S env.num_envs=$big" \
    --run "strike $S skill=spinkick task=strike env.num_envs=$big" -- train.eval_every=10 train.log_every=10 \
    > $ROOT/supervisor.log 2>&1 < /dev/null &
  touch $ROOT/no_old
elif [ "${SET:-all}" = ship ]; then
  # the policies issue 20 ships (five humanoid skills, the T-Rex walk) and issue 18's heading and strike bars
  OMP_NUM_THREADS=1 setsid nohup python scripts/bench_skills.py train --root $ROOT --device cuda --print-every 60 \
    --run "walk $S env.num_envs=$big" --run "run $S env.num_envs=$big" --run "spinkick $S env.num_envs=$big" \
    --run "backflip $S env.num_envs=$big" --run "cartwheel $S env.num_envs=$big" \
    --run "strike $S skill=spinkick task=strike env.num_envs=$big" --run "throw $S skill=throw task=throw env.num_envs=$big" \
    --run "heading_trex $S character=trex skill=walk task=heading env.num_envs=$big" \
    --run "heading_humanoid $S skill=walk task=heading env.num_envs=$big" -- $common > $ROOT/supervisor.log 2>&1 < /dev/null &
  touch $ROOT/no_old
elif [ "${SET:-all}" = short ]; then
  # a lease of ~15 minutes: 7 runs, no old-code walk
  OMP_NUM_THREADS=1 setsid nohup python scripts/bench_skills.py train --root $ROOT --device cuda --print-every 60 \
    --run "walk $S env.num_envs=$big" --run "run $S env.num_envs=$big" --run "spinkick $S env.num_envs=$big" \
    --run "backflip $S env.num_envs=$big" --run "backflip_no_rsi $S skill=backflip env.rsi=false env.num_envs=$big" \
    --run "heading_trex $S character=trex skill=walk task=heading env.num_envs=$big" \
    --run "heading_trex_paper $S character=trex skill=walk task=heading task.reward_form=paper task.velocity=root task.speed_reference=absolute env.num_envs=$big" \
    -- $common > $ROOT/supervisor.log 2>&1 < /dev/null &
  touch $ROOT/no_old
elif [ "${SET:-all}" = core ]; then
  OMP_NUM_THREADS=1 setsid nohup python scripts/bench_skills.py train --root $ROOT --device cuda --print-every 60 \
    --run "walk $S env.num_envs=$big" --run "run $S env.num_envs=$big" --run "spinkick $S env.num_envs=$big" \
    --run "backflip $S env.num_envs=$big" --run "backflip_no_rsi $S skill=backflip env.rsi=false env.num_envs=$big" \
    --run "cartwheel $S env.num_envs=$big" --run "getup_faceup $S env.num_envs=$big" \
    --run "heading_trex $S character=trex skill=walk task=heading env.num_envs=$big" \
    --run "heading_trex_paper $S character=trex skill=walk task=heading task.reward_form=paper task.velocity=root task.speed_reference=absolute env.num_envs=$big" \
    --run "heading_humanoid $S skill=walk task=heading env.num_envs=$big" -- $common > $ROOT/supervisor.log 2>&1 < /dev/null &
else
OMP_NUM_THREADS=1 setsid nohup python scripts/bench_skills.py train --root $ROOT --device cuda --print-every 60 \
  --run "walk $S env.num_envs=$big" --run "walk_kl01 $S skill=walk algo.desired_kl=0.1 env.num_envs=$big" --run "run $S env.num_envs=$big" --run "spinkick $S env.num_envs=$big" \
  --run "backflip $S env.num_envs=$big" --run "backflip_no_rsi $S skill=backflip env.rsi=false env.num_envs=$big" \
  --run "cartwheel $S env.num_envs=$big" --run "crawl $S env.num_envs=$big" \
  --run "getup_faceup $S env.num_envs=$big" --run "getup_facedown $S env.num_envs=$small" \
  --run "jump $S env.num_envs=$small" --run "kick $S env.num_envs=$small" --run "punch $S env.num_envs=$small" \
  --run "roll $S env.num_envs=$small" --run "spin $S env.num_envs=$small" --run "dance_a $S env.num_envs=$small" \
  --run "dance_b $S env.num_envs=$small" -- $common > $ROOT/supervisor.log 2>&1 < /dev/null &
fi
if [ -d .old ] && [ ! -e $ROOT/no_old ]; then
  extra=""; [ -d $ROOT/walk_before/checkpoints ] && extra="resume=$ROOT/walk_before"
  (cd .old && OMP_NUM_THREADS=1 PYTHONUNBUFFERED=1 setsid nohup python scripts/train.py skill=walk \
     run_dir=$ROOT/walk_before hydra.run.dir=$ROOT/walk_before/hydra train.max_wall_seconds=$S env.device=cuda \
     env.num_envs=$big train.checkpoint_every=25 $common $extra >> $ROOT/walk_before.log 2>&1 < /dev/null &)
fi
echo "skills started at $(date +%s)" > $ROOT/started
