"""Tests through real Blender: make tests/blender_support.py importable, load the add-on."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import blender_support


@pytest.fixture(scope="session")
def addon():
    return blender_support.load_addon()
