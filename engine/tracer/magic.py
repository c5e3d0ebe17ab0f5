"""Blender's Magic Texture, as Cycles evaluates it, vectorised over points.

Three waves of the point, x = sin(5 (px + py + pz)), y = cos(5 (-px + py - pz)),
z = -cos(5 (-px - py + pz)); with a depth, each is scaled by the distortion d and then
up to ten turbulence steps each rewrite one of them from all three (the table below,
Cycles' order), scaling by d again. The colour is 1/2 - (x, y, z) / 2d (d != 0).
"""

from __future__ import annotations

import numpy as np

# (coordinate rewritten, sign, function, signs of x, y, z in its argument) per step
STEPS = (
    (1, -1.0, np.cos, (1, -1, 1)),
    (0, 1.0, np.cos, (1, -1, -1)),
    (2, 1.0, np.sin, (-1, -1, -1)),
    (0, -1.0, np.cos, (-1, 1, -1)),
    (1, -1.0, np.sin, (-1, 1, 1)),
    (1, -1.0, np.cos, (-1, 1, 1)),
    (0, 1.0, np.cos, (1, 1, 1)),
    (2, 1.0, np.sin, (1, 1, -1)),
    (0, -1.0, np.cos, (-1, -1, 1)),
    (1, -1.0, np.sin, (1, -1, 1)),
)
MAX_DEPTH = len(STEPS)


def magic(p: np.ndarray, depth: int, distortion: float) -> np.ndarray:
    """The Magic Texture's colour (n, 3) at points ``p`` (n, 3), already multiplied by the
    node's Scale, with ``depth`` turbulence steps (0 to 10)."""
    px, py, pz = p[:, 0], p[:, 1], p[:, 2]
    xyz = [np.sin((px + py + pz) * 5.0), np.cos((-px + py - pz) * 5.0)]
    xyz.append(-np.cos((-px - py + pz) * 5.0))
    d = float(distortion)
    if depth > 0:
        xyz = [c * d for c in xyz]
        for target, sign, wave, (sx, sy, sz) in STEPS[: min(int(depth), MAX_DEPTH)]:
            argument = sx * xyz[0] + sy * xyz[1] + sz * xyz[2]
            xyz[target] = sign * wave(argument) * d
    if d != 0.0:
        xyz = [c / (2.0 * d) for c in xyz]
    return 0.5 - np.stack(xyz, axis=1)
