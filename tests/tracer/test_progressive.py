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
from engine.tracer.renderer import Renderer, SharedBVH
from engine.tracer.scene import Camera, Projection, SensorFit
from engine.tracer.settings import PixelFilter


def _settings(samples: int):
    return settings(
        40, 30, samples=samples, shadow_samples=4, pixel_filter=PixelFilter.BLACKMAN_HARRIS
    )


def _finished(progressive, scene, st, shared=None) -> np.ndarray:
    progressive.request(scene, st, shared)
    assert progressive.wait(timeout=120)
    snapshot = progressive.snapshot()
    assert snapshot.error is None and snapshot.done and not progressive.refining
    assert snapshot.samples == snapshot.total == st.samples
    return snapshot.rgba


@pytest.fixture
def progressive():
    render = ProgressiveRender()
    yield render
    render.close(wait=True)


@pytest.mark.parametrize("samples", [1, 6, 13])
def test_progressive_image_converges_to_the_final_render_at_its_samples(progressive, samples):
    st = _settings(samples)
    st.adaptive_threshold = 0.0
    final, renderer = render(scenes.showcase_scene(), st)
    assert renderer.plan.reflection and renderer.plan.refraction
    image = _finished(progressive, scenes.showcase_scene(), replace(st, threads=2, tile_size=16))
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


def test_a_new_request_stops_the_running_one_and_keeps_its_image_until_its_own(progressive):
    scene = scenes.showcase_scene()
    first = _finished(progressive, scene, settings(24, 16, samples=2))
    shown = progressive.snapshot().version
    slow = settings(64, 48, samples=4096, shadow_samples=16)
    progressive.request(scene, slow, None)
    snapshot = progressive.snapshot()
    assert snapshot.version >= shown and snapshot.rgba is not None  # never blank
    assert snapshot.total == 4096 and progressive.refining
    if snapshot.version == shown:  # the new request has no image yet: the old one stays
        assert snapshot.rgba is first and snapshot.samples == 0
    wider = settings(30, 16, samples=1)
    image = _finished(progressive, scene, wider)  # the slow one stopped: no 4096 samples
    assert image.shape == (16, 30, 4)


def test_stop_ends_the_render_before_its_last_sample(progressive):
    progressive.request(scenes.showcase_scene(), settings(64, 48, samples=4096), None)
    progressive.stop()
    assert progressive.wait(timeout=60)
    snapshot = progressive.snapshot()
    assert snapshot.samples < 4096 and snapshot.error is None and not progressive.refining


def test_views_sharing_embree_scenes_render_as_renders_of_their_own(progressive):
    scene = scenes.showcase_scene()
    st = settings(24, 16, samples=2)
    matrix = np.asarray(scene.camera.matrix, np.float64)
    shared = SharedBVH(matrix[:3, 3].copy())
    _finished(progressive, scene, st, shared)
    assert shared.scenes  # the first view built them
    built = dict(shared.scenes)
    moved = replace(
        scene, camera=replace(scene.camera, matrix=scenes.translation((0.3, -0.2, 0.5)) @ matrix)
    )
    image = _finished(progressive, moved, st, shared)
    assert all(shared.scenes[key] is bvh for key, bvh in built.items())  # reused, not rebuilt
    alone, _ = render(moved, st)
    assert np.allclose(image, alone.rgba, atol=1e-5)


def test_a_scene_that_cannot_render_reports_one_line_and_is_done(progressive):
    scene = scenes.showcase_scene()
    broken = replace(scene, camera=replace(scene.camera, clip_start=5.0, clip_end=1.0))
    progressive.request(broken, settings(8, 8), None)
    assert progressive.wait(timeout=60)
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
