"""The ``key=value`` dialect of the programs that play a trained run or policy (replay, view, export,
ship_policy): Hydra's form for what names the run and how to play it, without Hydra's config composition."""

from __future__ import annotations

from collections.abc import Collection

HELP_FLAGS = ("-h", "--help")


def key_value_arguments(argv: list[str], keys: Collection[str], usage: str, help_text: str | None = None
                        ) -> dict[str, str]:
    """``key=value`` arguments as a dict; ``-h`` / ``--help`` -> ``help_text`` (else ``usage``) on stdout and
    ``SystemExit(0)``; an unknown or malformed argument -> ``SystemExit`` with it and ``usage``."""
    if any(item in HELP_FLAGS for item in argv):
        print(help_text or usage)
        raise SystemExit(0)
    pairs = [item.partition("=") for item in argv]
    unknown = [key + sep + value for key, sep, value in pairs if not sep or key not in keys]
    if unknown:
        raise SystemExit(f"unknown argument {unknown[0]!r}\nusage:\n{usage}")
    return {key: value for key, _, value in pairs}


def run_arguments(argv: list[str], keys: Collection[str], usage: str, program: str, help_text: str | None = None
                  ) -> dict[str, str]:
    """:func:`key_value_arguments` of a program that plays a run (``run=<dir>``, ``checkpoint=<file>`` or
    ``policy=`` a shipped policy's name required); neither source -> ``SystemExit`` with the message and ``usage``."""
    args = key_value_arguments(argv, keys, usage, help_text)
    if not ({"run", "checkpoint", "policy"} & args.keys()):
        raise SystemExit(f"{program} needs run=<dir>, checkpoint=<file> or policy=<character/skill>\nusage:\n{usage}")
    return args
