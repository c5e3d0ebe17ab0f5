"""Bump maps, as Cycles' Bump node bends the shading normal by a height texture.

At a triangle hit with unit shading normal N, the triangle's edges e1 = dP/du, e2 = dP/dv
(camera-relative world space, barycentric u, v) and heights H (the texture's luminance)
at (u, v), (u + h, v) and (u, v + h):

    Rx = e2 x N,   Ry = N x e1,   det = e1 . Rx
    g  = (dH/du) Rx + (dH/dv) Ry                        the surface gradient, times det
    N' = unit(|det| N - d sign(det) g),   N'' = unit(k N' + (1 - k) N)

with distance d (negative when inverted) and strength k >= 0: Cycles' ``svm_node_set_bump``
with its pixel-footprint offsets dPdx, dPdy replaced by the triangle's own parametrisation
(the same gradient, without the footprint's smoothing).
"""

from __future__ import annotations

import numpy as np

from .vec import cross, dot, normalize, scale

# h: the finite-difference step of the heights, barycentric. Small against a texel even on
# a floor of two triangles under a 4k image (a step of 1e-3 spanned texels there and made
# the gradient depend on the triangulation); float64 keeps the differences exact enough.
BARYCENTRIC_STEP = 1e-5


def bumped_normals(
    normal: np.ndarray,
    e1: np.ndarray,
    e2: np.ndarray,
    heights: tuple[np.ndarray, np.ndarray, np.ndarray],
    strength: np.ndarray,
    distance: np.ndarray,
) -> np.ndarray:
    """Normals (n, 3) bent from ``normal`` (n, 3, unit) by heights (each (n,)) at (u, v),
    (u + h, v) and (u, v + h) on triangles of edges ``e1``, ``e2`` (n, 3)."""
    h0, hu, hv = heights
    rx, ry = cross(e2, normal), cross(normal, e1)
    det = dot(e1, rx)
    gradient = scale(rx, (hu - h0) / BARYCENTRIC_STEP) + scale(ry, (hv - h0) / BARYCENTRIC_STEP)
    bent = normalize(scale(normal, np.abs(det)) - scale(gradient, distance * np.sign(det)), normal)
    k = np.maximum(strength, 0.0)
    return normalize(scale(bent, k) + scale(normal, 1.0 - k), fallback=normal)
