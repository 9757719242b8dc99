"""Put a trained run's policy into the repository as a shipped policy (assets/policies/<character>/<skill>.pt): the
run's newest valid checkpoint (or a given file), slimmed to actor, critic and config in float16.

    python scripts/ship_policy.py run=/tmp/skills/backflip name=humanoid/backflip
    python scripts/ship_policy.py checkpoint=FILE name=trex/walk

Afterwards ``python scripts/replay.py policy=humanoid/backflip`` plays it, and tests/test_shipped_policies.py checks
that it stays up.
"""

from mimic.commands.ship_policy import main

if __name__ == "__main__":
    raise SystemExit(main())
