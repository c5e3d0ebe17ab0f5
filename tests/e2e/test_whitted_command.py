"""The ``./whitted`` command itself: usage errors and the test runner's "no tests" rule."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from cli_support import ROOT, run_cli_command


def whitted(*args: str) -> subprocess.CompletedProcess[str]:
    """``./whitted ARGS`` in the repository root."""
    return run_cli_command(*args, cwd=ROOT)


def test_unknown_subcommand_prints_usage_and_fails():
    result = whitted("paint")
    assert result.returncode == 1
    assert result.stderr.startswith("whitted: usage: ./whitted render")


def test_help_lists_the_subcommands():
    result = whitted("help")
    assert result.returncode == 0
    assert all(f"./whitted {name}" in result.stdout for name in ("render", "compare", "test"))


def test_a_test_run_that_collects_no_tests_fails():
    ruff = Path(sys.executable).with_name("ruff")
    lint = subprocess.run([ruff, "check", "--quiet"], check=False, cwd=ROOT, capture_output=True)
    if lint.returncode:
        pytest.skip("ruff check fails, and ./whitted test stops there before pytest")
    result = whitted("test", "tests/e2e/cli_scenes.py")
    assert result.returncode != 0
    assert "whitted: pytest collected no tests" in result.stderr
