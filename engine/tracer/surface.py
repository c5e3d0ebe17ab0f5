"""Hit records -> surface attributes: point, normals, error bound, material."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .accel import NO_HIT
from .geometry import SceneGeometry
from .spawn import sphere_point_error, terminator_lift, triangle_point_error
from .vec import normalize, rows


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
    n = t.shape[0]
    p = np.empty((n, 3))
    ng = np.zeros((n, 3))
    ns = ng if not with_shading else np.zeros((n, 3))
    p_err = np.zeros((n, 3))
    mat = np.zeros(n, np.int64)
    lifted_rows, lifted = np.zeros(0, np.int64), np.zeros((0, 3))
    is_tri = prim != NO_HIT
    tri_i = np.flatnonzero(is_tri)
    if tri_i.size:
        tri = geo.triangles
        pid = prim[tri_i]
        verts = rows(tri.vertices32, pid).astype(np.float64)
        b1, b2 = u[tri_i], v[tri_i]
        bary = (1.0 - b1 - b2, b1, b2)
        pt = _interpolate(bary, verts)
        p[tri_i] = pt
        face_n = rows(tri.normal, pid)
        ng[tri_i] = face_n
        p_err[tri_i] = triangle_point_error(rows(tri.extent, pid), pt)
        mat[tri_i] = tri.material_ids[pid]
        if with_shading:
            corners = rows(tri.corner_normals, pid)
            ns[tri_i] = normalize(_interpolate(bary, corners), fallback=face_n)
            smooth = np.flatnonzero(tri.smooth[pid])
            if smooth.size:
                lifted_rows = tri_i[smooth]
                lifted = terminator_lift(
                    pt[smooth],
                    verts[smooth],
                    corners[smooth],
                    np.stack([b[smooth] for b in bary], axis=1),
                )
    sph_i = np.flatnonzero(~is_tri)
    if sph_i.size:
        spheres = geo.spheres
        sid = sphere[sph_i]
        c = rows(spheres.centers, sid)
        radius = spheres.radii[sid]
        hit_p = origin[sph_i] + t[sph_i, None] * direction[sph_i]
        outward = normalize(hit_p - c)
        ps = c + radius[:, None] * outward
        p[sph_i] = ps
        ng[sph_i] = outward
        if with_shading:
            ns[sph_i] = outward
        p_err[sph_i] = sphere_point_error(ps)
        mat[sph_i] = spheres.material_ids[sid]
    shadow_base = p
    if lifted_rows.size:
        shadow_base = p.copy()
        shadow_base[lifted_rows] = lifted
    return Surface(p, ng, ns, p_err, shadow_base, mat, np.where(is_tri, -1, sphere))


def _interpolate(
    bary: tuple[np.ndarray, np.ndarray, np.ndarray], corners: np.ndarray
) -> np.ndarray:
    """``b0 c0 + b1 c1 + b2 c2`` per row for barycentrics (3 x (n,)) and corners (n, 3, 3)."""
    out = np.empty((corners.shape[0], 3))
    for c in range(3):
        out[:, c] = bary[0] * corners[:, 0, c] + bary[1] * corners[:, 1, c]
        out[:, c] += bary[2] * corners[:, 2, c]
    return out
