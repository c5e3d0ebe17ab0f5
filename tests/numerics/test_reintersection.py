"""Issue 4, case 3: re-intersection (pbrt-v4 Triangle.Reintersect, FullSphere.Reintersect).

Random triangles with vertex coordinates +-10^U(-4, 4), each alone in a robust Embree
scene of the tracer's accelerator, and random analytic spheres with radius and centre
coordinates spanning 1e-4 .. 1e4, are hit by a random ray. The hit is decoded as the
integrator decodes it (:func:`engine.tracer.surface.decode`: barycentric point on
triangles, re-projected point on spheres, and the tracer's error bound), then secondary
rays leave from :func:`engine.tracer.spawn.offset_origin`:

- random outgoing directions (any side of a triangle, the outer hemisphere of a sphere);
- shadow rays to random targets with ``tfar = dist * (1 - SHADOW_EPSILON)``, as
  :mod:`engine.tracer.shading` casts them. Targets within ``|cos| <= 1e-3`` of a
  triangle's plane are excluded (there the rounding of the float32 direction itself
  crosses the plane, numerics notes section 1.3); for spheres only targets above the
  tangent plane (``cos > 1e-3``) can be seen past the sphere.

Any hit of the primitive the ray left is a self-intersection; there must be none.
Spheres are intersected as the integrator does, naming the sphere a ray starts on.
"""

from __future__ import annotations

import numpy as np
import scenes
from numerics_support import assert_finite

from engine.tracer.accel import NO_HIT, EmbreeTriangles
from engine.tracer.geometry import SceneGeometry, Triangles
from engine.tracer.renderer import Renderer
from engine.tracer.spawn import SHADOW_EPSILON, offset_origin
from engine.tracer.surface import Surface, decode

SHAPES = 1000  # random triangles, and random spheres, per test
RAYS = 1000  # outgoing directions, and shadow-ray targets, per shape
EXPONENT = 4.0  # coordinates and radii are 10^U(-EXPONENT, EXPONENT)
GRAZING_COS = 1e-3  # shadow targets this close to a triangle's plane are excluded
MIN_HIT_FRACTION = 0.9  # of the random first rays must hit their shape (else: a bad test)
SELF_HITS_ALLOWED = 0


def log_uniform(rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    """Magnitudes 10^U(-EXPONENT, EXPONENT)."""
    return 10.0 ** rng.uniform(-EXPONENT, EXPONENT, shape)


def random_points(rng: np.random.Generator, n: int) -> np.ndarray:
    """(n, 3) points whose coordinates are +-10^U(-EXPONENT, EXPONENT) each."""
    return rng.choice([-1.0, 1.0], (n, 3)) * log_uniform(rng, (n, 3))


def unit_vectors(rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    g = rng.normal(size=(*shape, 3))
    return g / np.linalg.norm(g, axis=-1, keepdims=True)


def baked(rng: np.random.Generator) -> SceneGeometry:
    """The tracer's baked geometry of SHAPES random triangles and SHAPES random spheres.

    The camera sits at the world origin, so camera-relative coordinates are the random
    ones themselves (nothing is re-centred away).
    """
    tri = np.concatenate([random_points(rng, 3) for _ in range(SHAPES)])
    mesh = scenes.Mesh(tri, np.arange(3 * SHAPES).reshape(-1, 3), np.zeros(SHAPES, np.int32))
    sph = scenes.spheres(random_points(rng, SHAPES), log_uniform(rng, (SHAPES,)), [0] * SHAPES)
    camera = scenes.perspective_camera(np.eye(4))
    mats = scenes.materials(scenes.diffuse())
    return Renderer(scenes.scene(camera, mats, [mesh], sph), scenes.settings()).geometry


def alone(tris: Triangles, i: int) -> EmbreeTriangles:
    """Triangle ``i`` alone in a robust Embree scene (built when needed: embreex 4.4 crashes
    once about 1 000 scenes with geometry are alive at the same time)."""
    return EmbreeTriangles(tris.vertices32[i : i + 1], [i])


def float32_origins(p: np.ndarray) -> np.ndarray:
    """Ray origins as the tracer holds them: float64 arrays of float32 values."""
    return p.astype(np.float32).astype(np.float64)


def shadow_rays(
    surf: Surface, rows: np.ndarray, targets: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Shadow rays from hits ``rows`` of ``surf`` to ``targets``, built as the shading does."""
    p, ng, err = surf.p[rows], surf.ng[rows], surf.p_error[rows]
    side = np.where(np.sum((targets - p) * ng, axis=1) >= 0.0, 1.0, -1.0)[:, None]
    origin = offset_origin(p, ng, side * ng, err)
    to_target = targets - origin
    reach = np.linalg.norm(to_target, axis=1)
    return origin, to_target / reach[:, None], reach * (1.0 - SHADOW_EPSILON)


def test_rays_leaving_random_triangles_never_hit_their_own_triangle():
    rng = np.random.default_rng(3)
    geo = baked(rng)
    tris = geo.triangles
    n = len(tris)
    assert n >= 0.99 * SHAPES  # bake drops only degenerate (zero-area) triangles
    # First hit: a random ray aimed at a random point of each triangle.
    verts = tris.vertices32.astype(np.float64)
    b = rng.dirichlet(np.ones(3), n)
    aim = np.einsum("ij,ijk->ik", b, verts)
    start = float32_origins(random_points(rng, n))
    d = (aim - start) / np.linalg.norm(aim - start, axis=1, keepdims=True)
    t, u, v, prim = np.full(n, np.inf), np.zeros(n), np.zeros(n), np.full(n, NO_HIT)
    for i in range(n):
        h = alone(tris, i).intersect(start[i : i + 1], d[i : i + 1], np.full(1, np.inf))
        t[i], u[i], v[i], prim[i] = h.t[0], h.u[0], h.v[0], h.prim[0]
    hit = np.flatnonzero(prim != NO_HIT)
    assert hit.size >= MIN_HIT_FRACTION * n, f"only {hit.size}/{n} first rays hit"
    surf = decode(geo, start[hit], d[hit], t[hit], prim[hit], u[hit], v[hit], np.full(hit.size, -1))
    assert_finite(surf.p, surf.ng, surf.p_error)

    rows = np.repeat(np.arange(hit.size), RAYS)
    w = unit_vectors(rng, (hit.size * RAYS,))
    out_o = offset_origin(surf.p[rows], surf.ng[rows], w, surf.p_error[rows])
    targets = random_points(rng, hit.size * RAYS)
    to_t = targets - surf.p[rows]
    cos = np.sum(to_t * surf.ng[rows], axis=1) / np.linalg.norm(to_t, axis=1)
    seen = np.abs(cos) > GRAZING_COS
    sh_o, sh_d, sh_far = shadow_rays(surf, rows, targets)
    assert_finite(out_o, sh_o, sh_d, sh_far)
    self_hits = shadow_hits = 0
    for k, i in enumerate(hit):
        part = slice(k * RAYS, (k + 1) * RAYS)
        scene = alone(tris, i)
        h = scene.intersect(out_o[part], w[part], np.full(RAYS, np.inf))
        self_hits += int(np.count_nonzero(h.prim != NO_HIT))
        keep = seen[part]
        blocked = scene.occluded(sh_o[part][keep], sh_d[part][keep], sh_far[part][keep])
        shadow_hits += int(np.count_nonzero(blocked))
    assert self_hits == SELF_HITS_ALLOWED, f"{self_hits}/{hit.size * RAYS} outgoing rays self-hit"
    assert shadow_hits == SELF_HITS_ALLOWED, (
        f"{shadow_hits}/{np.count_nonzero(seen)} shadow rays self-hit"
    )


def test_rays_leaving_random_spheres_never_hit_their_own_sphere():
    rng = np.random.default_rng(33)
    geo = baked(rng)
    spheres = geo.spheres
    n = len(spheres)
    assert n == SHAPES
    sets = [spheres.subset(np.array([i])) for i in range(n)]
    # First hit: a random ray aimed at a random point of each sphere.
    aim = spheres.centers + spheres.radii[:, None] * unit_vectors(rng, (n,))
    start = float32_origins(random_points(rng, n))
    d = (aim - start) / np.linalg.norm(aim - start, axis=1, keepdims=True)
    t, sid = np.full(n, np.inf), np.full(n, -1)
    for i, s in enumerate(sets):
        t[i : i + 1], sid[i : i + 1] = s.intersect(
            start[i : i + 1], d[i : i + 1], np.full(1, np.inf), np.full(1, -1)
        )
    hit = np.flatnonzero(sid >= 0)
    assert hit.size >= MIN_HIT_FRACTION * n, f"only {hit.size}/{n} first rays hit"
    none = np.zeros(hit.size)
    surf = decode(geo, start[hit], d[hit], t[hit], np.full(hit.size, NO_HIT), none, none, sid[hit])
    assert_finite(surf.p, surf.ng, surf.p_error)

    rows = np.repeat(np.arange(hit.size), RAYS)
    w = unit_vectors(rng, (hit.size * RAYS,))
    w *= np.where(np.sum(w * surf.ng[rows], axis=1) < 0.0, -1.0, 1.0)[:, None]  # outward
    out_o = offset_origin(surf.p[rows], surf.ng[rows], w, surf.p_error[rows])
    targets = random_points(rng, hit.size * RAYS)
    to_t = targets - surf.p[rows]
    cos = np.sum(to_t * surf.ng[rows], axis=1) / np.linalg.norm(to_t, axis=1)
    seen = cos > GRAZING_COS  # above the tangent plane: nothing of the sphere in the way
    sh_o, sh_d, sh_far = shadow_rays(surf, rows, targets)
    assert_finite(out_o, sh_o, sh_d, sh_far)
    self_hits = shadow_hits = 0
    for k, i in enumerate(hit):
        part = slice(k * RAYS, (k + 1) * RAYS)
        own = np.full(RAYS, i)
        _, found = sets[i].intersect(out_o[part], w[part], np.full(RAYS, np.inf), own)
        self_hits += int(np.count_nonzero(found >= 0))
        keep = seen[part]
        _, blocked = sets[i].intersect(
            sh_o[part][keep], sh_d[part][keep], sh_far[part][keep], own[keep]
        )
        shadow_hits += int(np.count_nonzero(blocked >= 0))
    assert self_hits == SELF_HITS_ALLOWED, f"{self_hits}/{hit.size * RAYS} outgoing rays self-hit"
    assert shadow_hits == SELF_HITS_ALLOWED, (
        f"{shadow_hits}/{np.count_nonzero(seen)} shadow rays self-hit"
    )
