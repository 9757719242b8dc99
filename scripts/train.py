"""Train a DeepMimic policy with PPO.

    python scripts/train.py                                   # humanoid walk, CPU defaults
    python scripts/train.py env.num_envs=4096 env.device=cuda:0
    python scripts/train.py -m env.rsi=true,false env.et=true,false   # RSI / ET ablation, 4 seeded jobs
    python scripts/train.py resume=outputs/2026-01-01/12-00-00      # continue a run (dir or checkpoint file)
    torchrun --nproc_per_node=4 scripts/train.py env.device=cuda env.num_envs=4096   # data-parallel, 4 GPUs

Under torchrun each rank runs ``env.num_envs`` envs (on ``cuda:LOCAL_RANK`` when env.device is cuda, NCCL; gloo on
CPU); rank 0 alone logs, evaluates and writes the run directory (Hydra's files included). No ``-m`` sweeps under
torchrun. A run may be resumed with any number of processes.

Logs (``train.log``), checkpoints and the resolved config go to the run directory (``run_dir``, default Hydra's
output dir). A resumed run continues in its own directory with its own config: the command line may change only
``mimic.config.RESUME_SAFE_KEYS`` (budgets, evaluation, logging, checkpointing, device), and the budgets are totals
over the whole run. Ctrl-C saves a checkpoint and exits; a second Ctrl-C exits at once. Errors a user can fix are
one line on stderr and exit status 1 (``--debug`` or ``HYDRA_FULL_ERROR=1`` shows the traceback); a failed or empty
invocation leaves no run directory.
"""

from mimic.commands.train import main

if __name__ == "__main__":
    raise SystemExit(main())
