"""Accelerator behaviour beyond the embreex contract: scene sharing, the must-hit retry.

The embreex contract (caller arrays, dtypes, miss decoding, t = 0, robust mode) is in
tests/numerics/test_embreex_contract.py; watertightness and the must-hit retry are in
tests/numerics/test_watertight.py.
"""

from __future__ import annotations

import numpy as np
import pytest

from engine.tracer.accel import NO_HIT, RETRY_TURN_RAD, Accelerator, turned

TRI = np.array([[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]])  # one triangle, z = 0


def test_kinds_with_the_same_visibility_share_one_embree_scene():
    v = np.concatenate([TRI, TRI + [0, 0, 1]]).astype(np.float32)
    every = np.ones(2, bool)
    a = Accelerator(v, {"camera": every, "shadow": np.array([True, False]), "reflection": every})
    assert a.by_kind["camera"] is a.by_kind["reflection"]
    assert a.by_kind["camera"] is not a.by_kind["shadow"]
    o = np.array([[0.2, 0.2, 3.0]])  # above both triangles
    d = np.array([[0.0, 0.0, -1.0]])
    assert a.intersect("camera", o, d, np.full(1, np.inf)).t[0] == pytest.approx(2.0)
    assert a.intersect("refraction", o, d, np.full(1, np.inf)).prim[0] == NO_HIT  # not built


@pytest.mark.parametrize("scale", [1.0, 1e-3, 1e3])
def test_a_retried_direction_is_turned_by_the_documented_angle_and_keeps_its_length(scale):
    d = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0], [0.6, 0.0, -0.8], [0.36, 0.48, 0.8]])
    d = d * scale
    t = turned(d)
    assert np.isfinite(t).all()
    np.testing.assert_allclose(np.linalg.norm(t, axis=1), scale, rtol=1e-11)  # 1 + angle^2 / 2
    sin = np.linalg.norm(np.cross(t, d), axis=1) / (np.linalg.norm(t, axis=1) * scale)
    np.testing.assert_allclose(np.arcsin(sin), RETRY_TURN_RAD, rtol=1e-6)


def test_must_hit_rays_that_miss_are_cast_again_and_recorded():
    a = Accelerator(TRI.astype(np.float32), {"camera": np.ones(1, bool)})
    calls = []
    a.recorder = lambda query, scene, o, d, tfar: calls.append(len(o))
    o = np.array([[0.2, 0.2, 1.0], [2.0, 2.0, 1.0], [3.0, 3.0, 1.0]])
    d = np.tile([0.0, 0.0, -1.0], (3, 1))
    hits = a.intersect("camera", o, d, np.full(3, np.inf), must_hit=np.array([True, True, False]))
    assert hits.retried == 1 and calls == [3, 1]  # only the missed must-hit ray, once
    assert hits.prim.tolist() == [0, NO_HIT, NO_HIT] and np.isinf(hits.t[1:]).all()


def test_a_sealed_miss_past_an_edge_stays_a_miss_and_a_must_hit_ray_takes_the_turned_hit():
    a = Accelerator(TRI.astype(np.float32), {"camera": np.ones(1, bool)})
    o = np.array([[-0.2 * RETRY_TURN_RAD, 0.3, 1.0]])  # just outside the edge x = 0
    d = np.array([[0.0, 0.0, -1.0]])  # turned() tilts it toward +x, into the triangle
    far = np.full(1, np.inf)
    assert a.intersect("camera", o, d, far).prim[0] == NO_HIT
    sealed = a.intersect("camera", o, d, far, seal=np.ones(1, bool))
    assert sealed.prim[0] == NO_HIT and sealed.retried == 2  # surface on one side only
    forced = a.intersect("camera", o, d, far, must_hit=np.ones(1, bool))
    assert forced.prim[0] == 0 and forced.t[0] == pytest.approx(1.0)


def test_a_ray_flagged_both_ways_keeps_its_must_hit_retry():
    a = Accelerator(TRI.astype(np.float32), {"camera": np.ones(1, bool)})
    o = np.array([[-0.2 * RETRY_TURN_RAD, 0.3, 1.0]])
    d = np.array([[0.0, 0.0, -1.0]])
    yes = np.ones(1, bool)
    hits = a.intersect("camera", o, d, np.full(1, np.inf), must_hit=yes, seal=yes)
    assert hits.prim[0] == 0 and hits.retried == 1


def test_sealed_misses_that_pass_outside_the_scene_bounds_are_not_cast_again():
    a = Accelerator(TRI.astype(np.float32), {"camera": np.ones(1, bool)})
    o = np.array([[0.2, 0.2, 1.0], [5.0, 5.0, 1.0]])
    d = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]])  # away from the triangle; beside it
    hits = a.intersect("camera", o, d, np.full(2, np.inf), seal=np.ones(2, bool))
    assert hits.retried == 0 and (hits.prim == NO_HIT).all()


def test_rays_from_far_away_start_at_the_bounding_box_and_report_the_whole_distance():
    far_tri = (TRI + [0.0, 0.0, -1e6]).astype(np.float32)
    a = Accelerator(far_tri, {"camera": np.ones(1, bool)})
    o = np.array([[0.2, 0.2, 0.0], [0.2, 0.2, -1e6 + 1.0]])
    d = np.tile([0.0, 0.0, -1.0], (2, 1))
    far = np.full(2, np.inf)
    _, step = a.by_kind["camera"].approach(o, d, far)
    assert step[0] > 0.999e6 and step[1] == 0.0  # only the far ray is moved
    hits = a.intersect("camera", o, d, far)
    assert (hits.prim == 0).all()
    np.testing.assert_allclose(hits.t, [1e6, 1.0], rtol=1e-7)


def test_far_rays_that_cannot_reach_the_bounding_box_are_not_cast():
    far_tri = (TRI + [0.0, 0.0, -1e6]).astype(np.float32)
    a = Accelerator(far_tri, {"camera": np.ones(1, bool)})
    calls = []
    a.recorder = lambda query, scene, o, d, tfar: calls.append((o.copy(), np.array(tfar)))
    o = np.zeros((2, 3))
    d = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]])  # away from the box; toward it
    hits = a.intersect("camera", o, d, np.array([np.inf, 10.0]))  # the second stops short
    assert (hits.prim == NO_HIT).all() and np.isinf(hits.t).all()
    assert all(len(o) == 0 or np.isfinite(np.concatenate([o.ravel(), t])).all() for o, t in calls)


def _wavy_grid(n: int = 40):
    """Points (p, 3) float32 of an n x n height field and its triangles' rows (m, 3)."""
    x, y = np.meshgrid(np.linspace(0.0, 1.0, n + 1), np.linspace(0.0, 1.0, n + 1))
    z = 0.1 * np.sin(7.0 * x) * np.cos(5.0 * y)
    points = np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1).astype(np.float32)
    i = (np.arange(n)[:, None] * (n + 1) + np.arange(n)[None]).ravel()
    rows = np.concatenate(
        [np.stack([i, i + 1, i + n + 2], 1), np.stack([i, i + n + 2, i + n + 1], 1)]
    )
    return points, rows.astype(np.int32)


def test_indexed_triangles_hit_exactly_as_their_corners_do():
    """Embree given shared points and indices sees the same float32 triangles in the same
    order as given their corners: the same primitive, t, u and v for every ray, also for a
    subset of the triangles (whose points are renumbered)."""
    points, rows = _wavy_grid()
    corners = points[rows]
    every = np.ones(len(rows), bool)
    half = np.arange(len(rows)) % 3 != 0
    visible = {"camera": every, "shadow": half}
    flat = Accelerator(corners, visible)
    indexed = Accelerator(corners, visible, indexed=(points, rows))
    rng = np.random.default_rng(5)
    o = np.column_stack([rng.random((4000, 2)), np.full(4000, 2.0)])
    d = np.column_stack([rng.normal(0.0, 0.2, (4000, 2)), -np.ones(4000)])
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    for kind in visible:
        a = flat.intersect(kind, o, d, np.full(4000, np.inf))
        b = indexed.intersect(kind, o, d, np.full(4000, np.inf))
        assert (a.prim != NO_HIT).mean() > 0.3
        for name in ("prim", "t", "u", "v"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


def test_a_baked_scenes_points_and_indices_are_its_corners():
    """Instances (one mirrored), a dropped zero-area triangle and two meshes: the placed
    points gathered by the corner indices are exactly the corners Embree would be given."""
    import scenes

    from engine.tracer.geometry import bake

    box = scenes.box_mesh((0.0, 0.0, 0.0), (1.0, 2.0, 3.0))
    box.instances = np.stack(
        [np.eye(4), np.diag([-1.0, 1.0, 1.0, 1.0]) @ scenes.translation((5, 0, 0))]
    )
    flat = scenes.grid_plane(-1, -1, 1, 1, cells=3)
    flat.vertices = np.concatenate([flat.vertices, [[9.0, 9.0, 0.0]]])
    flat.triangles = np.concatenate([flat.triangles, [[0, 1, 1]]])  # zero area: dropped
    flat.material_ids = np.concatenate([flat.material_ids, [0]])
    sc = scenes.scene(scenes.ortho_down((0.0, 0.0), 10.0, 4.0), scenes.materials({}), [box, flat])
    triangles = bake(sc).triangles
    np.testing.assert_array_equal(triangles.points32[triangles.corner_index], triangles.vertices32)
    assert len(triangles) == 2 * 12 + 18
