"""Bit-identical images whatever the tile size or the number of worker threads (issue §9, §11)."""

from __future__ import annotations

import functools

import numpy as np
import pytest
import scenes
from scenes import render, settings

from engine.tracer import shading
from engine.tracer.renderer import Renderer
from engine.tracer.settings import PixelFilter
from engine.tracer.stats import Stats


def _settings(shadow_samples: int = 4):
    """Anti-aliased (Blackman-Harris, 4 spp) 40x30 render settings with soft lights."""
    return settings(
        40, 30, samples=4, shadow_samples=shadow_samples, pixel_filter=PixelFilter.BLACKMAN_HARRIS
    )


@functools.cache
def _reference(shadow_samples: int):
    """The showcase scene on one thread in one big tile."""
    st = _settings(shadow_samples)
    st.tile_size, st.threads = 64, 1
    img, r = render(scenes.showcase_scene(), st)
    assert r.plan.soft_shadow_lights == 3 and r.plan.reflection and r.plan.refraction
    return img


@pytest.fixture(scope="module")
def reference():
    return _reference(4)


@pytest.mark.parametrize("shadow_samples", [4, 16])
@pytest.mark.parametrize("tile_size", [7, 16, 64])
@pytest.mark.parametrize("threads", [1, 2])
def test_image_is_bit_identical_across_tile_sizes_and_thread_counts(
    shadow_samples, tile_size, threads
):
    st = _settings(shadow_samples)
    st.tile_size, st.threads = tile_size, threads
    img, _ = render(scenes.showcase_scene(), st)
    reference = _reference(shadow_samples)
    assert np.array_equal(img.rgba, reference.rgba)
    assert np.array_equal(img.depth, reference.depth)
    assert np.array_equal(img.normal, reference.normal)


def _sample_radiance(samples_per_run: int) -> np.ndarray:
    """Float64 radiance of every camera sample of the showcase scene (before the film)."""
    st = _settings(16)
    st.threads = 1
    renderer = Renderer(scenes.showcase_scene(), st)
    px, py = np.meshgrid(np.arange(st.width), np.arange(st.height))
    original = shading.SAMPLES_PER_RUN
    shading.SAMPLES_PER_RUN = samples_per_run
    try:
        return renderer._trace_samples(px.ravel(), py.ravel(), 0, 4, 4, Stats()).radiance
    finally:
        shading.SAMPLES_PER_RUN = original


@pytest.mark.parametrize("samples_per_run", [16, 64, 1000])
def test_shading_in_shorter_runs_gives_the_same_float64_radiance(samples_per_run):
    """Runs of 1 to 62 points of 16 shadow samples each, single points included: a point's
    sums over its samples must not depend on how many points share its run."""
    assert np.array_equal(_sample_radiance(samples_per_run), _sample_radiance(1 << 16))


def test_render_border_pixels_equal_the_same_pixels_of_the_full_render(reference):
    region = (5, 3, 29, 22)  # x0, y0, x1, y1, end-exclusive; y counts from the bottom row
    st = _settings()
    st.tile_size, st.threads, st.region = 16, 2, region
    img, r = render(scenes.showcase_scene(), st)
    x0, y0, x1, y1 = region
    assert img.rgba.shape == (y1 - y0, x1 - x0, 4)
    assert np.array_equal(img.rgba, reference.rgba[y0:y1, x0:x1])
    assert np.array_equal(img.depth, reference.depth[y0:y1, x0:x1])
    assert r.stats.rays["camera"] == (x1 - x0) * (y1 - y0) * 4  # only those pixels were traced


def test_another_seed_changes_the_sample_pattern(reference):
    st = _settings()
    st.seed = 1
    img, _ = render(scenes.showcase_scene(), st)
    assert not np.array_equal(img.rgba, reference.rgba)


def _featured_scene():
    """The showcase scene with this tracer's per-hit features on: tinted glass (RGB shadows),
    a cut-out checker on the box, a bump on the floor, a coloured node chain on the mirror
    ball's texture, and a light linked to everything but the box."""
    from dataclasses import replace as changed

    from engine.tracer.color_nodes import ColorNode
    from engine.tracer.textures import CheckerTexture, ColorOp, TextureCoordinates

    sc = scenes.showcase_scene()
    m = sc.materials
    m.transmission[3] = (0.8, 0.5, 0.3)
    m.alpha_texture[1], m.ior[1], m.fresnel[1] = 0, 1.0, 0  # a CONSTANT cut-out
    m.bump_texture[0], m.bump_distance[0] = 1, 0.05
    checker = CheckerTexture((1, 1, 1), (0, 0, 0), 3.0, TextureCoordinates.OBJECT)
    waves = ColorOp(ColorNode.GAMMA, (CheckerTexture((0.2,) * 3, (0.9,) * 3, 5.0), 2.0))
    sc.textures = [checker, waves]
    sc.meshes = [
        changed(mesh, instance_objects=np.array([i], np.int32)) for i, mesh in enumerate(sc.meshes)
    ]
    sc.spheres.objects = np.array([3, 4], np.int32)
    sc.lights[1] = changed(sc.lights[1], receivers=np.array([True, False, True, True, True]))
    return sc


@pytest.mark.parametrize("tile_size, threads", [(7, 2), (16, 1)])
def test_per_hit_features_stay_bit_identical_across_tiles_and_threads(tile_size, threads):
    st = _settings(4)
    st.tile_size, st.threads = 64, 1
    reference, renderer = render(_featured_scene(), st)
    plan = renderer.plan
    assert plan.coloured_shadows and plan.alpha_masks and plan.normal_maps and plan.light_linking
    st.tile_size, st.threads = tile_size, threads
    img, _ = render(_featured_scene(), st)
    assert np.array_equal(img.rgba, reference.rgba)
    assert np.array_equal(img.depth, reference.depth)
    assert np.array_equal(img.normal, reference.normal)
