"""Tangent-space normal maps, as Cycles' Normal Map node reads them.

At a hit with shading normal N (unit, outward) and the UV map's tangent T with
bitangent sign s (interpolated from the triangle's corners), a normal-map texel of
colour c (linear, Non-Color) gives

    m  = 2 c - 1,    B = s (N x T),    N' = unit(m.x T + m.y B + m.z N)

and a strength k other than 1 blends it with the unmapped normal: unit(N + (N' - N) k)
(Cycles' ``svm_node_normal_map``). Hits whose triangle has no tangent keep N.
"""

from __future__ import annotations

import numpy as np

from .vec import cross, dot, normalize, rows


def mapped_normals(
    normal: np.ndarray,
    corner_tangents: np.ndarray,
    prim: np.ndarray,
    u: np.ndarray,
    v: np.ndarray,
    color: np.ndarray,
    strength: np.ndarray,
) -> np.ndarray:
    """Normals (n, 3) of triangle hits ``prim`` at barycentrics (u, v) with shading normals
    ``normal`` (n, 3), the triangles' ``corner_tangents`` (m, 3, 4), normal-map colours
    ``color`` (n, 3) and strengths ``strength`` (n,)."""
    corners = rows(corner_tangents, prim).astype(np.float64)
    b0, b1, b2 = (1.0 - u - v)[:, None], u[:, None], v[:, None]
    blended = corners[:, 0] * b0 + corners[:, 1] * b1 + corners[:, 2] * b2
    tangent, sign = blended[:, :3], np.where(blended[:, 3] < 0.0, -1.0, 1.0)
    has_tangent = dot(tangent, tangent) > 0.0
    bitangent = cross(normal, tangent) * sign[:, None]
    m = 2.0 * color - 1.0
    mapped = normalize(
        tangent * m[:, :1] + bitangent * m[:, 1:2] + normal * m[:, 2:3], fallback=normal
    )
    k = np.maximum(strength, 0.0)[:, None]
    mapped = np.where(k == 1.0, mapped, normalize(normal + (mapped - normal) * k, fallback=normal))
    return np.where(has_tangent[:, None], mapped, normal)
