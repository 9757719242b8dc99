"""Put a trained run's policy into the repository as a shipped policy (assets/policies/<character>/<skill>.pt): the
run's newest valid checkpoint (or a given file), slimmed to actor, critic and config in float16.

    python scripts/ship_policy.py run=/tmp/skills/backflip name=humanoid/backflip
    python scripts/ship_policy.py checkpoint=FILE name=trex/walk

Afterwards ``python scripts/replay.py policy=humanoid/backflip`` plays it, and tests/test_shipped_policies.py checks
that it stays up.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from mimic.cli import one_line_errors, take_debug_flag  # noqa: E402

USAGE = __doc__.split("\n\n")[1]


def main(argv: list[str] | None = None) -> Path:
    from mimic.algos.checkpoint import slim_checkpoint_bytes
    from mimic.algos.policy_io import SHIPPED_POLICIES, load_run_state

    args = dict(item.partition("=")[::2] for item in (sys.argv[1:] if argv is None else argv))
    unknown = set(args) - {"run", "checkpoint", "name"}
    if unknown or "name" not in args or not ({"run", "checkpoint"} & set(args)):
        raise SystemExit(f"usage:\n{USAGE}")
    name = args["name"]
    if name.count("/") != 1 or not all(part.replace("_", "").isalnum() for part in name.split("/")):
        raise SystemExit(f"name={name}: expected character/skill (letters, digits, '_')")
    source, state = load_run_state(args.get("checkpoint") or args["run"])
    out = SHIPPED_POLICIES / f"{name}.pt"
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(".pt.tmp")
    tmp.write_bytes(slim_checkpoint_bytes(state))
    os.replace(tmp, out)
    print(f"shipped {source} (iteration {state['iteration']}, {state['samples']} samples) as {name}: {out} "
          f"({out.stat().st_size / 2**20:.1f} MiB)")
    return out


if __name__ == "__main__":
    sys.argv = take_debug_flag(sys.argv)
    with one_line_errors():
        main()
