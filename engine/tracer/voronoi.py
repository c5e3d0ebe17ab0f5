"""Blender's Voronoi Texture (3D, F1, Euclidean), as Cycles evaluates it, vectorised.

Space is cut into unit cells; each cell holds one feature point, its corner plus
``randomness`` times a random offset in [0, 1]^3, and a random colour, both from the PCG
3D hash of the cell's integer coordinates (Jarzynski and Olano 2020, in Cycles' signed
form: 32-bit wrapping products, arithmetic shifts, the top bit cleared, divided by
2^31 - 1). A point's Distance is the one to the nearest feature point among its own and
the 26 neighbouring cells; its Color is that cell's colour. Integer arithmetic is int32
as in Cycles; the rest float64.
"""

from __future__ import annotations

import numpy as np

_I32 = np.int32
PCG_MULTIPLIER = 1664525
PCG_INCREMENT = 1013904223
HASH_MAX = float(0x7FFFFFFF)


def pcg3d(v: np.ndarray) -> np.ndarray:
    """Cycles' ``hash_pcg3d_i`` of int32 triples ``v`` (n, 3): non-negative int32 (n, 3)."""
    with np.errstate(over="ignore"):
        v = v.astype(_I32) * _I32(PCG_MULTIPLIER) + _I32(PCG_INCREMENT)
        x, y, z = v[:, 0].copy(), v[:, 1].copy(), v[:, 2].copy()
        x += y * z
        y += z * x
        z += x * y
        x ^= x >> 16
        y ^= y >> 16
        z ^= z >> 16
        x += y * z
        y += z * x
        z += x * y
    return np.stack([x, y, z], axis=1) & _I32(0x7FFFFFFF)


def cell_random(cells: np.ndarray) -> np.ndarray:
    """Cycles' ``hash_int3_to_float3``: (n, 3) in [0, 1] for integer cells (n, 3)."""
    return pcg3d(cells) / HASH_MAX


def voronoi_f1(p: np.ndarray, randomness: float) -> tuple[np.ndarray, np.ndarray]:
    """Distance (n,) to the nearest feature point and that cell's colour (n, 3) at points
    ``p`` (n, 3), already multiplied by the node's Scale."""
    randomness = float(np.clip(randomness, 0.0, 1.0))
    corner = np.floor(p)
    local = p - corner
    cell = corner.astype(np.int64).astype(_I32)
    nearest = np.full(p.shape[0], np.inf)
    chosen = np.zeros_like(cell)
    for dz in (-1, 0, 1):  # Cycles' order: the first of equal distances wins
        for dy in (-1, 0, 1):
            for dx in (-1, 0, 1):
                offset = np.array([dx, dy, dz], _I32)
                with np.errstate(over="ignore"):
                    neighbour = cell + offset
                feature = offset + cell_random(neighbour) * randomness
                distance = np.sqrt(((feature - local) ** 2).sum(axis=1))
                closer = distance < nearest
                nearest = np.where(closer, distance, nearest)
                chosen = np.where(closer[:, None], neighbour, chosen)
    return nearest, cell_random(chosen)
