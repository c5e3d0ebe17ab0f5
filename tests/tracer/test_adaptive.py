"""Adaptive anti-aliasing: only pixels whose first samples disagree take the rest."""

from __future__ import annotations

import numpy as np
import pytest
import scenes
from scenes import box_mesh, diffuse, grid_plane, materials, ortho_down, render, settings, sun_light

from engine.tracer.plan import ADAPTIVE_FIRST_SAMPLES as ADAPTIVE_FIRST
from engine.tracer.scene import World

SPP = 16


def box_on_floor():
    """A uniformly lit floor seen from above with one box: flat almost everywhere."""
    return scenes.scene(
        ortho_down((0.0, 0.0), 10.0, 4.0),
        materials(diffuse((0.5, 0.5, 0.5)), diffuse((0.8, 0.2, 0.1))),
        [grid_plane(-3, -3, 3, 3, material=0), box_mesh((-0.5, -0.5, 0.0), (0.5, 0.5, 1.0), 1)],
        lights=[sun_light((0.0, 0.0, -1.0), 3.0)],
    )


def adaptive(threshold: float, **kw):
    st = settings(40, 40, samples=SPP, **kw)
    st.adaptive_threshold = threshold
    return render(box_on_floor(), st)


def test_flat_pixels_stop_after_their_first_samples_and_edges_take_all():
    (img, r), (full, _) = adaptive(0.01), adaptive(0.0)
    pixels = 40 * 40
    refined = (r.stats.rays["camera"] - ADAPTIVE_FIRST * pixels) // (SPP - ADAPTIVE_FIRST)
    assert 0 < refined < 0.2 * pixels  # the box's outline, not the floor
    assert r.stats.rays["camera"] == ADAPTIVE_FIRST * pixels + (SPP - ADAPTIVE_FIRST) * refined
    # Within one sample's worth of the outline's contrast (floor 0.5 and box blue 0.1 under
    # a sun of 3 W/m^2): a pixel whose first samples all missed the outline's sliver.
    contrast = (0.5 - 0.1) * 3.0 / np.pi
    np.testing.assert_allclose(img.rgba, full.rgba, atol=contrast / SPP + 1e-6)


def test_a_zero_threshold_takes_every_sample_everywhere():
    _, r = adaptive(0.0)
    assert r.stats.rays["camera"] == 40 * 40 * SPP


@pytest.mark.parametrize("tile_size", [7, 64])
def test_adaptive_images_do_not_depend_on_the_tiling(tile_size):
    reference, _ = adaptive(0.01, tile_size=16)
    img, _ = adaptive(0.01, tile_size=tile_size)
    np.testing.assert_array_equal(img.rgba, reference.rgba)


def test_edges_of_a_black_object_on_transparent_film_are_refined():
    """Colour cannot tell a black object from a transparent background: coverage does."""
    world = World(background=(0, 0, 0), ambient=(0, 0, 0), camera_sees_background=False)
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 10.0, 4.0),
        materials(diffuse((0.0, 0.0, 0.0))),
        [box_mesh((-0.53, -0.47, 0.0), (0.51, 0.49, 1.0), 0)],
        world=world,
    )
    results = []
    for threshold in (0.01, 0.0):
        st = settings(40, 40, samples=SPP)
        st.adaptive_threshold = threshold
        results.append(render(sc, st)[0].rgba[..., 3])
    np.testing.assert_array_equal(results[0], results[1])
