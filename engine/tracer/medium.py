"""The medium the camera sits in: glass or water around the camera changes how
the first refraction bends, so camera rays must start with the right index."""

from __future__ import annotations

import numpy as np

from .accel import NO_HIT, Accelerator
from .geometry import SceneGeometry
from .scene import Materials
from .spheres import intersect_spheres
from .surface import decode
from .vec import dot, normalize

# Probe directions in no special alignment with typical modelled geometry.
_PROBES = normalize(np.array([[0.577, 0.577, 0.578], [-0.71, 0.12, 0.69], [0.13, -0.91, 0.39]]))


def camera_medium_ior(geo: SceneGeometry, accel: Accelerator, materials: Materials) -> float:
    """Index of refraction at the camera (the camera-relative origin); 1 in open air.

    Rays from the camera find the first surface in three directions; when the
    first surface is left from inside (the ray meets its back) and its material
    transmits, the camera is inside that material. Two of the three rays must
    agree, so an open mesh seen from behind does not flip the answer.
    """
    n = _PROBES.shape[0]
    origins = np.zeros((n, 3))
    hits = accel.intersect("refraction", origins, _PROBES, np.full(n, np.inf))
    t, prim = hits.t, hits.prim
    sphere = np.full(n, -1, np.int64)
    ids = geo.spheres.ids("refraction") if len(geo.spheres) else np.zeros(0, np.int64)
    if ids.size:
        ts, sphere = intersect_spheres(
            origins, _PROBES, t, geo.spheres.centers, geo.spheres.radii, np.full(n, -1), ids
        )
        t = np.where(sphere >= 0, ts, t)
        prim = np.where(sphere >= 0, NO_HIT, prim)
    hit = (prim != NO_HIT) | (sphere >= 0)
    if hit.sum() < 2:
        return 1.0
    h = np.flatnonzero(hit)
    surf = decode(
        geo, origins[h], _PROBES[h], t[h], prim[h], hits.u[h], hits.v[h], sphere[h], False
    )
    inside = (dot(_PROBES[h], surf.ng) > 0.0) & (materials.alpha[surf.material] < 1.0)
    iors = materials.ior[surf.material][inside]
    values, counts = np.unique(iors, return_counts=True)
    if values.size and counts.max() >= 2:
        return float(values[np.argmax(counts)])
    return 1.0
