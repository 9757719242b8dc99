"""Put a trained run's policy into the repository as a shipped policy (assets/policies/<character>/<skill>.pt): the
run's newest valid checkpoint (or a given file), slimmed to actor, critic and config in float16.

    python scripts/ship_policy.py run=/tmp/skills/backflip name=humanoid/backflip
    python scripts/ship_policy.py checkpoint=FILE name=trex/walk

Afterwards ``python scripts/replay.py policy=humanoid/backflip`` plays it, and tests/test_shipped_policies.py checks
that it stays up.
"""

from __future__ import annotations

from pathlib import Path

from mimic.cli import run_program
from mimic.commands.arguments import key_value_arguments

USAGE = __doc__.split("\n\n")[1]


def ship(argv: list[str]) -> Path:
    """The program without its exit status: the shipped file; errors raise."""
    from mimic.algos.checkpoint import atomic_write_bytes, slim_checkpoint_bytes
    from mimic.algos.policy_io import SHIPPED_POLICIES, load_run_state

    args = key_value_arguments(argv, {"run", "checkpoint", "name"}, USAGE, __doc__)
    if "name" not in args or not ({"run", "checkpoint"} & set(args)):
        raise SystemExit(f"usage:\n{USAGE}")
    name = args["name"]
    if name.count("/") != 1 or not all(part.replace("_", "").isalnum() for part in name.split("/")):
        raise SystemExit(f"name={name}: expected character/skill (letters, digits, '_')")
    source, state = load_run_state(args.get("checkpoint") or args["run"])
    out = atomic_write_bytes(slim_checkpoint_bytes(state), SHIPPED_POLICIES / f"{name}.pt")
    print(f"shipped {source} (iteration {state['iteration']}, {state['samples']} samples) as {name}: {out} "
          f"({out.stat().st_size / 2**20:.1f} MiB)")
    return out


def main(argv: list[str] | None = None) -> int:
    return run_program(ship, argv)
