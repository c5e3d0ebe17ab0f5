"""Light linking: a light with receivers lights only the objects it links (Blender's
receiver collections), and costs no shadow rays elsewhere."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import scenes
from scenes import diffuse, grid_plane, materials, ortho_down, render, settings, sun_light

SUN = 3.0
LIT = 0.5 / np.pi * SUN


def two_halves(receivers=None, sphere_object=None):
    """Two 2 m planes side by side (objects 0, left, and 1, right) under a sun from above;
    a small analytic sphere of object ``sphere_object`` in the middle, high up."""
    left = replace(grid_plane(-2, -1, 0, 1), instance_objects=np.array([0], np.int32))
    right = replace(grid_plane(0, -1, 2, 1), instance_objects=np.array([1], np.int32))
    sun = replace(sun_light((0.0, 0.0, -1.0), SUN), receivers=receivers)
    sph = None
    if sphere_object is not None:
        sph = scenes.spheres([(1.0, 0.0, 0.5)], [0.2], [0])
        sph.objects = np.array([sphere_object], np.int32)
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, 4.0), materials(diffuse()), [left, right], sph, [sun]
    )
    img, renderer = render(sc, settings(16, 8))
    return img.rgba[..., 0].astype(np.float64), renderer


def test_a_linked_light_lights_only_its_receivers():
    got, renderer = two_halves(np.array([True, False]))
    np.testing.assert_allclose(got[:, :8], LIT, rtol=1e-6)
    np.testing.assert_array_equal(got[:, 8:], 0.0)
    assert renderer.stats.rays["shadow"] == 8 * 8  # the right half casts none
    assert "light linking: 1 light(s) light only their receivers" in renderer.plan.summary()


def test_an_unlinked_light_lights_everything_and_the_plan_says_so():
    got, renderer = two_halves(None)
    np.testing.assert_allclose(got, LIT, rtol=1e-6)
    assert "light linking: off" in renderer.plan.summary()


def test_a_linked_sphere_is_lit_or_not_by_its_own_object():
    """The sphere (object 1) on the unlit side of the link stays dark, and still shadows."""
    dark, _ = two_halves(np.array([True, False]), sphere_object=1)
    lit, _ = two_halves(np.array([True, True]), sphere_object=0)
    centre = (4, 12)  # the pixel under the sphere's middle
    assert dark[centre] == 0.0 and lit[centre] > 0.0


def test_shadow_linking_lets_only_the_blockers_cast_the_lights_shadow():
    """A card (object 2) over the left half: with blockers that leave it out, the sun lights
    the floor under it; with blockers that name it, it shadows."""
    card = replace(grid_plane(-2, -1, 0, 1, z=1.0), instance_objects=np.array([2], np.int32))
    card.visible_to_camera = False

    def render_with(blockers):
        left = replace(grid_plane(-2, -1, 0, 1), instance_objects=np.array([0], np.int32))
        sun = replace(sun_light((0.0, 0.0, -1.0), SUN), blockers=blockers)
        sc = scenes.scene(
            ortho_down((0.0, 0.0), 5.0, 4.0), materials(diffuse()), [left, card], lights=[sun]
        )
        img, _ = render(sc, settings(16, 8))
        return img.rgba[..., 0].astype(np.float64)[:, :8]

    open_ = render_with(np.array([True, True, False]))
    blocked = render_with(np.array([False, False, True]))
    np.testing.assert_allclose(open_, LIT, rtol=1e-6)
    np.testing.assert_array_equal(blocked, 0.0)
