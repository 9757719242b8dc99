# @package _global_
defaults:
  - /schema/task/skill_selector@task  # the schema of this task's keys (mimic.config.SkillSelectorTaskCfg)
  # the paper's reward: the released one compares the root's world position and heading, which this task moves
  # off the clip's own path (its end effectors and COM in the heading frame: reward: below)
  - override /reward: paper
  - _self_

# Skill selector (DeepMimic sec. 8): one policy performs the skill a one-hot goal requests; the env switches the
# request at random times (the user may too) and the reward imitates the requested clip, so transitions are learned:
#   python scripts/train.py skill=walk_run_jump_kick task=skill_selector
# Why a switch starts the new clip at phase 0: mimic/envs/tasks/skill_selector.py.
task:
  name: skill_selector
  imitation_weight: 1.0  # w_I: the reward is the imitation of the requested clip ...
  task_weight: 0.0  # w_G: ... with no task term of its own
  switch_interval_min_s: 2.0  # [s] a request holds for a uniform time in [min, max] per env, then switches
  switch_interval_max_s: 6.0  # [s] (both null: only the user switches)
  switch_phase: start  # the new clip starts at phase 0 (match: at the old clip's phase)

# A switch starts the new reference at its clip's own origin and heading: positions compare in the heading frame.
reward:
  terms:
    end_effector: {frame: heading}
    com: {frame: heading}
