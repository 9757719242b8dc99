"""What evaluation costs a training run: the wall-clock of N iterations with evaluation every ``eval_every`` (the
default) against the same N iterations without it, for in-process and background evaluation (the bar: evaluation
at most 10% of the wall-clock).

    python scripts/bench_eval_cost.py --device cuda --num-envs 4096 --iterations 60
    python scripts/bench_eval_cost.py --iterations 20                    # CPU defaults

Each mode runs the Trainer's own loop (``Trainer.run``, so the evaluation hand-over, polling and the wait for the
last evaluation all count), after untimed warm-up iterations that compile and fill caches.
"""

from mimic.commands.bench_eval_cost import main

if __name__ == "__main__":
    raise SystemExit(main())
