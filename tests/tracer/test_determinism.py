"""Bit-identical images whatever the tile size or the number of worker threads (issue §9, §11)."""

from __future__ import annotations

import numpy as np
import pytest
import scenes
from scenes import render, settings

from engine.tracer.settings import PixelFilter


@pytest.fixture(scope="module")
def reference():
    """Anti-aliased (Blackman-Harris, 4 spp) render with soft lights, one thread, one big tile."""
    st = settings(40, 30, samples=4, shadow_samples=4, pixel_filter=PixelFilter.BLACKMAN_HARRIS)
    st.tile_size, st.threads = 64, 1
    img, r = render(scenes.showcase_scene(), st)
    assert r.plan.soft_shadow_lights == 3 and r.plan.reflection and r.plan.refraction
    return img


@pytest.mark.parametrize("tile_size", [7, 16, 64])
@pytest.mark.parametrize("threads", [1, 2])
def test_image_is_bit_identical_across_tile_sizes_and_thread_counts(reference, tile_size, threads):
    st = settings(40, 30, samples=4, shadow_samples=4, pixel_filter=PixelFilter.BLACKMAN_HARRIS)
    st.tile_size, st.threads = tile_size, threads
    img, _ = render(scenes.showcase_scene(), st)
    assert np.array_equal(img.rgba, reference.rgba)
    assert np.array_equal(img.depth, reference.depth)
    assert np.array_equal(img.normal, reference.normal)


def test_render_border_pixels_equal_the_same_pixels_of_the_full_render(reference):
    region = (5, 3, 29, 22)  # x0, y0, x1, y1, end-exclusive; y counts from the bottom row
    st = settings(40, 30, samples=4, shadow_samples=4, pixel_filter=PixelFilter.BLACKMAN_HARRIS)
    st.tile_size, st.threads, st.region = 16, 2, region
    img, r = render(scenes.showcase_scene(), st)
    x0, y0, x1, y1 = region
    assert img.rgba.shape == (y1 - y0, x1 - x0, 4)
    assert np.array_equal(img.rgba, reference.rgba[y0:y1, x0:x1])
    assert np.array_equal(img.depth, reference.depth[y0:y1, x0:x1])
    assert r.stats.rays["camera"] == (x1 - x0) * (y1 - y0) * 4  # only those pixels were traced


def test_another_seed_changes_the_sample_pattern(reference):
    st = settings(40, 30, samples=4, shadow_samples=4, pixel_filter=PixelFilter.BLACKMAN_HARRIS)
    st.seed = 1
    img, _ = render(scenes.showcase_scene(), st)
    assert not np.array_equal(img.rgba, reference.rgba)
