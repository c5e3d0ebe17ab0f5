"""Cancelling a render: nothing new starts, running tiles stop at their next bounce."""

from __future__ import annotations

import numpy as np
import pytest
import scenes
from scenes import settings

from engine.tracer.errors import RenderAborted
from engine.tracer.renderer import Renderer


def showcase_renderer(threads: int = 1) -> Renderer:
    st = settings(40, 30, samples=2, shadow_samples=4)
    st.tile_size, st.threads = 8, threads
    return Renderer(scenes.showcase_scene(), st)


def test_a_render_cancelled_before_it_starts_traces_nothing():
    renderer = showcase_renderer()
    assert list(renderer.render_tiles(should_stop=lambda: True)) == []
    assert renderer.stats.total_rays == 0


@pytest.mark.parametrize("threads", [1, 2])
def test_cancelling_keeps_finished_tiles_and_they_equal_a_full_render(threads):
    full = {(t.x0, t.y0): t.rgba for t in showcase_renderer(threads).render_tiles()}
    renderer = showcase_renderer(threads)
    written = {"tiles": 0}
    finished = []
    for tile in renderer.render_tiles(should_stop=lambda: written["tiles"] >= 2):
        written["tiles"] += 1  # what Blender's Esc would see: tiles already written
        finished.append(tile)
    assert 2 <= len(finished) <= 2 + threads < len(full)
    for tile in finished:
        np.testing.assert_array_equal(tile.rgba, full[(tile.x0, tile.y0)])


def test_a_running_tile_stops_at_its_next_bounce_once_aborted():
    renderer = showcase_renderer()
    renderer.integrator.abort.set()  # what a cancel sets while tiles are running
    with pytest.raises(RenderAborted):
        renderer.render_tile((0, 0, 8, 8))


def test_leaving_the_tile_loop_early_stops_the_tiles_still_running():
    renderer = showcase_renderer(threads=2)
    tiles = renderer.render_tiles()
    next(tiles)
    tiles.close()
    assert renderer.integrator.abort.is_set()
    assert renderer.stats.rays["camera"] < 40 * 30 * 2


def test_a_light_with_zero_power_casts_no_shadow_rays():
    sc = scenes.showcase_scene(soft=False)
    for light in sc.lights:
        light.power_w = 0.0
    renderer = Renderer(sc, settings(16, 12))
    renderer.render_image()
    assert renderer.stats.rays["shadow"] == 0
    assert "shadow rays: off" in renderer.plan.summary()
