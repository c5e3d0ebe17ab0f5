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
