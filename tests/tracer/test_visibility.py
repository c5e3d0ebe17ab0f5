"""Per-object ray visibility of analytic spheres: camera, shadow and mirror rays each honour it."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scenes
from scenes import diffuse, grid_plane, materials, mirror, ortho_down, point_light, render, settings

SIZE = 40  # pixels across 4 m: 0.1 m per pixel, pixel (i, j) centre at -2 + 0.1 (i + 0.5)


def pixel(x: float, y: float) -> tuple[int, int]:
    """Row, column of the pixel whose centre is nearest world (x, y) on the floor."""
    return int((y + 2.0) / 0.1), int((x + 2.0) / 0.1)


def sphere_over_floor(floor_material: int = 0, **visibility):
    """A sphere at (0, 0, 1), r = 0.5, over a floor, lit from (3, 0, 5): its shadow falls
    around (-0.75, 0) on the floor, beside the sphere as the camera looks straight down."""
    sph = scenes.spheres([(0.0, 0.0, 1.0)], [0.5], [1])
    sph = dataclasses.replace(sph, **{k: np.array([v]) for k, v in visibility.items()})
    green = diffuse((0.1, 0.8, 0.1), emission=(0.0, 0.3, 0.0))  # glows: seen even unlit
    mats = materials(diffuse((0.5, 0.5, 0.5)), green, mirror())
    return scenes.scene(
        ortho_down((0.0, 0.0), 10.0, 4.0),
        mats,
        [grid_plane(-3, -3, 3, 3, material=floor_material)],
        sph,
        [point_light((3.0, 0.0, 5.0), 1000.0)],
    )


def rendered(sc) -> np.ndarray:
    img, _ = render(sc, settings(SIZE, SIZE))
    return img.rgba[..., :3]


@pytest.fixture(scope="module")
def visible():
    return rendered(sphere_over_floor())


def test_a_camera_invisible_sphere_is_not_seen_but_still_casts_its_shadow(visible):
    img = rendered(sphere_over_floor(visible_to_camera=False))
    top, shadow = pixel(0.0, 0.0), pixel(-0.75, 0.0)
    assert visible[top][1] > 2 * visible[top][0]  # the green sphere
    assert img[top][1] < 1.5 * img[top][0]  # grey floor where the sphere was
    assert img[shadow].max() == 0.0 and visible[shadow].max() == 0.0


def test_a_sphere_that_casts_no_shadow_is_seen_and_leaves_the_floor_lit(visible):
    img = rendered(sphere_over_floor(casts_shadows=False))
    top, shadow = pixel(0.0, 0.0), pixel(-0.75, 0.0)
    np.testing.assert_array_equal(img[top], visible[top])
    assert img[shadow].max() > 0.05


def test_a_sphere_invisible_to_glossy_rays_is_missing_from_a_mirror_floor():
    shown = rendered(sphere_over_floor(floor_material=2, visible_to_camera=False))
    hidden = rendered(
        sphere_over_floor(floor_material=2, visible_to_camera=False, visible_to_glossy=False)
    )
    top = pixel(0.0, 0.0)
    assert shown[top][1] > 0.05  # the mirror floor reflects the green sphere above it
    assert hidden[top].max() < 1e-6  # black world in the mirror instead
