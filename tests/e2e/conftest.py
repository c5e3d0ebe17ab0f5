"""Fixtures for the command-line tests: a CLI runner in a temporary directory, tiny scenes."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest
from cli_support import HERE, run_cli

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))  # blender_support, in tests/


@pytest.fixture
def cli(tmp_path: Path) -> Callable[..., subprocess.CompletedProcess[str]]:
    """Runs the command line in a fresh temporary directory."""
    return lambda *args: run_cli(*args, cwd=tmp_path)


@pytest.fixture(scope="session")
def make_blend(tmp_path_factory: pytest.TempPathFactory) -> Callable[..., Path]:
    """Builds a test scene of a kind (see cli_scenes.py) in a temporary directory."""

    def make(kind: str, marker_dir: Path | None = None) -> Path:
        out = tmp_path_factory.mktemp(kind) / f"{kind}.blend"
        args = [str(marker_dir)] if marker_dir else []
        subprocess.run(
            [sys.executable, str(HERE / "cli_scenes.py"), kind, str(out), *args],
            check=True,
            capture_output=True,
        )
        return out

    return make
