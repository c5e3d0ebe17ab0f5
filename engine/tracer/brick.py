"""Blender's Brick Texture, as Cycles evaluates it, vectorised over points.

Rows of height ``row_height`` (metres of texture space, after the Scale) hold bricks of
``brick_width``; every ``offset_frequency``-th row is shifted by ``offset`` of a brick and
every ``squash_frequency``-th row's bricks are ``squash`` times as wide (C remainders:
rows below 0 count as Cycles counts them). Each brick's tint (between Color1 and Color2)
comes from Cycles' integer ``brick_noise`` of its row and column, plus ``bias``; the
mortar factor is 1 within ``mortar_size`` of a brick's edge, easing to 0 over the
``mortar_smooth`` share of that band (a smoothstep).
"""

from __future__ import annotations

import numpy as np

_MASK31 = 0x7FFFFFFF


def brick_noise(n: np.ndarray) -> np.ndarray:
    """Cycles' ``brick_noise`` of uint32 seeds ``n``: a value in [0, 1)."""
    n = (n.astype(np.uint64) + np.uint64(1013)) & np.uint64(_MASK31)
    n = (n >> np.uint64(13)) ^ n
    with np.errstate(over="ignore"):
        nn = n * (n * n * np.uint64(60493) + np.uint64(19990303)) + np.uint64(1376312589)
    return 0.5 * ((nn & np.uint64(_MASK31)).astype(np.float64) / 1073741824.0)


def brick(
    p: np.ndarray,
    mortar_size: float,
    mortar_smooth: float,
    bias: float,
    brick_width: float,
    row_height: float,
    offset: float,
    offset_frequency: int,
    squash: float,
    squash_frequency: int,
) -> tuple[np.ndarray, np.ndarray]:
    """Each point's brick tint (n,) in [0, 1] and mortar factor (n,) in [0, 1] at points
    ``p`` (n, 3), already multiplied by the Scale (only x and y are read). Bricks of no
    width or height (or whose squash leaves none) are all mortar."""
    if brick_width * row_height * (squash if offset_frequency and squash_frequency else 1) == 0:
        return np.zeros(len(p)), np.ones(len(p))
    row = np.floor(p[:, 1] / row_height).astype(np.int64)
    width = np.full(len(p), float(brick_width))
    shift = np.zeros(len(p))
    if offset_frequency and squash_frequency:
        width = np.where(np.fmod(row, squash_frequency) != 0, brick_width, brick_width * squash)
        shift = np.where(np.fmod(row, offset_frequency) != 0, 0.0, width * offset)
    column = np.floor((p[:, 0] + shift) / width).astype(np.int64)
    x = p[:, 0] + shift - width * column
    y = p[:, 1] - row_height * row
    seed = ((row << 16) + (column & 0xFFFF)) & 0xFFFFFFFF  # C's int arithmetic, as uint
    tint = np.clip(brick_noise(seed) + bias, 0.0, 1.0)
    edge = np.minimum(np.minimum(x, y), np.minimum(width - x, row_height - y))
    if mortar_smooth == 0.0:
        mortar = np.where(edge >= mortar_size, 0.0, 1.0)
    else:
        with np.errstate(divide="ignore", invalid="ignore"):
            depth = 1.0 - edge / mortar_size
            t = depth / mortar_smooth
        eased = np.where(depth < mortar_smooth, t * t * (3.0 - 2.0 * t), 1.0)
        mortar = np.where(edge >= mortar_size, 0.0, eased)
    return tint, mortar
