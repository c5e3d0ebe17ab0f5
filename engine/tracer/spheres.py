"""Analytic ray-sphere intersection with the numerically stable quadratic.

Haines et al., "Precision Improvements for Ray/Sphere Intersection" (Ray
Tracing Gems, ch. 7): the discriminant is formed from the line's distance to the
centre, ``r^2 - |f - (f.d) d|^2 = (r - |l|)(r + |l|)``, so it keeps r^2 even when
the sphere is far away, and the roots use ``q = -(b + sign(b) sqrt(D))``,
``t0 = c/q``, ``t1 = q`` so neither cancels. All in float64.
"""

from __future__ import annotations

import numpy as np

from .vec import dot, length, scale


def intersect_one(
    origins: np.ndarray, directions: np.ndarray, center: np.ndarray, radius: float | np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Both roots ``(t0 <= t1)`` and a hit mask for unit ``directions``; NaN-free.

    ``center`` (3,) and ``radius`` apply to every ray, or (n, 3) and (n,) one per ray.
    """
    f = origins - center
    b = dot(f, directions)
    perp = f - scale(directions, b)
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
        rows = _candidates(origins, directions, centers[s], radii[s])
        if rows.size == 0:
            continue
        t = _pair_hit(
            origins[rows], directions[rows], centers[s], radii[s], origin_sphere[rows] == s
        )
        closer = t < best_t[rows]
        best_t[rows[closer]] = t[closer]
        best[rows[closer]] = s
    return np.where(best >= 0, best_t, np.inf), best


# Relative slack of the cull below, far above the rounding of |f|^2 - (f.d)^2 (~1e-15 |f|^2).
CULL_SLACK = 1e-9


def _candidates(
    origins: np.ndarray, directions: np.ndarray, center: np.ndarray, radius: float
) -> np.ndarray:
    """Rows of rays that may hit the sphere in t > 0 (a conservative cull, cheaper than the
    stable test): the line passes within the radius, and the ray starts inside (or on) the
    sphere or travels toward its centre. ``f = o - c``; ``|f|^2 - (f.d)^2`` is the line's
    squared distance from the centre only for unit ``directions`` (as every ray's is, to
    ~1e-16; a length off by more than ~1e-10 could cull a hit)."""
    f = [origins[:, k] - center[k] for k in range(3)]
    b = f[0] * directions[:, 0] + f[1] * directions[:, 1] + f[2] * directions[:, 2]
    ff = f[0] * f[0] + f[1] * f[1] + f[2] * f[2]
    reach = radius * radius + CULL_SLACK * ff
    return np.flatnonzero((ff - b * b <= reach) & ((b < 0.0) | (ff <= reach)))


PROXY_MIN_SPHERES = 16  # from this many spheres on, rays find candidates through Embree
PROXY_MARGIN = 1.02  # bounding boxes are this much larger than their spheres
MIN_BOX_ULPS = 64  # a sphere's box must span this many float32 steps of its position
MAX_PEELS = 64  # box faces a ray may cross before it falls back to testing every sphere

_BOX_CORNERS = np.array([[x, y, z] for x in (-1.0, 1.0) for y in (-1.0, 1.0) for z in (-1.0, 1.0)])
_BOX_TRIANGLES = np.array(
    [
        [0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
        [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3],
    ]
)  # fmt: skip


class SphereSet:
    """Some of the scene's analytic spheres (``ids``), intersected together.

    A few spheres are tested one by one against every ray. From
    ``PROXY_MIN_SPHERES`` on, each sphere also gets a bounding box in an Embree
    scene and a ray tests only the spheres whose boxes it crosses: it is peeled
    box face by box face up to ``closest hit so far + largest box diagonal``.
    A box the ray's segment touches either has an entry face on the segment or
    contains the origin; either way one of its faces lies within that reach, even
    when the step past a face skipped an entry face. Rays still crossing faces
    after ``MAX_PEELS`` test every sphere of the set. Spheres too small for a
    float32 box at their position are always tested directly. The cost follows
    the spheres a ray passes, not the number in the scene (particles). One
    difference from testing every sphere: a tie between exactly coincident
    spheres may go to either of them.
    """

    def __init__(self, centers: np.ndarray, radii: np.ndarray, ids: np.ndarray) -> None:
        self.centers, self.radii = centers, radii
        self.ids = np.asarray(ids, np.int64)
        self.direct = self.ids  # spheres tested against every ray
        self.proxies = None
        if self.ids.size < PROXY_MIN_SPHERES:
            return
        from .accel import EmbreeTriangles

        half = radii[self.ids] * PROXY_MARGIN
        scale = np.abs(centers[self.ids]).max(axis=1) + half
        boxable = half > MIN_BOX_ULPS * np.spacing(scale.astype(np.float32)).astype(np.float64)
        self.direct = self.ids[~boxable]
        boxed, half = self.ids[boxable], half[boxable]
        if boxed.size == 0:
            return
        corners = centers[boxed][:, None, :] + half[:, None, None] * _BOX_CORNERS[None]
        corners32 = corners.astype(np.float32)
        for _ in range(4):  # a few float32 steps outward: the rounded box still holds the sphere
            corners32 = np.where(
                _BOX_CORNERS[None] > 0.0,
                np.nextafter(corners32, np.float32(np.inf)),
                np.nextafter(corners32, np.float32(-np.inf)),
            )
        # the boxes' 8 corners each, indexed by their 12 triangles (embreex copies shared
        # points once: a third of the time of 36 corners per box)
        faces = _BOX_TRIANGLES[None] + 8 * np.arange(boxed.size)[:, None, None]
        self.boxed = boxed
        self.proxies = EmbreeTriangles(
            corners32.reshape(-1, 3), np.repeat(np.arange(boxed.size), 12), faces.reshape(-1, 3)
        )
        self.reach = 2.0 * np.sqrt(3.0) * float(half.max())  # largest box diagonal
        self.min_half = float(half.min())

    def intersect(
        self,
        origins: np.ndarray,
        directions: np.ndarray,
        tfar: np.ndarray,
        origin_sphere: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Closest hit in (0, tfar) as ``(t, sphere index or -1)``; see :func:`intersect_spheres`."""
        best_t = np.array(tfar, np.float64, copy=True)
        best = np.full(origins.shape[0], -1, np.int64)
        if self.proxies is not None:
            self._peel(origins, directions, origin_sphere, best_t, best)
        if self.direct.size:
            t, sphere = intersect_spheres(
                origins, directions, best_t, self.centers, self.radii, origin_sphere, self.direct
            )
            closer = sphere >= 0
            best_t[closer], best[closer] = t[closer], sphere[closer]
        return np.where(best >= 0, best_t, np.inf), best

    def _test_each(self, origins, directions, origin_sphere, rows, ids, best_t, best) -> None:
        """Rays ``rows`` against every sphere ``ids``; closer hits go into ``best_t`` / ``best``."""
        t, sphere = intersect_spheres(
            origins[rows],
            directions[rows],
            best_t[rows],
            self.centers,
            self.radii,
            origin_sphere[rows],
            ids,
        )
        closer = sphere >= 0
        best_t[rows[closer]], best[rows[closer]] = t[closer], sphere[closer]

    def _peel(self, origins, directions, origin_sphere, best_t, best) -> None:
        """Closest boxed sphere per ray, written into ``best_t`` / ``best`` (in place)."""
        probe = np.zeros(origins.shape[0])  # distance along each ray where peeling resumes
        live = np.arange(origins.shape[0])
        for _ in range(MAX_PEELS):
            limit = best_t[live] + self.reach
            ahead = limit > probe[live]
            live, limit = live[ahead], limit[ahead]
            if live.size == 0:
                return
            start = origins[live] + probe[live, None] * directions[live]
            hits = self.proxies.intersect(start, directions[live], limit - probe[live])
            crossed = hits.prim >= 0
            live, face_t = live[crossed], hits.t[crossed]
            sphere = self.boxed[hits.prim[crossed]]
            t = _pair_hit(
                origins[live],
                directions[live],
                self.centers[sphere],
                self.radii[sphere],
                origin_sphere[live] == sphere,
            )
            # Equal distances go to the lower index, as when every sphere is tested in order.
            closer = (t < best_t[live]) | ((t == best_t[live]) & (sphere < best[live]))
            closer &= np.isfinite(t)
            best_t[live[closer]] = t[closer]
            best[live[closer]] = sphere[closer]
            # Step past the face: a few float32 steps of the position, never a box's size.
            position = np.abs(start[crossed]).max(axis=1) + face_t
            step = 8.0 * np.spacing(position.astype(np.float32)).astype(np.float64)
            probe[live] += face_t + np.minimum(
                np.maximum(step, 1e-4 * self.min_half), 0.25 * self.min_half
            )
        if live.size:  # rays still crossing faces: test every boxed sphere for them
            self._test_each(origins, directions, origin_sphere, live, self.boxed, best_t, best)


def _pair_hit(
    origins: np.ndarray,
    directions: np.ndarray,
    centers: np.ndarray,
    radii: np.ndarray | float,
    own: np.ndarray,
) -> np.ndarray:
    """Distance to each ray's candidate sphere in (0, inf), inf on a miss, with the rule of
    :func:`intersect_spheres` for the sphere a ray starts on."""
    t0, t1, hit = intersect_one(origins, directions, centers, radii)
    leaving = dot(origins - centers, directions) >= 0.0
    t = np.where(t0 > 0.0, t0, t1)
    t = np.where(own, np.where(leaving, np.inf, t1), t)
    return np.where(hit & (t > 0.0), t, np.inf)
