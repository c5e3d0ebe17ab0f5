"""Tangent-space normal maps, as Cycles' Normal Map node reads them.

At a hit with shading normal N (unit, outward) and the UV map's tangent T and bitangent
B = s (N x T) (s the MikkTSpace sign; both interpolated from the triangle's corners, carried
into the world as parts of an object-space normal, see geometry._placed_frames), a
normal-map texel of colour c (linear, Non-Color) at strength k gives

    m  = 2 c - 1,   m.xy *= k,   m.z = 1 + (m.z - 1) min(max(k, 0), 1),
    N' = unit(m.x T + m.y B + m.z N)

as Cycles' ``svm_node_normal_map`` does in tangent space. Hits whose triangle has no
tangent keep N.
"""

from __future__ import annotations

import numpy as np

from .vec import dot, normalize, rows


def mapped_normals(
    normal: np.ndarray,
    corner_frames: np.ndarray,
    prim: np.ndarray,
    u: np.ndarray,
    v: np.ndarray,
    color: np.ndarray,
    strength: np.ndarray,
) -> np.ndarray:
    """Normals (n, 3) of triangle hits ``prim`` at barycentrics (u, v) with shading normals
    ``normal`` (n, 3), the triangles' corner frames (m, 3, 6: T, B), normal-map colours
    ``color`` (n, 3) and strengths ``strength`` (n,)."""
    corners = rows(corner_frames, prim).astype(np.float64)
    b0, b1, b2 = (1.0 - u - v)[:, None], u[:, None], v[:, None]
    blended = corners[:, 0] * b0 + corners[:, 1] * b1 + corners[:, 2] * b2
    tangent, bitangent = blended[:, :3], blended[:, 3:]
    has_tangent = dot(tangent, tangent) > 0.0
    k = strength[:, None]
    m = 2.0 * color - 1.0
    mx, my = m[:, :1] * k, m[:, 1:2] * k
    mz = 1.0 + (m[:, 2:3] - 1.0) * np.clip(k, 0.0, 1.0)
    mapped = normalize(tangent * mx + bitangent * my + normal * mz, fallback=normal)
    return np.where(has_tangent[:, None], mapped, normal)
