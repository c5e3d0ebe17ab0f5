"""Hit records -> surface attributes: point, normals, error bound, material."""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from .accel import NO_HIT
from .geometry import SceneGeometry
from .spawn import sphere_point_error, terminator_lift, triangle_point_error
from .vec import cross, dot, interpolate, length, normalize, rows, scale


@dataclass
class Surface:
    """Attributes of n hits, camera-relative float64.

    Normals point outward (triangle winding, sphere radius), not yet flipped
    toward the viewer.
    """

    p: np.ndarray  # (n, 3) hit point, rebuilt from barycentrics / re-projected on spheres
    ng: np.ndarray  # (n, 3) unit geometric normal
    ns: np.ndarray  # (n, 3) unit shading normal
    p_error: np.ndarray  # (n, 3) conservative error bound of p
    shadow_base: np.ndarray  # (n, 3) shadow-ray start (terminator-lifted on smooth triangles)
    material: np.ndarray  # (n,) int64 material rows
    sphere: np.ndarray  # (n,) analytic sphere index, -1 for triangles


def decode(
    geo: SceneGeometry,
    origin: np.ndarray,
    direction: np.ndarray,
    t: np.ndarray,
    prim: np.ndarray,
    u: np.ndarray,
    v: np.ndarray,
    sphere: np.ndarray,
    with_shading: bool = True,
) -> Surface:
    """Surface attributes of hits (every row must be a hit: ``prim`` or ``sphere`` set).

    ``with_shading=False`` skips the shading normal and the terminator lift
    (shadow rays only need the point, the geometric normal and the material).
    """
    tri_rows = np.flatnonzero(prim != NO_HIT)
    n = t.shape[0]
    if tri_rows.size == n:
        return _triangle_hits(geo, prim, u, v, origin, direction, with_shading)
    sph_rows = np.flatnonzero(prim == NO_HIT)
    spheres = _sphere_hits(
        geo, origin[sph_rows], direction[sph_rows], t[sph_rows], sphere[sph_rows]
    )
    if tri_rows.size == 0:
        return spheres
    triangles = _triangle_hits(
        geo,
        prim[tri_rows],
        u[tri_rows],
        v[tri_rows],
        origin[tri_rows],
        direction[tri_rows],
        with_shading,
    )
    merged = {}
    for f in fields(Surface):
        part = getattr(triangles, f.name)
        merged[f.name] = np.empty((n, *part.shape[1:]), part.dtype)
        merged[f.name][tri_rows] = part
        merged[f.name][sph_rows] = getattr(spheres, f.name)
    return Surface(**merged)


def _triangle_hits(
    geo: SceneGeometry,
    prim: np.ndarray,
    u: np.ndarray,
    v: np.ndarray,
    origin: np.ndarray,
    direction: np.ndarray,
    with_shading: bool,
) -> Surface:
    """Hits on triangles ``prim`` of rays from ``origin`` along ``direction``, at Embree's
    barycentrics ``(u, v)`` made again in float64 (:func:`refined_barycentrics`).
    Flat triangles shade with their face normal; smooth ones interpolate their corner
    normals and lift their shadow-ray start on the side the ray met (see
    :func:`engine.tracer.spawn.terminator_lift`): a surface seen from its back (a plane
    from below, a mirrored instance lit from inside its winding) is lifted off its back."""
    tri = geo.triangles
    verts = rows(tri.vertices32, prim).astype(np.float64)
    u, v = refined_barycentrics(verts, origin, direction, u, v)
    bary = (1.0 - u - v, u, v)
    p = interpolate(bary, verts)
    ng = rows(tri.normal, prim)
    ns, shadow_base = ng, p
    smooth = np.flatnonzero(tri.smooth[prim]) if with_shading else np.zeros(0, np.int64)
    if smooth.size:
        corners = rows(tri.corner_normals, prim[smooth])
        b_smooth = tuple(b[smooth] for b in bary)
        ns, shadow_base = ng.copy(), p.copy()
        ns[smooth] = normalize(interpolate(b_smooth, corners), fallback=ng[smooth])
        side = np.where(dot(direction[smooth], ng[smooth]) < 0.0, 1.0, -1.0)
        shadow_base[smooth] = terminator_lift(
            p[smooth], verts[smooth], corners * side[:, None, None], np.stack(b_smooth, axis=1)
        )
    p_err = triangle_point_error(rows(tri.extent, prim), p)
    material = tri.material_ids[prim].astype(np.int64)
    return Surface(p, ng, ns, p_err, shadow_base, material, np.full(prim.shape[0], -1, np.int64))


# Embree's float32 barycentrics are kept where the ray's cosine to the triangle's plane
# is below MIN_COSINE (nearly in its plane: float64 has nothing sound to add), or where the
# float64 point falls outside the triangle by more than OUTSIDE (of the barycentrics)
MIN_COSINE = 1e-9
OUTSIDE = 1e-6


def refined_barycentrics(
    verts: np.ndarray, origin: np.ndarray, direction: np.ndarray, u: np.ndarray, v: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(u, v) of rays from ``origin`` along unit ``direction`` (n, 3) across the triangles
    ``verts`` (n, 3, 3) they hit, computed again in float64 (Moller-Trumbore) from Embree's
    float32 ``u, v`` and kept inside the triangle. Embree's kernels round differently on
    different CPUs (a ray through a vertex reads u = 1 - 2^-24 on AVX2), and their error
    grows with the ray's length over the triangle's size; the float64 point lies on the
    ray whichever CPU traced it, to float64 rounding of the ray's length (grazing rays to
    that over the cosine)."""
    v0 = verts[:, 0]
    e1, e2 = verts[:, 1] - v0, verts[:, 2] - v0
    pvec = cross(direction, e2)
    det = dot(e1, pvec)  # -d . (e1 x e2): the cosine times twice the triangle's area
    usable = np.abs(det) > MIN_COSINE * length(cross(e1, e2))
    inverse = 1.0 / np.where(usable, det, 1.0)
    tvec = origin - v0
    u64 = dot(tvec, pvec) * inverse
    v64 = dot(direction, cross(tvec, e1)) * inverse
    inside = (u64 >= -OUTSIDE) & (v64 >= -OUTSIDE) & (u64 + v64 <= 1.0 + OUTSIDE)
    u64, v64 = np.maximum(u64, 0.0), np.maximum(v64, 0.0)
    total = u64 + v64
    over = total > 1.0
    u64 = np.where(over, u64 / np.where(over, total, 1.0), u64)
    v64 = np.minimum(np.where(over, v64 / np.where(over, total, 1.0), v64), 1.0 - u64)
    keep = usable & inside
    return np.where(keep, u64, u), np.where(keep, v64, v)


def smooth_normals(
    geo: SceneGeometry, prim: np.ndarray, u: np.ndarray, v: np.ndarray, ng: np.ndarray
) -> np.ndarray:
    """Shading normals (n, 3) of hits on triangles ``prim`` (NO_HIT rows: analytic spheres)
    at barycentrics ``(u, v)``: smooth triangles interpolate their corner normals, the
    others (and spheres) keep ``ng``."""
    tri = geo.triangles
    on = prim != NO_HIT
    smooth = np.flatnonzero(on & tri.smooth[np.where(on, prim, 0)])
    ns = ng.copy()
    if smooth.size:
        corners = rows(tri.corner_normals, prim[smooth])
        bary = (1.0 - u[smooth] - v[smooth], u[smooth], v[smooth])
        ns[smooth] = normalize(interpolate(bary, corners), fallback=ng[smooth])
    return ns


def _sphere_hits(
    geo: SceneGeometry, origin: np.ndarray, direction: np.ndarray, t: np.ndarray, sid: np.ndarray
) -> Surface:
    """Hits on analytic spheres ``sid`` at distance ``t``, re-projected onto the sphere."""
    spheres = geo.spheres
    c = rows(spheres.centers, sid)
    radius = spheres.radii[sid]
    outward = normalize(origin + scale(direction, t) - c)
    p = c + scale(outward, radius)
    material = spheres.material_ids[sid].astype(np.int64)
    return Surface(p, outward, outward, sphere_point_error(p), p, material, sid.astype(np.int64))
