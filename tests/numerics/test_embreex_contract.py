"""Issue 4, case 14: the embreex contract of engine/tracer/accel.py (numerics notes 0.10, 7.24).

embreex 4.4 traps the wrapper must hide, each shown here on raw embreex next to the
wrapper: a float32 ``dists`` array is overwritten in place, float64 input raises,
``OCCLUDED`` with ``output`` returns a dict of uninitialised arrays, a miss keeps the
caller's ``tfar`` and primID -1 (which would index the last triangle), and there is no
``tnear``: a ray starting on a triangle hits it at t = 0 in robust mode, which is why
secondary rays start from :func:`engine.tracer.spawn.offset_origin`. Robust (watertight)
mode must be on. Conventions checked against a float64 oracle (Embree's
TriangleHitTest, 16 * FLT_EPSILON): ``t`` in units of |dir|, ``Ng = (v1-v0) x (v2-v0)``,
``p = (1-u-v) v0 + u v1 + v v2 = o + t d``.
"""

from __future__ import annotations

import numpy as np
import pytest
import scenes
from embreex import mesh_construction, rtcore_scene
from numerics_support import assert_finite

from engine.tracer.accel import NO_HIT, Accelerator, EmbreeTriangles, Hits
from engine.tracer.renderer import Renderer
from engine.tracer.spawn import offset_origin, triangle_point_error, vertex_extent
from engine.tracer.spheres import PROXY_MIN_SPHERES, SphereSet

FLT_EPSILON = 2.0**-23
HIT_TOLERANCE = 16 * FLT_EPSILON  # Embree verify.cpp TriangleHitTest
NG_TOLERANCE = 1e-6  # relative to |(v1-v0) x (v2-v0)|: Embree's float32 cross product
UNIT = np.array([[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]])  # z = 0, normal +z
GENERIC = np.array([[[0.3, -0.2, 0.1], [1.7, 0.4, -0.3], [-0.5, 1.2, 0.8]]])  # tilted
ID_OFFSET = 10  # wrapper ids: local primID i -> baked triangle i + ID_OFFSET


def wrapped(triangles: np.ndarray = UNIT) -> EmbreeTriangles:
    """The tracer's one-scene wrapper over ``triangles``, ids shifted by ID_OFFSET."""
    return EmbreeTriangles(triangles.astype(np.float32), np.arange(len(triangles)) + ID_OFFSET)


def raw_scene(triangles: np.ndarray = UNIT, robust: bool = True) -> rtcore_scene.EmbreeScene:
    """A bare embreex scene, to show what the wrapper protects against."""
    scene = rtcore_scene.EmbreeScene(robust=robust)
    mesh_construction.TriangleMesh(scene, triangles.astype(np.float32))
    return scene


def rays_down(points: list[list[float]], dtype: type = np.float64) -> tuple[np.ndarray, np.ndarray]:
    """Rays from 1 above each (x, y) point straight down onto z = 0."""
    p = np.asarray(points, np.float64)
    o = np.column_stack([p, np.ones(len(p))])
    return o.astype(dtype), np.tile([0.0, 0.0, -1.0], (len(p), 1)).astype(dtype)


def assert_finite_hits(hits: Hits) -> None:
    """Hit distances (where hit) and barycentrics hold no NaN or Inf."""
    assert_finite(hits.t[hits.prim != NO_HIT], hits.u, hits.v)


# (x, y) of rays down onto UNIT: hit, miss beside it, hit but beyond a tfar of 0.5, miss
POINTS = [[0.2, 0.2], [2.0, 2.0], [0.1, 0.6], [-0.1, 0.5]]
TFAR = [5.0, 5.0, 0.5, 5.0]
EXPECT_HIT = [True, False, False, False]


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize("query", ["intersect", "intersect_must_hit", "occluded"])
def test_callers_origins_directions_and_tfar_are_unchanged(dtype, query):
    o, d = rays_down(POINTS, dtype)
    tfar = np.array(TFAR, dtype)
    before = [a.copy() for a in (o, d, tfar)]
    accel = Accelerator(UNIT.astype(np.float32), {"camera": np.ones(1, bool)})
    if query == "occluded":
        got = accel.occluded(o, d, tfar, "camera")
    else:
        must_hit = np.ones(len(o), bool) if query == "intersect_must_hit" else None
        hits = accel.intersect("camera", o, d, tfar, must_hit)
        assert_finite_hits(hits)
        got = hits.prim != NO_HIT
    assert_finite(got)
    assert got.tolist() == EXPECT_HIT
    for a, b in zip((o, d, tfar), before, strict=True):
        assert a.dtype == b.dtype and np.array_equal(a, b), "a caller's array was modified"


def test_raw_embreex_overwrites_a_float32_dists_array_in_place():
    """The trap the wrapper's copy protects against (documentation of embreex)."""
    o, d = rays_down(POINTS, np.float32)
    dists = np.array(TFAR, np.float32)
    raw_scene().run(o, d, dists=dists, output=1)
    assert_finite(dists)
    assert dists[0] == pytest.approx(1.0) and dists[1] == TFAR[1]


@pytest.mark.parametrize("layout", ["float64", "strided_float64", "strided_float32"])
def test_float64_and_strided_inputs_give_the_float32_result(layout):
    o, d = rays_down(POINTS, np.float32 if layout.endswith("float32") else np.float64)
    if layout.startswith("strided"):  # every other row of a twice-as-long array
        o, d = np.repeat(o, 2, axis=0)[::2], np.repeat(d, 2, axis=0)[::2]
        assert not o.flags.c_contiguous
    s = wrapped()
    tfar = np.array(TFAR)
    got = s.intersect(o, d, tfar)
    o32, d32 = rays_down(POINTS, np.float32)
    ref = s.intersect(o32, d32, tfar.astype(np.float32))
    assert_finite_hits(got)
    for a, b in zip((got.t, got.prim, got.u, got.v), (ref.t, ref.prim, ref.u, ref.v), strict=True):
        assert np.array_equal(a, b)
    assert got.t.dtype == np.float64 and got.prim.dtype == np.int64
    assert np.array_equal(s.occluded(o, d, tfar), s.occluded(o32, d32, tfar.astype(np.float32)))
    with pytest.raises(ValueError, match="dtype"):  # what raw embreex does with float64
        raw_scene().run(rays_down(POINTS)[0], d32)


def test_misses_decode_to_no_hit_with_infinite_t_and_zero_barycentrics():
    o, d = rays_down(POINTS)
    tfar = np.array(TFAR)
    raw = raw_scene().run(
        o.astype(np.float32), d.astype(np.float32), dists=tfar.astype(np.float32), output=1
    )
    miss = ~np.array(EXPECT_HIT)
    # Raw embreex on a miss: primID -1 (numpy would index the last triangle with it) and
    # tfar left at the caller's value (it would read as a hit distance).
    assert (raw["primID"][miss] == -1).all() and np.array_equal(raw["tfar"][miss], tfar[miss])
    hits = wrapped(np.concatenate([UNIT, UNIT + [0.0, 0.0, -5.0]])).intersect(o, d, tfar)
    assert_finite_hits(hits)
    assert (hits.prim[miss] == NO_HIT).all() and np.isinf(hits.t[miss]).all()
    assert (hits.u[miss] == 0.0).all() and (hits.v[miss] == 0.0).all()
    assert hits.prim[0] == ID_OFFSET  # the upper triangle, via ids
    assert hits.t[0] == pytest.approx(1.0, rel=2**-22)  # a float32 step or two, by CPU
    assert hits.u[0] == pytest.approx(0.2) and hits.v[0] == pytest.approx(0.2)


def test_occlusion_answers_come_without_embree_output():
    """With ``output`` an OCCLUDED query returns a dict, not hit ids: ``ids >= 0`` on it
    would raise, so correct boolean answers show the wrapper never asks for it."""
    o, d = rays_down(POINTS, np.float32)
    assert isinstance(raw_scene().run(o, d, query="OCCLUDED", output=1), dict)
    blocked = wrapped().occluded(o, d, np.array(TFAR))
    assert_finite(blocked)
    assert blocked.dtype == bool and blocked.tolist() == EXPECT_HIT


# Points exactly on UNIT (float32-exact), and the directions leaving it on either side.
ON_SURFACE = np.array([[0.25, 0.25, 0.0], [0.5, 0.125, 0.0], [0.1, 0.7, 0.0]])
LEAVING = [[0.0, 0.0, 1.0], [0.0, 0.0, -1.0], [0.6, 0.0, 0.8], [0.0, -0.6, -0.8]]


@pytest.mark.parametrize("height", [0.0, 0.5], ids=["in_a_coordinate_plane", "off_it"])
@pytest.mark.parametrize("direction", LEAVING)
def test_a_ray_starting_on_a_triangle_hits_it_at_t_zero_unless_its_origin_is_offset(
    direction, height
):
    """Why secondary rays need offsets: robust Embree accepts t = tnear = 0.

    The triangle lies in the plane z = height (z = 0: a coordinate plane of the
    camera-relative space, where every z the error bound sees is exactly 0).
    """
    tri = UNIT + [0.0, 0.0, height]
    on = ON_SURFACE + [0.0, 0.0, height]
    d = np.tile(direction, (len(on), 1))
    far = np.full(len(d), np.inf)
    s = wrapped(tri)
    hits = s.intersect(on, d, far)
    assert_finite_hits(hits)
    assert (hits.prim == ID_OFFSET).all() and (hits.t == 0.0).all()
    assert s.occluded(on, d, far).all()  # a shadow ray would be blocked by its own triangle
    verts = np.broadcast_to(tri, (len(d), 3, 3))
    normal = np.tile([0.0, 0.0, 1.0], (len(d), 1))
    origin = offset_origin(on, normal, d, triangle_point_error(vertex_extent(verts), on))
    assert_finite(origin)
    assert (np.sign(origin[:, 2] - height) == np.sign(d[:, 2])).all(), "origin not moved off"
    assert (s.intersect(origin, d, far).prim == NO_HIT).all()
    assert not s.occluded(origin, d, far).any()


def test_embree_scenes_are_robust_for_every_ray_kind_and_for_sphere_proxies():
    """Flag and behaviour: only robust mode accepts t = 0 (non-robust Moeller: t > tnear)."""
    v = np.concatenate([UNIT, UNIT + [0.0, 0.0, 2.0]]).astype(np.float32)
    visible = {"camera": np.ones(2, bool), "shadow": np.array([True, False])}
    accel = Accelerator(v, {**visible, "reflection": np.array([False, True])})
    centers = np.column_stack(
        [np.arange(PROXY_MIN_SPHERES) * 3.0, np.zeros((PROXY_MIN_SPHERES, 2))]
    )
    proxies = SphereSet(centers, np.ones(PROXY_MIN_SPHERES), np.arange(PROXY_MIN_SPHERES)).proxies
    built = [s for s in accel.by_kind.values() if s is not None] + [proxies]
    assert len(built) == 4 and all(s.robust for s in built), "an Embree scene is not robust"
    d = np.tile([0.0, 0.0, 1.0], (len(ON_SURFACE), 1))
    far = np.full(len(d), np.inf)
    for kind in ("camera", "shadow"):
        hits = accel.intersect(kind, ON_SURFACE, d, far)
        assert_finite_hits(hits)
        assert (hits.t == 0.0).all(), f"{kind} scene is not in robust mode"
    loose = raw_scene(robust=False).run(ON_SURFACE.astype(np.float32), d.astype(np.float32))
    assert (loose == -1).all(), "non-robust Embree misses at t = 0: the check can tell"


@pytest.mark.parametrize("scale", [1.0, 1e3, 1e-3])
def test_t_is_in_units_of_the_direction_length(scale):
    o, d = rays_down([[0.2, 0.2]])
    hits = wrapped().intersect(o, d * scale, np.full(1, np.inf))
    assert_finite_hits(hits)
    assert hits.t[0] == pytest.approx(1.0 / scale, rel=1e-6)  # the hit is 1 away


@pytest.mark.parametrize("position", [0.0, 1e3, 1e5])
def test_hits_match_a_float64_oracle_within_16_flt_epsilon(position):
    """Embree's TriangleHitTest: u, v, t against the exact solution for the float32 ray;
    ``Ng`` parallel to (v1-v0) x (v2-v0) and equal to the tracer's baked normal; the
    barycentric point reproduces o + t d within 16 ulp."""
    tri = (GENERIC + position).astype(np.float32)
    v = tri[0].astype(np.float64)
    e1, e2 = v[1] - v[0], v[2] - v[0]
    n = np.cross(e1, e2) / np.linalg.norm(np.cross(e1, e2))  # the oracle's unit normal
    rng = np.random.default_rng(14)
    b = rng.uniform(0.05, 0.9, (1024, 2))
    b = b[b.sum(axis=1) < 0.95][:256]  # 256 points away from the edges
    p = v[0] + b[:, :1] * e1 + b[:, 1:] * e2
    t1 = np.cross(n, [1.0, 0.0, 0.0])
    t1 /= np.linalg.norm(t1)
    ab = rng.uniform(-1.0, 1.0, (len(p), 2))
    g = n + ab[:, :1] * t1 + ab[:, 1:] * np.cross(n, t1)  # origins 2 away, <= 55 deg off normal
    o = (p + 2.0 * g / np.linalg.norm(g, axis=1, keepdims=True)).astype(np.float32)
    d = p - o
    d = (d / np.linalg.norm(d, axis=1, keepdims=True)).astype(np.float32)
    o64, d64 = o.astype(np.float64), d.astype(np.float64)
    hits = wrapped(tri).intersect(o, d, np.full(len(o), np.inf))
    assert_finite_hits(hits)
    assert (hits.prim == ID_OFFSET).all()
    # Oracle: o + t d = v0 + u e1 + v e2 for the float32 ray and triangle, in float64.
    m = np.stack([np.broadcast_to(e1, d64.shape), np.broadcast_to(e2, d64.shape), -d64], axis=2)
    exact = np.linalg.solve(m, (o64 - v[0])[..., None])[..., 0]
    assert np.abs(hits.u - exact[:, 0]).max() <= HIT_TOLERANCE
    assert np.abs(hits.v - exact[:, 1]).max() <= HIT_TOLERANCE
    assert (np.abs(hits.t - exact[:, 2]) <= HIT_TOLERANCE * exact[:, 2]).all()
    bary = (1.0 - hits.u - hits.v)[:, None] * v[0] + hits.u[:, None] * v[1] + hits.v[:, None] * v[2]
    ulp = np.spacing(np.float32(max(np.abs(o64).max(), np.abs(v).max()))).astype(np.float64)
    gap = np.abs(bary - (o64 + hits.t[:, None] * d64)).max()
    assert gap <= 16 * ulp, f"barycentric point {gap / ulp:.1f} ulp from o + t d"

    raw = raw_scene(tri).run(o, d, output=1)
    ng = raw["Ng"].astype(np.float64)
    assert_finite(ng)
    cross = np.cross(e1, e2)
    ng_gap = np.abs(ng - cross).max() / np.linalg.norm(cross)
    assert ng_gap <= NG_TOLERANCE, f"Ng differs from (v1-v0) x (v2-v0) by {ng_gap:.1e}"
    camera = scenes.perspective_camera(np.eye(4))
    mesh = scenes.Mesh(tri[0].astype(np.float64), np.array([[0, 1, 2]]), np.zeros(1, np.int32))
    baked = Renderer(
        scenes.scene(camera, scenes.materials(scenes.diffuse()), [mesh]), scenes.settings()
    )
    normal = baked.geometry.triangles.normal[0]
    np.testing.assert_allclose(normal, ng[0] / np.linalg.norm(ng[0]), atol=NG_TOLERANCE)
