# A composite policy (DeepMimic sec. 8): four independently trained humanoid experts, combined at run time by their
# values, p_i(s) = exp(V_i(s) / T) / sum_j exp(V_j(s) / T) (mimic/algos/composite.py). Each expert is a run of one
# clip and no task (python scripts/train.py skill=<it> run_dir=<root>/<it>); the first one's clip start is where
# the character begins. Played by:
#   python scripts/replay.py composite=walk_getup push=3.0 push_at=2     (MP4, the acting expert on screen)
#   python scripts/bench_multiskill.py composite walk_getup              (get up and walk on after a push)
experts: [walk, getup_faceup, getup_facedown, run]  # run directories under root (each: its newest valid checkpoint)
root: runs/multiskill  # where the relative expert paths are (null: the current directory)
temperature: 1.0  # T, in units of the values (returns of per-step rewards in [0, 1], at most 1 / (1 - gamma) = 20)
selection: argmax  # the expert of the largest p_i acts (sample: one drawn from p each step; mix: sum_i p_i a_i)
