"""The viewport's progressive render and its camera from OpenGL view matrices."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import scenes
from scenes import render, settings

from engine.tracer.camera import camera_from_projection, camera_rays, view_plane
from engine.tracer.progressive import (
    ProgressiveRender,
    blocks_to_image,
    coarse_pixels,
    pass_sizes,
)
from engine.tracer.renderer import Renderer
from engine.tracer.scene import Camera, Projection, SensorFit
from engine.tracer.settings import PixelFilter


def _settings(samples: int):
    return settings(
        40, 30, samples=samples, shadow_samples=4, pixel_filter=PixelFilter.BLACKMAN_HARRIS
    )


def _finished(scene, st) -> np.ndarray:
    progressive = ProgressiveRender(scene, st).start()
    assert progressive.join(timeout=120)
    snapshot = progressive.snapshot()
    assert snapshot.error is None and snapshot.done and not progressive.refining
    assert snapshot.samples == snapshot.total == st.samples
    return snapshot.rgba


@pytest.mark.parametrize("samples", [1, 6, 13])
def test_progressive_image_converges_to_the_final_render_at_its_samples(samples):
    st = _settings(samples)
    st.adaptive_threshold = 0.0
    final, renderer = render(scenes.showcase_scene(), st)
    assert renderer.plan.reflection and renderer.plan.refraction
    image = _finished(scenes.showcase_scene(), replace(st, threads=2, tile_size=16))
    assert image.shape == final.rgba.shape
    assert np.allclose(image, final.rgba, rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize("total", [1, 2, 3, 16, 100])
def test_passes_take_every_sample_once_in_order(total):
    ranges = pass_sizes(total, maximum=8)
    assert ranges[0] == (0, 1)
    assert [end for _, end in ranges[:-1]] == [begin for begin, _ in ranges[1:]]
    assert ranges[-1][1] == total
    assert all(1 <= end - begin <= 8 for begin, end in ranges)


def test_coarse_blocks_show_the_first_sample_of_their_centre_pixel():
    st = settings(37, 21, samples=1)
    renderer = Renderer(scenes.showcase_scene(), st)
    final = renderer.render_image().rgba
    for block in (16, 8, 4, 2):
        px, py = coarse_pixels(st.width, st.height, block)
        image = blocks_to_image(renderer.trace_pixels(px, py), st.width, st.height, block)
        assert image.shape == (st.height, st.width, 4)
        assert np.array_equal(image[py, px], final[py, px])
        # every pixel shows its own block's centre
        ys, xs = np.mgrid[0 : st.height, 0 : st.width]
        cx = np.minimum(xs // block * block + block // 2, st.width - 1)
        cy = np.minimum(ys // block * block + block // 2, st.height - 1)
        assert np.array_equal(image, final[cy, cx])


def test_stopping_ends_the_render_before_its_last_sample():
    st = settings(64, 48, samples=4096, shadow_samples=16)
    progressive = ProgressiveRender(scenes.showcase_scene(), st).start()
    progressive.stop()
    assert progressive.join(timeout=0)
    snapshot = progressive.snapshot()
    assert snapshot.samples < 4096 and snapshot.error is None
    assert not progressive.refining


def test_a_scene_that_cannot_render_reports_one_line_and_is_done():
    scene = scenes.showcase_scene()
    broken = replace(scene, camera=replace(scene.camera, clip_start=5.0, clip_end=1.0))
    progressive = ProgressiveRender(broken, settings(8, 8)).start()
    assert progressive.join(timeout=60)
    snapshot = progressive.snapshot()
    assert snapshot.done and "clip end" in snapshot.error and "\n" not in snapshot.error


def _gl_projection(camera: Camera, st) -> np.ndarray:
    """OpenGL's frustum (glFrustum) or box (glOrtho) of a camera's view plane."""
    plane = view_plane(camera, st)
    l, r, b, t = plane.left, plane.right, plane.bottom, plane.top
    n, f = camera.clip_start, camera.clip_end
    if camera.projection == Projection.PERSPECTIVE:
        return np.array(
            [
                [2 * n / (r - l), 0, (r + l) / (r - l), 0],
                [0, 2 * n / (t - b), (t + b) / (t - b), 0],
                [0, 0, -(f + n) / (f - n), -2 * f * n / (f - n)],
                [0, 0, -1, 0],
            ]
        )
    return np.array(
        [
            [2 / (r - l), 0, 0, -(r + l) / (r - l)],
            [0, 2 / (t - b), 0, -(t + b) / (t - b)],
            [0, 0, -2 / (f - n), -(f + n) / (f - n)],
            [0, 0, 0, 1],
        ]
    )


CAMERAS = {
    "perspective, auto fit, wide image": {"lens_mm": 35.0, "shift_x": 0.1, "shift_y": -0.2},
    "perspective, vertical fit": {
        "lens_mm": 80.0,
        "sensor_fit": SensorFit.VERTICAL,
        "sensor_height_mm": 30.0,
        "shift_y": 0.3,
    },
    "perspective, horizontal fit, 50 mm sensor": {
        "sensor_fit": SensorFit.HORIZONTAL,
        "sensor_width_mm": 50.0,
        "shift_x": -0.25,
    },
    "orthographic, clipped behind the view": {
        "projection": Projection.ORTHOGRAPHIC,
        "ortho_scale": 7.5,
        "shift_x": 0.2,
        "shift_y": 0.1,
        "clip_start": -50.0,
        "clip_end": 50.0,
    },
}


@pytest.mark.parametrize("size", [(64, 36), (30, 50)])
@pytest.mark.parametrize("name", CAMERAS)
def test_view_matrices_give_back_the_rays_of_the_camera_they_frame(name, size):
    matrix = scenes.look_at((3.0, -4.0, 2.5), (0.0, 0.5, 0.0))
    camera = Camera(matrix=matrix, **{"clip_start": 0.5, "clip_end": 80.0, **CAMERAS[name]})
    st = settings(*size)
    rebuilt = camera_from_projection(matrix, _gl_projection(camera, st))
    assert rebuilt.projection == camera.projection
    assert rebuilt.clip_start == pytest.approx(camera.clip_start, rel=1e-9)
    assert rebuilt.clip_end == pytest.approx(camera.clip_end, rel=1e-9)
    rng = np.random.default_rng(3)
    x, y = rng.uniform(0, size[0], 200), rng.uniform(0, size[1], 200)
    for expected, got in zip(camera_rays(camera, st, x, y), camera_rays(rebuilt, st, x, y)):
        assert np.allclose(got, expected, rtol=1e-6, atol=1e-6)
