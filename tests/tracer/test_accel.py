"""The embreex contract of engine/tracer/accel.py (numerics_notes §0.10, §7 item 24).

embreex traps the wrapper must hide: a float32 ``dists`` array is overwritten
in place, float64 input raises, OCCLUDED with ``output`` returns uninitialised
arrays, u/v are garbage on misses, and there is no tnear (a ray starting on a
triangle hits it at t = 0). Robust (watertight) mode must be on.
"""

from __future__ import annotations

import numpy as np
import pytest
import scenes
from embreex import mesh_construction, rtcore_scene

from engine.tracer import accel
from engine.tracer.accel import NO_HIT, Accelerator, EmbreeTriangles

TRI = np.array([[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]])  # one triangle, z = 0


def tri_scene(triangles=TRI):
    return EmbreeTriangles(np.asarray(triangles, np.float32), np.arange(len(triangles)) + 10)


def rays_down(points):
    """Rays from 1 above each (x, y) point straight down onto z = 0, float64."""
    p = np.asarray(points, np.float64)
    o = np.column_stack([p, np.ones(len(p))])
    return o, np.tile([0.0, 0.0, -1.0], (len(p), 1))


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_callers_tfar_array_is_unchanged_after_intersect_and_occluded(dtype):
    s = tri_scene()
    o, d = rays_down([[0.2, 0.2], [2.0, 2.0], [0.1, 0.6]])
    tfar = np.array([5.0, 5.0, 0.5], dtype)
    before = tfar.copy()
    hits = s.intersect(o, d, tfar)
    assert np.array_equal(tfar, before) and tfar.dtype == dtype
    blocked = s.occluded(o, d, tfar)
    assert np.array_equal(tfar, before)
    np.testing.assert_allclose(hits.t, [1.0, np.inf, np.inf])  # tfar = 0.5 stops the third ray
    assert blocked.tolist() == [True, False, False]


def test_float64_inputs_are_accepted_and_converted():
    s = tri_scene()
    o, d = rays_down([[0.2, 0.3], [0.7, 0.1]])
    h64 = s.intersect(o, d, np.full(2, np.inf))
    h32 = s.intersect(o.astype(np.float32), d.astype(np.float32), np.full(2, np.inf, np.float32))
    for a, b in zip((h64.t, h64.prim, h64.u, h64.v), (h32.t, h32.prim, h32.u, h32.v), strict=True):
        assert np.array_equal(a, b)
    assert h64.t.dtype == np.float64 and h64.prim.dtype == np.int64
    with pytest.raises(ValueError):  # what the wrapper protects against
        raw = rtcore_scene.EmbreeScene(robust=True)
        mesh_construction.TriangleMesh(raw, TRI.astype(np.float32))
        raw.run(o, d.astype(np.float32))


def test_hits_are_decoded_only_where_a_ray_hit():
    s = tri_scene()
    o, d = rays_down([[0.25, 0.5], [3.0, 3.0], [-0.1, 0.5], [0.6, 0.3]])
    h = s.intersect(o, d, np.full(4, np.inf))
    miss = np.array([False, True, True, False])
    assert (h.prim[miss] == NO_HIT).all() and (h.prim[~miss] == 10).all()  # baked index via ids
    assert np.isinf(h.t[miss]).all()
    assert (h.u[miss] == 0).all() and (h.v[miss] == 0).all()
    # p = (1 - u - v) v0 + u v1 + v v2 reproduces o + t d (Embree's convention)
    p = (1 - h.u[~miss, None] - h.v[~miss, None]) * TRI[0, 0] + h.u[~miss, None] * TRI[0, 1]
    p += h.v[~miss, None] * TRI[0, 2]
    np.testing.assert_allclose(p, o[~miss] + h.t[~miss, None] * d[~miss], atol=16 * 2**-24)


def test_t_is_in_units_of_the_direction_length():
    s = tri_scene()
    o, d = rays_down([[0.2, 0.2]])
    assert s.intersect(o, d * 1000.0, np.full(1, np.inf)).t[0] == pytest.approx(1e-3, rel=1e-6)


def test_ray_starting_exactly_on_a_triangle_hits_it_at_t_zero_raw_embreex():
    """Why secondary rays need origin offsets: robust Embree accepts t = tnear = 0."""
    raw = rtcore_scene.EmbreeScene(robust=True)
    mesh_construction.TriangleMesh(raw, TRI.astype(np.float32))
    o = np.array([[0.25, 0.25, 0.0]], np.float32)
    d = np.array([[0.0, 0.0, 1.0]], np.float32)  # leaving the surface
    out = raw.run(o, d, dists=np.array([np.inf], np.float32), output=1)
    assert out["primID"][0] == 0 and out["tfar"][0] == 0.0
    assert tri_scene().occluded(o, d, np.array([10.0]))[0]  # so a shadow ray would be blocked


def test_occlusion_queries_never_ask_embree_for_output():
    s = tri_scene()
    calls = []

    class Spy:
        def __init__(self, scene):
            self.scene = scene

        def run(self, *args, **kwargs):
            calls.append(kwargs)
            return self.scene.run(*args, **kwargs)

    s.scene = Spy(s.scene)
    o, d = rays_down([[0.2, 0.2], [2.0, 2.0]])
    blocked = s.occluded(o, d, np.full(2, 10.0))
    assert blocked.dtype == bool and blocked.tolist() == [True, False]
    assert calls and all(c.get("query") == "OCCLUDED" and not c.get("output") for c in calls)
    assert all(isinstance(c.get("dists"), np.ndarray) for c in calls)


def test_scenes_are_built_in_robust_mode(monkeypatch):
    made = []
    real = rtcore_scene.EmbreeScene

    def spy(*args, **kwargs):
        made.append(kwargs)
        return real(*args, **kwargs)

    monkeypatch.setattr(rtcore_scene, "EmbreeScene", spy)
    tri_scene()
    Accelerator(TRI.astype(np.float32), {"camera": np.ones(1, bool), "shadow": np.ones(1, bool)})
    assert made and all(kw.get("robust") is True for kw in made)
    assert accel._embreex()[0] is rtcore_scene


def test_rays_aimed_exactly_at_shared_edges_and_vertices_never_slip_through():
    """Watertightness on a rotated 64 x 64 grid: 0 leaks (robust=False leaks hundreds here)."""
    g = scenes.grid_plane(-1, -1, 1, 1, cells=64)
    rot = scenes.rotation((1.0, 2.0, 3.0), 0.7)[:3, :3]
    tri = (g.vertices @ rot.T)[g.triangles].astype(np.float32)
    edges = [0.5 * (tri[:, a] + tri[:, b]) for a, b in ((0, 1), (1, 2), (2, 0))]
    targets = np.concatenate([*edges, tri.reshape(-1, 3)]).astype(np.float32)
    local = targets.astype(np.float64) @ rot
    targets = targets[(np.abs(local[:, :2]) < 0.999).all(axis=1)]  # not the outer border
    normal = rot[:, 2]
    o = (targets + 3.0 * normal).astype(np.float32)
    d = np.broadcast_to(-normal, o.shape).astype(np.float32)
    hits = EmbreeTriangles(tri, np.arange(len(tri))).intersect(o, d, np.full(len(o), np.inf))
    assert (hits.prim == NO_HIT).sum() == 0

    loose = rtcore_scene.EmbreeScene(robust=False)
    mesh_construction.TriangleMesh(loose, tri)
    assert (loose.run(o, d.copy(), output=1)["primID"] < 0).sum() > 100  # the test can tell


def test_kinds_with_the_same_visibility_share_one_embree_scene():
    v = np.concatenate([TRI, TRI + [0, 0, 1]]).astype(np.float32)
    every = np.ones(2, bool)
    a = Accelerator(v, {"camera": every, "shadow": np.array([True, False]), "reflection": every})
    assert a.by_kind["camera"] is a.by_kind["reflection"]
    assert a.by_kind["camera"] is not a.by_kind["shadow"]
    o, d = rays_down([[0.2, 0.2]])
    o = o + [0, 0, 2]  # above both triangles
    assert a.intersect("camera", o, d, np.full(1, np.inf)).t[0] == pytest.approx(2.0)
    assert a.intersect("refraction", o, d, np.full(1, np.inf)).prim[0] == NO_HIT  # not built
