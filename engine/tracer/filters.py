"""Pixel reconstruction filters by importance sampling, as Cycles does.

Each camera sample's offset from the pixel centre is drawn from the filter's
distribution (separably in x and y) and every sample then has weight one, so a
pixel's value depends only on its own samples: tiles never share pixels. As in
Cycles (``scene/film.cpp``), a Blackman-Harris filter of width w spans 2w pixels
(the default 1.5 px reaches 1.5 px either side); a box of width w spans w.
"""

from __future__ import annotations

import functools

import numpy as np

from .settings import PixelFilter

_TABLE_SIZE = 1024


def _blackman_harris(x: np.ndarray, width: float) -> np.ndarray:
    """Blackman-Harris window over [-width/2, width/2] (Cycles' 1-D form)."""
    t = 2.0 * np.pi * (x / width + 0.5)
    return 0.35875 - 0.48829 * np.cos(t) + 0.14128 * np.cos(2 * t) - 0.01168 * np.cos(3 * t)


@functools.lru_cache(maxsize=8)
def _inverse_cdf_table(width: float) -> np.ndarray:
    x = np.linspace(-0.5 * width, 0.5 * width, _TABLE_SIZE + 1)
    w = _blackman_harris(x, width)
    cdf = np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]))])
    cdf /= cdf[-1]
    return np.interp(np.linspace(0.0, 1.0, _TABLE_SIZE + 1), cdf, x)


def filter_offsets(
    u: np.ndarray, v: np.ndarray, pixel_filter: PixelFilter, width_px: float
) -> tuple[np.ndarray, np.ndarray]:
    """Map uniform (u, v) in [0, 1) to pixel-space offsets from the pixel centre."""
    width = max(float(width_px), 1e-6)
    if pixel_filter == PixelFilter.BOX:
        return (u - 0.5) * width, (v - 0.5) * width
    table = _inverse_cdf_table(2.0 * width)
    return _lookup(table, u), _lookup(table, v)


def _lookup(table: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Linear interpolation in a table sampled uniformly over [0, 1]."""
    x = np.clip(u, 0.0, 1.0) * _TABLE_SIZE
    i = np.minimum(x.astype(np.int64), _TABLE_SIZE - 1)
    f = x - i
    return table[i] * (1.0 - f) + table[i + 1] * f
