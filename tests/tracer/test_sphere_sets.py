"""Many analytic spheres: rays find candidates through Embree boxes and get the same hits."""

from __future__ import annotations

import numpy as np
import pytest
import scenes
from scenes import diffuse, grid_plane, look_at, materials, perspective_camera, render, settings

from engine.tracer import spheres as spheres_module
from engine.tracer.spheres import PROXY_MIN_SPHERES, SphereSet, intersect_spheres
from engine.tracer.vec import normalize


def sphere_cloud(count: int, seed: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """Overlapping spheres of very different sizes in a 10 m cube."""
    rng = np.random.default_rng(seed)
    return rng.uniform(-5, 5, (count, 3)), 10 ** rng.uniform(-2, 0, count)


def random_rays(centers, radii, n: int, seed: int = 7):
    """Rays from anywhere, a quarter starting on a sphere (half of those heading into it)."""
    rng = np.random.default_rng(seed)
    origins = rng.uniform(-8, 8, (n, 3))
    on = rng.integers(0, len(radii), n // 4)
    origins[: n // 4] = centers[on] + radii[on, None] * normalize(rng.normal(size=(n // 4, 3)))
    origin_sphere = np.full(n, -1)
    origin_sphere[: n // 4] = on
    return origins, normalize(rng.normal(size=(n, 3))), origin_sphere


@pytest.mark.parametrize("tfar", [np.inf, 3.0])
def test_boxes_find_the_same_closest_sphere_as_testing_every_sphere(tfar):
    centers, radii = sphere_cloud(300)
    origins, directions, origin_sphere = random_rays(centers, radii, 20000)
    far = np.full(len(origins), tfar)
    boxed = SphereSet(centers, radii, np.arange(300))
    assert boxed.proxies is not None
    t, hit = boxed.intersect(origins, directions, far, origin_sphere)
    t_all, hit_all = intersect_spheres(origins, directions, far, centers, radii, origin_sphere)
    assert (hit >= 0).sum() > len(origins) // 10
    np.testing.assert_array_equal(hit, hit_all)
    np.testing.assert_array_equal(t, t_all)


def test_a_field_of_spheres_renders_the_same_with_and_without_boxes(monkeypatch):
    centers, radii = sphere_cloud(2 * PROXY_MIN_SPHERES, seed=11)
    centers[:, 2] = np.abs(centers[:, 2]) + 1.0
    sc = scenes.scene(
        perspective_camera(look_at((0, -18, 9), (0, 0, 2)), 35.0),
        materials(diffuse((0.6, 0.6, 0.6)), diffuse((0.2, 0.4, 0.8), ks=(0.5,) * 3)),
        [grid_plane(-10, -10, 10, 10, material=0)],
        scenes.spheres(centers, radii, np.ones(len(radii), np.int32)),
        [scenes.point_light((3.0, -4.0, 12.0), 3000.0)],
    )
    boxed, r = render(sc, settings(48, 32))
    assert r.geometry.spheres.subset(r.geometry.spheres.ids("camera")).proxies is not None
    monkeypatch.setattr(spheres_module, "PROXY_MIN_SPHERES", 10**9)
    looped, r2 = render(sc, settings(48, 32))
    assert r2.geometry.spheres.subset(r2.geometry.spheres.ids("camera")).proxies is None
    np.testing.assert_array_equal(boxed.rgba, looped.rgba)


@pytest.mark.parametrize("count", [PROXY_MIN_SPHERES - 1, PROXY_MIN_SPHERES])
def test_boxes_are_used_only_from_the_threshold_on(count):
    centers, radii = sphere_cloud(count)
    boxed = SphereSet(centers, radii, np.arange(count)).proxies is not None
    assert boxed == (count >= PROXY_MIN_SPHERES)


def filler(count: int = PROXY_MIN_SPHERES) -> tuple[np.ndarray, np.ndarray]:
    """Spheres far from the rays under test, only there to switch the boxes on."""
    return np.column_stack([np.arange(count) * 3.0 + 100.0, np.zeros(count), np.zeros(count)]), (
        np.full(count, 0.5)
    )


def boxed_and_reference(centers, radii, origins, directions, tfar):
    n = len(origins)
    origin_sphere = np.full(n, -1)
    far = np.full(n, tfar)
    sset = SphereSet(centers, radii, np.arange(len(radii)))
    assert sset.proxies is not None
    return (
        sset.intersect(origins, directions, far, origin_sphere),
        intersect_spheres(origins, directions, far, centers, radii, origin_sphere),
    )


def test_a_ray_starting_inside_a_box_finds_its_sphere_before_a_short_tfar():
    fc, fr = filler()
    centers, radii = np.vstack([[0.0, 0.0, 0.0], fc]), np.concatenate([[1.0], fr])
    (t, hit), (t_ref, hit_ref) = boxed_and_reference(
        centers, radii, np.array([[0.1, 0.05, -1.01]]), np.array([[0.0, 0.0, 1.0]]), 0.5
    )
    assert hit_ref[0] == 0 and hit[0] == 0 and t[0] == t_ref[0]


def test_a_box_whose_entry_face_is_shared_with_another_is_not_skipped():
    fc, fr = filler()
    for first, second in ((0, 1), (1, 0)):
        pair = np.array([[0.0, 0.0, 10.0], [0.0, 0.0, 9.49]])[[first, second]]
        pair_r = np.array([1.0, 0.5])[[first, second]]
        centers, radii = np.vstack([pair, fc]), np.concatenate([pair_r, fr])
        (t, hit), (t_ref, hit_ref) = boxed_and_reference(
            centers, radii, np.array([[0.1, 0.05, 0.0]]), np.array([[0.0, 0.0, 1.0]]), np.inf
        )
        assert hit[0] == hit_ref[0] and t[0] == t_ref[0]


@pytest.mark.parametrize("distance", [1e4, 1e5])
def test_small_spheres_far_away_are_still_hit(distance):
    rng = np.random.default_rng(5)
    centers = distance * normalize(rng.normal(size=(400, 3)))
    radii = 10 ** rng.uniform(-4, 0.5, 400)  # the smallest cannot have a float32 box there
    targets = centers[rng.integers(0, 400, 4000)]
    directions = normalize(targets)
    (t, hit), (t_ref, hit_ref) = boxed_and_reference(
        centers, radii, np.zeros((4000, 3)), directions, np.inf
    )
    assert (hit_ref >= 0).all()
    assert 0 < SphereSet(centers, radii, np.arange(400)).direct.size < 400
    np.testing.assert_array_equal(hit, hit_ref)
    np.testing.assert_array_equal(t, t_ref)


def _cull_rays(center: np.ndarray, radius: float, n: int, seed: int = 11):
    """Rays that stress the cull: starting on the sphere (half heading in), inside it,
    grazing it within 1e-9 of its radius, aimed at it from 1e7 radii away, and from 2 to 20
    radii away in any direction (most of which miss)."""
    rng = np.random.default_rng(seed)
    unit = normalize(rng.normal(size=(n, 3)))
    d = normalize(rng.normal(size=(n, 3)))
    group = np.array_split(np.arange(n), 5)
    on, inside, graze, far, around = group
    origins = center + radius * unit  # on the sphere
    origins[inside] = center + radius * rng.uniform(0, 0.999, (inside.size, 1)) * unit[inside]
    side = normalize(np.cross(d[graze], unit[graze]))  # perpendicular to d
    offset = radius * (1.0 + rng.uniform(-1e-9, 1e-9, (graze.size, 1)))
    origins[graze] = center + offset * side - 50.0 * radius * d[graze]
    origins[far] = center + 1e7 * radius * unit[far]
    aim = center + radius * rng.uniform(-1.2, 1.2, (far.size, 3))
    d[far] = normalize(aim - origins[far])
    origins[around] = center + radius * rng.uniform(2.0, 20.0, (around.size, 1)) * unit[around]
    own = np.zeros(n, bool)
    own[on] = True
    return origins, d, own


@pytest.mark.parametrize("radius", [1e-6, 1.0, 1e4])
def test_the_cull_keeps_every_ray_the_stable_test_hits(radius):
    center = np.array([0.3, -2.0, 1.7]) * radius * 10.0
    origins, directions, own = _cull_rays(center, radius, 40_000)
    t_all = spheres_module._pair_hit(origins, directions, center, radius, own)
    kept = np.zeros(len(origins), bool)
    kept[spheres_module._candidates(origins, directions, center, radius)] = True
    assert np.isfinite(t_all).sum() > len(origins) // 4  # the stress rays do hit
    assert np.isinf(t_all[~kept]).all(), f"{np.isfinite(t_all[~kept]).sum()} hits culled"
    assert (~kept).sum() > len(origins) // 8  # and the cull does drop rays
