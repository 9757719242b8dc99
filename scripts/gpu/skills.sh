#!/usr/bin/env bash
# GPU: training runs, all at once on the one GPU, each in its own process under one bench_skills.py supervisor
# started in its own session (setsid) so it outlives the call that started it; later calls only watch. A run whose
# directory holds checkpoints resumes. The old code's walk (carried as .old/, a `git archive` of the commit before
# the trust-region fix) trains beside the Table 2 sets for the before/after curve.
# usage: SET=<set> skills.sh SECONDS   (training seconds per run; env: ROOT, default /tmp/skills). Sets:
#   all (default): Table 2, 17 clips + the old walk    core: 7 headline clips and three heading runs + the old walk
#   small: 5 runs + the old walk    short: 7 runs    heading2: the T-Rex heading, new reward against the paper's
#   ship: the policies issue 20 ships, strike, throw and heading    brief: T-Rex heading, walk, strike (~12 min)
S=$1; ROOT=${ROOT:-/tmp/skills}
mkdir -p $ROOT
common="train.eval_every=25 train.log_every=25"
big=4096; small=1024
trex_heading="character=trex skill=walk task=heading env.num_envs=$big"
paper_heading="$trex_heading task.reward_form=paper task.velocity=root task.speed_reference=absolute"
runs=()
add() { local name=$1; shift; runs+=(--run "$name $S $*"); }
case "${SET:-all}" in
  small)
    add walk env.num_envs=$big; add walk_kl01 skill=walk algo.desired_kl=0.1 env.num_envs=$big
    add backflip env.num_envs=$big; add backflip_no_rsi skill=backflip env.rsi=false env.num_envs=$big
    add run env.num_envs=$big ;;
  heading2)
    add heading_trex $trex_heading; add heading_trex_paper $paper_heading
    common="train.eval_every=10 train.log_every=10"; touch $ROOT/no_old ;;
  short)
    for c in walk run spinkick backflip; do add $c env.num_envs=$big; done
    add backflip_no_rsi skill=backflip env.rsi=false env.num_envs=$big
    add heading_trex $trex_heading; add heading_trex_paper $paper_heading; touch $ROOT/no_old ;;
  core)
    for c in walk run spinkick backflip; do add $c env.num_envs=$big; done
    add backflip_no_rsi skill=backflip env.rsi=false env.num_envs=$big
    for c in cartwheel getup_faceup; do add $c env.num_envs=$big; done
    add heading_trex $trex_heading; add heading_trex_paper $paper_heading
    add heading_humanoid skill=walk task=heading env.num_envs=$big ;;
  ship)
    for c in walk run spinkick backflip cartwheel; do add $c env.num_envs=$big; done
    add strike skill=spinkick task=strike env.num_envs=$big; add throw skill=throw task=throw env.num_envs=$big
    add heading_trex $trex_heading; add heading_humanoid skill=walk task=heading env.num_envs=$big
    touch $ROOT/no_old ;;
  brief)
    add heading_trex $trex_heading; add walk env.num_envs=$big; add strike skill=spinkick task=strike env.num_envs=$big
    common="train.eval_every=10 train.log_every=10"; touch $ROOT/no_old ;;
  all)
    add walk env.num_envs=$big; add walk_kl01 skill=walk algo.desired_kl=0.1 env.num_envs=$big
    for c in run spinkick backflip; do add $c env.num_envs=$big; done
    add backflip_no_rsi skill=backflip env.rsi=false env.num_envs=$big
    for c in cartwheel crawl getup_faceup; do add $c env.num_envs=$big; done
    for c in getup_facedown jump kick punch roll spin dance_a dance_b; do add $c env.num_envs=$small; done ;;
  *) echo "unknown SET=$SET"; exit 2 ;;
esac
OMP_NUM_THREADS=1 setsid nohup python scripts/bench_skills.py train --root $ROOT --device cuda --print-every 60 \
  "${runs[@]}" -- $common > $ROOT/supervisor.log 2>&1 < /dev/null &
if [ -d .old ] && [ ! -e $ROOT/no_old ]; then
  extra=""; [ -d $ROOT/walk_before/checkpoints ] && extra="resume=$ROOT/walk_before"
  (cd .old && OMP_NUM_THREADS=1 PYTHONUNBUFFERED=1 setsid nohup python scripts/train.py skill=walk \
     run_dir=$ROOT/walk_before hydra.run.dir=$ROOT/walk_before/hydra train.max_wall_seconds=$S env.device=cuda \
     env.num_envs=$big train.checkpoint_every=25 $common $extra >> $ROOT/walk_before.log 2>&1 < /dev/null &)
fi
echo "skills started at $(date +%s)" > $ROOT/started
