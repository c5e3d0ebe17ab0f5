"""Origins of secondary rays: scale-aware offsets instead of a fixed epsilon.

embreex has no ``tnear``, and a ray that starts on a triangle hits it at
``t = 0``. The origin is therefore pushed off the surface along the geometric
normal by a conservative bound on the hit point's floating-point error
(pbrt-v4's ``OffsetRayOrigin``), then rounded outward to float32. The bound is
sized for Embree's intersector, which works on origin-relative vertices:

    p_error = 4 * gamma(7) * (max_i |v_i| + |p|)    per component,
    gamma(n) = n * 2^-24 / (1 - n * 2^-24)

(about 1.7e-6 relative to the triangle's size). Coordinates are camera-relative,
so the bound is small wherever the camera looks. A fixed epsilon fails both far
away (it rounds to nothing) and at small scales (it swallows contact shadows).
"""

from __future__ import annotations

import numpy as np

from .vec import dot, scale, select

_EPS32 = 2.0**-24
GAMMA1 = _EPS32 / (1 - _EPS32)
GAMMA7 = 7 * _EPS32 / (1 - 7 * _EPS32)
ERROR_SAFETY = 4.0
SHADOW_EPSILON = 1e-4  # shadow rays end this fraction short of their target


def vertex_extent(vertices: np.ndarray) -> np.ndarray:
    """``max_i |v_i|`` per component (n, 3) of triangles ``vertices`` (n, 3, 3), in their dtype
    (float32 vertices give exact float32 extents)."""
    return np.abs(vertices).max(axis=1)


def triangle_point_error(extent: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Per-component error bound (n, 3) of hit points ``p`` on triangles whose
    :func:`vertex_extent` is ``extent`` (n, 3)."""
    return ERROR_SAFETY * GAMMA7 * (extent + np.abs(p))


def sphere_point_error(p: np.ndarray) -> np.ndarray:
    """Error bound (n, 3) of float64 sphere points ``p`` once rounded to float32.

    The points are exact in float64 (re-projected onto the sphere), so the bound is
    the rounding itself; a ray never re-hits the sphere it starts on anyway (see
    :func:`engine.tracer.spheres.intersect_spheres`), and a larger offset would
    shift refracted rays (the exit point of a glass ball stays within 1e-6 r).
    """
    return GAMMA1 * np.abs(p)


def offset_origin(
    p: np.ndarray, normal: np.ndarray, direction: np.ndarray, p_error: np.ndarray
) -> np.ndarray:
    """Move ``p`` off its surface to the side ``direction`` leaves into.

    Returns float64 values that are exactly representable in float32, so the
    origin Embree sees is the one computed here.
    """
    d = np.abs(normal[:, 0]) * p_error[:, 0]
    d += np.abs(normal[:, 1]) * p_error[:, 1]
    d += np.abs(normal[:, 2]) * p_error[:, 2]
    side = select(dot(direction, normal) < 0.0, -normal, normal)
    po = (p + scale(side, d)).astype(np.float32)
    # The last float32 step follows the normal even where the bound is 0 (a triangle in a
    # coordinate plane through the camera), so the origin always leaves the surface; a zero
    # component of the normal (either sign) leaves its coordinate as it is.
    inf = np.float32(np.inf)
    toward = np.where(side > 0.0, inf, np.where(side < 0.0, -inf, po))
    return np.nextafter(po, toward).astype(np.float64)


def terminator_lift(
    p: np.ndarray, vertices: np.ndarray, corner_normals: np.ndarray, bary: np.ndarray
) -> np.ndarray:
    """Hanika's shadow-terminator offset (Ray Tracing Gems II, ch. 4).

    Lifts the hit point of a smooth-shaded triangle onto the curved surface
    its corner normals imply: ``p' = p - sum_i b_i min(0, (p - v_i).n_i) n_i``.
    Shadow rays then start above the flat facet, so a coarse smooth mesh has
    no black band where the shading normal still sees the light.
    """
    lifted = p.copy()
    for i in range(3):
        h = np.minimum(0.0, dot(p - vertices[:, i], corner_normals[:, i]))
        lifted -= scale(corner_normals[:, i], bary[:, i] * h)
    return lifted
