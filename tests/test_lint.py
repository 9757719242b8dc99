"""The tree stays clean under the linter that pyproject.toml configures ([tool.ruff])."""

import importlib.util
import subprocess
import sys

import pytest

from mimic import PROJECT_ROOT


def test_ruff_finds_nothing_in_the_tree():
    # The ruff of this interpreter's environment, found whether or not that environment's bin/ is on PATH.
    if importlib.util.find_spec("ruff") is None:
        pytest.skip("ruff is not installed (pip install -e '.[test]' brings it)")
    done = subprocess.run([sys.executable, "-m", "ruff", "check", "--no-cache", "--output-format", "concise", "."],
                          cwd=PROJECT_ROOT, capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr
