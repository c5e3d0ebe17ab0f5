"""Analytic ray-sphere intersection with the numerically stable quadratic.

Haines et al., "Precision Improvements for Ray/Sphere Intersection" (Ray
Tracing Gems, ch. 7): the discriminant is formed from the line's distance to the
centre, ``r^2 - |f - (f.d) d|^2 = (r - |l|)(r + |l|)``, so it keeps r^2 even when
the sphere is far away, and the roots use ``q = -(b + sign(b) sqrt(D))``,
``t0 = c/q``, ``t1 = q`` so neither cancels. All in float64.
"""

from __future__ import annotations

import numpy as np

from .vec import dot, length


def intersect_one(
    origins: np.ndarray, directions: np.ndarray, center: np.ndarray, radius: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Both roots ``(t0 <= t1)`` and a hit mask for unit ``directions``; NaN-free."""
    f = origins - center
    b = dot(f, directions)
    perp = f - b[:, None] * directions
    dist = length(perp)
    disc = (radius - dist) * (radius + dist)
    hit = disc >= 0.0
    root = np.sqrt(np.maximum(disc, 0.0))
    q = -(b + np.where(b >= 0.0, root, -root))
    c = dot(f, f) - radius * radius
    safe_q = np.where(q == 0.0, 1.0, q)
    t_a = np.where(q == 0.0, 0.0, c / safe_q)
    t_b = q
    return np.minimum(t_a, t_b), np.maximum(t_a, t_b), hit


def intersect_spheres(
    origins: np.ndarray,
    directions: np.ndarray,
    tfar: np.ndarray,
    centers: np.ndarray,
    radii: np.ndarray,
    origin_sphere: np.ndarray,
    ids: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Closest sphere hit per ray in (0, tfar): ``(t, sphere index or -1)``.

    ``ids`` restricts the test to those spheres (default: all of them).

    ``origin_sphere`` names the sphere a ray starts on (-1 for none). Its root
    at the origin is spurious: a ray leaving that sphere outward skips it, a ray
    entering it takes only the far root (the exit), as Cycles skips its own
    primitive.
    """
    n = origins.shape[0]
    best_t = np.array(tfar, np.float64, copy=True)
    best = np.full(n, -1, np.int64)
    for s in range(radii.shape[0]) if ids is None else ids:
        t0, t1, hit = intersect_one(origins, directions, centers[s], float(radii[s]))
        own = origin_sphere == s
        leaving = dot(origins - centers[s], directions) >= 0.0
        t = np.where(t0 > 0.0, t0, t1)
        t = np.where(own, np.where(leaving, np.inf, t1), t)
        closer = hit & (t > 0.0) & (t < best_t)
        best_t = np.where(closer, t, best_t)
        best = np.where(closer, s, best)
    return np.where(best >= 0, best_t, np.inf), best
