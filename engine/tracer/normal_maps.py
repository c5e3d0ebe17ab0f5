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

from .vec import dot, interpolate, normalize, rows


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
    blended = interpolate((1.0 - u - v, u, v), rows(corner_frames, prim).astype(np.float64))
    tangent, bitangent = blended[:, :3], blended[:, 3:]
    has_tangent = dot(tangent, tangent) > 0.0
    k = strength[:, None]
    m = 2.0 * color - 1.0
    mx, my = m[:, :1] * k, m[:, 1:2] * k
    mz = 1.0 + (m[:, 2:3] - 1.0) * np.clip(k, 0.0, 1.0)
    mapped = normalize(tangent * mx + bitangent * my + normal * mz, fallback=normal)
    return np.where(has_tangent[:, None], mapped, normal)


def valid_reflection_normals(ng: np.ndarray, view: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """Normals (n, 3) for the glossy lobes of bent hits, as Cycles' bump map correction
    (``ensure_valid_specular_reflection``) makes them: where the mirror reflection of the
    view about ``normal`` would leave less than t = min(0.9 I.Ng, 0.01) above the geometric
    surface, the normal turns toward ``ng`` (in the plane of the two) just until it leaves
    at t. All arrays (n, 3), unit, on the viewer's side.

    With X the unit part of N across Ng and N' = x X + z Ng, the reflection's height is
    2 (N'.I) z - I.z = t; squaring gives 4 a z^4 - 2 b z^2 + c = 0 with a = I.x^2 + I.z^2,
    b = 2 (a + I.z t), c = (I.z + t)^2, whose valid root is the larger one when I.x < 0."""
    i_z = dot(view, ng)
    reflected = 2.0 * dot(normal, view)[:, None] * normal - view
    threshold = np.minimum(0.9 * i_z, 0.01)
    low = dot(reflected, ng) < threshold
    if not low.any():
        return normal
    x_axis = normalize(normal - dot(normal, ng)[:, None] * ng, fallback=normal)
    i_x = dot(view, x_axis)
    a = i_x * i_x + i_z * i_z
    b = 2.0 * (a + i_z * threshold)
    c = (threshold + i_z) ** 2
    root = np.sqrt(np.maximum(b * b - 4.0 * a * c, 0.0))
    safe_a = np.where(a > 0.0, a, 1.0)
    z2 = np.clip(np.where(i_x < 0.0, b + root, b - root) * 0.25 / safe_a, 0.0, 1.0)
    lifted = np.sqrt(1.0 - z2)[:, None] * x_axis + np.sqrt(z2)[:, None] * ng
    return np.where(low[:, None], lifted, normal)
