"""Where one training iteration's time goes: collection (policy, physics, reward, observation, the rest of the env
step, TorchRL's bookkeeping), the PPO update and an evaluation.

    python scripts/profile_iteration.py                                  # humanoid walk, CPU defaults
    python scripts/profile_iteration.py --device cuda --num-envs 4096    # GPU

Each timed part is wrapped so that the device is synchronised before and after it (on CUDA a part's time is then
its own, not the queue's); that adds a few syncs per step, so the total is a little above an unprofiled
iteration's, which is printed too. Collection time not inside a timed part is TorchRL's rollout bookkeeping
(TensorDict copies, step_mdp, the episode-counter transforms, stacking the batch).
"""

from mimic.commands.profile_iteration import main

if __name__ == "__main__":
    raise SystemExit(main())
