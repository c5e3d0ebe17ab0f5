"""Helpers for the command-line tests: run ``./whitted render``, read images back."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
SAMPLES = ROOT / "sample_blends"
HERE = Path(__file__).resolve().parent
READ_IMAGE = """
import sys, bpy, numpy as np
image = bpy.data.images.load(sys.argv[1])
pixels = np.empty(image.size[0] * image.size[1] * image.channels, np.float32)
image.pixels.foreach_get(pixels)
np.save(sys.argv[2], pixels.reshape(image.size[1], image.size[0], image.channels))
"""


def run_cli(*args: str | Path, cwd: Path) -> subprocess.CompletedProcess[str]:
    """``./whitted render ARGS`` in ``cwd``; output captured as text."""
    return run_cli_command("render", *args, cwd=cwd)


def run_cli_command(command: str, *args: str | Path, cwd: Path) -> subprocess.CompletedProcess[str]:
    """``./whitted COMMAND ARGS`` in ``cwd``; output captured as text."""
    return subprocess.run(
        [str(ROOT / "whitted"), command, *map(str, args)],
        check=False,
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=300,
        stdin=subprocess.DEVNULL,
    )


def error_lines(result: subprocess.CompletedProcess[str]) -> list[str]:
    """Our error lines on stderr (Blender may print its own messages around them)."""
    return [line for line in result.stderr.splitlines() if line.startswith("whitted: error:")]


def read_image(path: Path) -> np.ndarray:
    """Pixels of an image file as (height, width, channels) float32, read by Blender."""
    npy = path.with_suffix(".npy")
    subprocess.run(
        [sys.executable, "-c", READ_IMAGE, str(path), str(npy)], check=True, capture_output=True
    )
    return np.load(npy)
