"""Small conversions from Blender values to plain numpy data."""

from __future__ import annotations

import numpy as np


def matrix(m) -> np.ndarray:
    """A mathutils 4x4 Matrix as a (4, 4) float64 array."""
    return np.array(m, dtype=np.float64).reshape(4, 4)


def rgb(color) -> tuple[float, float, float]:
    """The first three channels of a colour (RGB or RGBA) as floats."""
    return (float(color[0]), float(color[1]), float(color[2]))
