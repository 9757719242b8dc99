# mimic entry config: which option of each group a run uses. Every other default is in the schema
# (mimic/config/schema.py, registered as `base_config`), which also says where each key's value comes from.
defaults:
  - base_config
  - _self_
  - skill: walk
  - reward: deepmimic_release  # the reward Table 2 was measured with (benchmarks/RECIPE.md); reward=paper: eq. 5-9
  # after reward: an option's defaults list overrides only groups listed before it, so a character may pick its reward
  # (`- override /reward@_global_.reward: <option>` in conf/character/<name>.yaml; reward= on the command line wins)
  - character: humanoid
  - terrain: flat  # the plane; stairs | gaps | mixed | beam: strips of obstacles (mimic/envs/terrain.py)
  - task: none  # after reward: a task may set reward options (conf/task/heading.yaml)
  - algo: ppo
  - override hydra/job_logging: disabled  # scripts/train.py writes the run's train.log itself (mimic/cli.py)

hydra:
  job:
    chdir: false  # stay in the launch directory; the run directory comes from HydraConfig
  run:
    # run_dir if set, else the resumed run's directory, else outputs/<date>/<time> (mimic/config/store.py)
    dir: ${mimic_run_dir:${run_dir},${resume},'outputs/${now:%Y-%m-%d}/${now:%H-%M-%S}'}
  # .hydra/ records how a run was started: not rewritten by a resume or by a start refused on a run's directory
  output_subdir: ${mimic_hydra_subdir:${run_dir},${resume}}
