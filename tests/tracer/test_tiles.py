"""Tile sizes: automatic tiles hold about SAMPLES_PER_TILE samples; tiles cover the region once."""

from __future__ import annotations

import numpy as np
import pytest
import scenes

from engine.tracer.renderer import Renderer
from engine.tracer.settings import AUTO_TILE_RANGE_PX, SAMPLES_PER_TILE, RenderSettings


@pytest.mark.parametrize(
    ("samples", "edge"), [(1, 128), (4, 128), (8, 90), (16, 64), (64, 32), (1024, 16)]
)
def test_automatic_tiles_hold_about_the_target_samples_within_the_edge_range(samples, edge):
    settings = RenderSettings(samples=samples, tile_size=0)
    assert settings.tile_edge() == edge
    low, high = AUTO_TILE_RANGE_PX
    if low < edge < high:  # not clamped: within one pixel row of the target
        assert edge**2 * samples <= SAMPLES_PER_TILE < (edge + 1) ** 2 * samples


def test_an_explicit_tile_size_is_used_as_given():
    assert RenderSettings(samples=4, tile_size=7).tile_edge() == 7


@pytest.mark.parametrize("tile_size", [0, 7, 64])
def test_tiles_cover_the_render_region_exactly_once(tile_size):
    settings = scenes.settings(300, 170, samples=16)
    settings.tile_size, settings.region = tile_size, (3, 5, 290, 161)
    renderer = Renderer(scenes.showcase_scene(), settings)
    covered = np.zeros((settings.height, settings.width), np.int32)
    for x0, y0, x1, y1 in renderer.tiles():
        covered[y0:y1, x0:x1] += 1
    expected = np.zeros_like(covered)
    expected[5:161, 3:290] = 1
    np.testing.assert_array_equal(covered, expected)
