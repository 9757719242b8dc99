# mimic entry config. Schema (types, every allowed key): mimic/config.py, registered as `base_config`.
# `_self_` comes right after the schema so that the groups below (e.g. conf/task/heading.yaml, a `# @package
# _global_` file that also sets reward options) override the values of this file, not the other way round.
defaults:
  - base_config
  - _self_
  - character: humanoid
  - skill: walk
  - reward: paper
  - task: none  # after reward: a task may set reward options (conf/task/heading.yaml)
  - algo: ppo
  - override hydra/job_logging: disabled  # scripts/train.py writes the run's train.log itself (mimic/cli.py)

seed: 0
resume: null  # a run directory or a checkpoint file to continue from
run_dir: null  # null: Hydra's output directory (or, when resuming, the resumed run's directory)

env:
  num_envs: 128  # CPU default (four MuJoCo shards of 32 on two threads); GPU runs use thousands
  device: cpu
  rsi: true  # reference state initialisation
  et: true  # early termination
  policy_hz: 30  # paper: 30 Hz control
  substeps: 8  # physics substeps per policy step (240 Hz physics)
  time_limit_s: 20.0  # paper: episodes up to 20 s
  eval_horizon_s: 10.0  # evaluation episode length for looping clips
  layout: auto
  shard_size: 32
  sim_threads: 2  # CPU: threads that step the MuJoCo shards in parallel (mj_step releases the GIL)
  # MuJoCo's solver caps (null: Newton's defaults, 100 iterations / 50 line-search; MimicKit uses 100/50 at 240 Hz,
  # mjlab 10/20 at 200 Hz). Their effect on speed and learning: benchmarks/CPU.md, benchmarks/GPU.md.
  solver_iterations: null
  solver_ls_iterations: null
  njmax: 200  # GPU: constraint rows per world (MuJoCo-Warp preallocates)
  nconmax: 100  # GPU: contacts per world (40 overflowed for lying humanoids)
  # The policy also sees the action that reproduces the next reference pose (MimicKit-style target observation;
  # not in the paper, whose policy sees only the phase: set false for the paper's observation).
  reference_action_obs: true
  # The policy's action is added to that reference action, so an untrained policy tracks the clip open-loop and
  # learns corrections (a residual policy; not in the paper, whose action is the PD target itself: set false).
  # Humanoid walk, CPU, per sample at std 0.03: episode length 46 and reward 0.44/step after 512k samples against
  # 31 and 0.20 without it (benchmarks/CPU.md).
  residual_action: true

train:
  steps_per_env: 16  # T; one iteration = num_envs * T samples (2048 on the CPU default)
  # Budgets are totals over the whole run, across resumes (a resume with max_iterations=100 stops at iteration 100).
  max_iterations: null
  max_samples: null
  max_wall_seconds: null
  eval_every: 10
  eval_episodes: 8
  checkpoint_every: 50  # iterations
  checkpoint_every_s: 60  # and seconds of wall-clock: a crash loses at most about this much training
  keep_checkpoints: 3  # ~19 MB each at the default network sizes (weights and Adam's two moments)
  log_every: 10

hydra:
  job:
    chdir: false  # stay in the launch directory; the run directory comes from HydraConfig
  run:
    # run_dir if set, else the resumed run's directory, else outputs/<date>/<time> (mimic/config.py)
    dir: ${mimic_run_dir:${run_dir},${resume},'outputs/${now:%Y-%m-%d}/${now:%H-%M-%S}'}
  # .hydra/ records how a run was started: not rewritten by a resume or by a start refused on a run's directory
  output_subdir: ${mimic_hydra_subdir:${run_dir},${resume}}
