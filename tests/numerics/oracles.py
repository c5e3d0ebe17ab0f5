"""Float64 reference geometry and optics ("oracles") shared by the numerics tests.

Everything here is computed from first principles in float64 numpy, never from the
tracer's code (nothing under ``engine`` is imported), so a test can hold the renderer's
float32 / Embree answers against an independent one. Points and vectors are arrays whose
last axis holds x, y, z; lengths and distances are in the caller's scene units, ray
distances ``t`` in units of the direction's length. The functions only read their inputs.
"""

from __future__ import annotations

import numpy as np

RAY_CHUNK = 256  # rays tested against all triangles at once: bounds triangle_hits' memory


def line_distance(origin: np.ndarray, dirs: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """Distance of each line ``origin + t dirs`` from the point ``centre``.

    ``origin`` and ``centre`` (3,), ``dirs`` (..., 3) unit vectors; returns (...,).
    """
    f = centre - origin
    along = dirs @ f
    return np.linalg.norm(f - along[..., None] * dirs, axis=-1)


def segment_distance(p: np.ndarray, q: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """Distance of each segment ``p -> q`` (closest point, end points included) from ``centre``.

    ``p`` and ``q`` (..., 3), ``centre`` (3,); returns (...,).
    """
    d = q - p
    s = np.clip(((centre - p) * d).sum(-1) / (d * d).sum(-1), 0.0, 1.0)
    return np.linalg.norm(p + s[..., None] * d - centre, axis=-1)


def segment_hits_box(p: np.ndarray, q: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Whether each segment ``p -> q`` passes through the open axis-aligned box (slab test).

    ``p`` and ``q`` (..., 3), the box's corners ``lo`` and ``hi`` (3,); returns bool (...,).
    An axis along which the segment does not move gives NaN slab distances, which are skipped.
    """
    d = q - p
    with np.errstate(divide="ignore", invalid="ignore"):
        t0 = (lo - p) / d
        t1 = (hi - p) / d
    t_near = np.nanmax(np.minimum(t0, t1), axis=-1)
    t_far = np.nanmin(np.maximum(t0, t1), axis=-1)
    return (t_near < t_far) & (t_far > 0) & (t_near < 1)


def inscribed_radius(tris: np.ndarray, centre: np.ndarray) -> float:
    """Smallest distance from ``centre`` to the planes of the triangles ``tris`` (m, 3, 3).

    For a closed convex mesh around ``centre`` (a UV sphere) this is the radius of the
    largest ball about ``centre`` inside it: a line or segment closer than this to
    ``centre`` surely meets the mesh.
    """
    n = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    return float(np.min(np.abs(((tris[:, 0] - centre) * n).sum(1)) / np.linalg.norm(n, axis=1)))


def triangle_hits(
    origins: np.ndarray, dirs: np.ndarray, tris: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Nearest hit with t > 0 of each ray ``origins + t dirs`` among all triangles.

    Moller-Trumbore against every triangle (either winding), a hit counting when its
    barycentrics u, v, 1 - u - v are all >= 0 (edges and vertices included) and t is
    finite and > 0. ``origins`` (3,) for rays from one point or (n, 3), ``dirs`` (n, 3) of
    any length, ``tris`` (m, 3, 3) vertices. Returns, each (n,): ``t`` (inf for a miss),
    the index of the triangle hit (-1 for a miss) and the hit's smallest barycentric
    coordinate (how close it lies to an edge, in barycentric units; -inf for a miss).
    """
    v0, e1, e2 = tris[:, 0], tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]
    n = dirs.shape[0]
    origins = np.broadcast_to(origins, (n, 3))
    best_t = np.full(n, np.inf)
    best = np.full(n, -1)
    bary = np.full(n, -np.inf)
    for start in range(0, n, RAY_CHUNK):
        rows = slice(start, start + RAY_CHUNK)
        d = dirs[rows, None, :]
        pvec = np.cross(d, e2)
        det = (e1 * pvec).sum(-1)
        with np.errstate(divide="ignore", invalid="ignore"):  # det = 0: parallel, t not finite
            inv = 1.0 / det
            s = origins[rows, None, :] - v0
            u = (s * pvec).sum(-1) * inv
            qvec = np.cross(s, e1)
            v = (d * qvec).sum(-1) * inv
            t = (e2 * qvec).sum(-1) * inv
            w = 1.0 - u - v
        ok = (u >= 0.0) & (v >= 0.0) & (w >= 0.0) & (t > 0.0) & np.isfinite(t)
        t = np.where(ok, t, np.inf)
        k = np.argmin(t, axis=1)
        each = np.arange(k.size)
        hit = ok[each, k]
        best_t[rows] = t[each, k]
        best[rows] = np.where(hit, k, -1)
        bary[rows] = np.where(hit, np.minimum(np.minimum(u, v), w)[each, k], -np.inf)
    return best_t, best, bary


def dielectric_reflectance(cos_i: float | np.ndarray, n_v: float, n_t: float) -> np.ndarray:
    """Unpolarised reflectance ``(r_s^2 + r_p^2) / 2`` from the side of index ``n_v`` at
    incidence cosine ``cos_i``, in long double; 1 beyond the critical angle."""
    c = np.asarray(cos_i, np.longdouble)
    sin2_t = (np.longdouble(n_v) / np.longdouble(n_t)) ** 2 * (1 - c * c)
    cos_t = np.sqrt(np.clip(1 - sin2_t, 0, 1))
    r_s = (n_v * c - n_t * cos_t) / (n_v * c + n_t * cos_t)
    r_p = (n_t * c - n_v * cos_t) / (n_t * c + n_v * cos_t)
    return np.where(sin2_t >= 1, 1.0, 0.5 * (r_s * r_s + r_p * r_p)).astype(np.float64)
