"""Motion blur: the scene at instants of the shutter, each camera sample seeing one.

A glowing bead that moves by ``d`` during the shutter is seen at the T instants'
positions, the centres of T equal parts of its path: the image is their average,
so light is neither gained nor lost, the centroid is the path's midpoint and the
spread along the motion grows by the variance of T evenly spaced points,
``d^2 (T^2 - 1) / (12 T^2)``.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scenes

from engine.tracer.errors import SceneError
from engine.tracer.renderer import Renderer
from engine.tracer.scene import DepthOfField
from engine.tracer.settings import PixelFilter, WorkerKind
from engine.tracer.shutter import instant_times, scenes_match, shutter_instants


def test_a_pixels_samples_spread_evenly_over_the_instants():
    pixels = np.repeat(np.arange(500, dtype=np.uint64), 64)
    samples = np.tile(np.arange(64, dtype=np.uint64), 500)
    instants = shutter_instants(pixels, samples, 8, seed=3).reshape(500, 64)
    for n in (8, 16, 64):  # each instant n/8 times, give or take what a Kronecker set allows
        counts = np.stack([np.bincount(row[:n], minlength=8) for row in instants])
        assert np.abs(counts - n / 8).max() <= 3
    # four samples of eight instants still reach both halves of the shutter
    assert ((instants[:, :4] < 4).any(axis=1) & (instants[:, :4] >= 4).any(axis=1)).all()
    # and neighbouring pixels start at different instants
    assert np.bincount(instants[:, 0], minlength=8).min() > 40


def test_the_instant_is_not_tied_to_the_pixel_filters_offset():
    """Samples of one instant must spread over the whole pixel: the filter's x offsets
    (R2's first coordinate) of each instant's samples cover every quarter of [0, 1)."""
    samples = np.arange(64, dtype=np.uint64)
    x = ((samples + 0.5) / 1.324717957244746) % 1.0
    for pixel in range(50):
        instants = shutter_instants(np.full(64, pixel, np.uint64), samples, 8, seed=0)
        for k in range(8):
            quarters = np.unique((x[instants == k] * 4).astype(int))
            assert quarters.size >= 3, (pixel, k)


def test_instants_are_the_centres_of_equal_parts_of_the_shutter():
    assert instant_times(10.0, 10.5, 4) == pytest.approx([10.0625, 10.1875, 10.3125, 10.4375])


WIDTH, HEIGHT = 64, 32
ORTHO_SCALE = 8.0  # 8 m across 64 px: 8 px per metre


def bead_scene(x: float, camera_x: float = 0.0):
    """A glowing bead at (x, 0, 0) seen from above by an orthographic camera."""
    camera = scenes.ortho_down((camera_x, 0.0), 5.0, ORTHO_SCALE)
    mats = scenes.materials(scenes.emissive((1.0, 1.0, 1.0)))
    return scenes.scene(camera, mats, sph=scenes.spheres([(x, 0.0, 0.0)], [0.15], [0]))


def sweep(start: float, distance: float, count: int, **kw) -> list:
    """The bead at the ``count`` instants of a shutter during which it moves ``distance``."""
    return [bead_scene(start + distance * (k + 0.5) / count, **kw) for k in range(count)]


def bead_settings(samples: int = 256):
    st = scenes.settings(WIDTH, HEIGHT, samples=samples, pixel_filter=PixelFilter.BOX)
    st.filter_width_px, st.adaptive_threshold = 1.0, 0.0
    return st


def moments_x(image):
    """Total intensity, centroid x and variance along x (pixels)."""
    w = image.rgba[..., 0].astype(np.float64)
    i = np.arange(w.shape[1]) + 0.5
    total = w.sum()
    cx = (w.sum(axis=0) * i).sum() / total
    return total, cx, (w.sum(axis=0) * (i - cx) ** 2).sum() / total


@pytest.mark.parametrize("count", [4, 16])
def test_a_moving_bead_smears_evenly_along_its_path(count):
    distance = 2.5  # metres: 20 px
    blurred = Renderer(sweep(-1.25, distance, count), bead_settings()).render_image()
    sharp = Renderer(bead_scene(0.0), bead_settings()).render_image()
    total, centre, spread = moments_x(blurred)
    sharp_total, sharp_centre, sharp_spread = moments_x(sharp)
    path_px = distance * WIDTH / ORTHO_SCALE
    assert total == pytest.approx(sharp_total, rel=0.02)
    assert centre == pytest.approx(sharp_centre, abs=0.1)
    want = path_px**2 * (count**2 - 1) / (12 * count**2) + sharp_spread
    assert spread == pytest.approx(want, rel=0.03)


def test_a_moving_camera_blurs_what_it_sees():
    blurred = Renderer(
        [bead_scene(0.0, camera_x=c) for c in (-0.75, -0.25, 0.25, 0.75)], bead_settings()
    ).render_image()
    sharp = Renderer(bead_scene(0.0), bead_settings()).render_image()
    # instants 0.5 m apart: the centres of four parts of a 2 m (16 px) path
    want = 16.0**2 * 15 / (12 * 16) + moments_x(sharp)[2]
    assert moments_x(blurred)[2] == pytest.approx(want, rel=0.03)


def test_motion_blur_casts_the_rays_of_a_still_frame_and_says_so():
    moving = Renderer(sweep(-1.0, 2.0, 8), bead_settings(8))
    still = Renderer(bead_scene(0.0), bead_settings(8))
    moving.render_image()
    still.render_image()
    assert moving.stats.rays == still.stats.rays
    assert "motion blur: on, 8 instants" in moving.plan.summary()
    assert "motion blur: off" in still.plan.summary()


@pytest.mark.parametrize(
    "tile, threads, workers",
    [(8, 1, WorkerKind.THREADS), (64, 2, WorkerKind.THREADS), (16, 2, WorkerKind.PROCESSES)],
)
def test_motion_blur_images_do_not_depend_on_tiles_threads_or_processes(tile, threads, workers):
    def render(tile, threads, workers):
        instants = []
        for k in range(4):
            sc = scenes.showcase_scene()  # its analytic spheres move, the rest stays
            sc.spheres = dataclasses.replace(
                sc.spheres, centers=sc.spheres.centers + [0.1 * k, 0, 0]
            )
            sc.camera = dataclasses.replace(
                sc.camera, depth_of_field=DepthOfField(radius=0.02, focus_distance=4.0)
            )
            instants.append(sc)
        st = scenes.settings(40, 30, samples=4, tile_size=tile, threads=threads)
        st.workers = workers
        renderer = Renderer(instants, st)
        return renderer.render_image(), renderer

    reference, _ = render(64, 1, WorkerKind.THREADS)
    image, renderer = render(tile, threads, workers)
    if workers == WorkerKind.PROCESSES:
        assert renderer.stats.workers == "2 processes"
    for name in ("rgba", "depth", "normal"):
        np.testing.assert_array_equal(getattr(image, name), getattr(reference, name))


def test_instants_that_differ_are_told_apart():
    still = bead_scene(0.0)
    assert scenes_match(still, bead_scene(0.0))
    assert not scenes_match(still, bead_scene(0.01))
    assert not scenes_match(still, bead_scene(0.0, camera_x=0.01))
    lit = dataclasses.replace(still, lights=[scenes.point_light((0, 0, 2), 10.0)])
    moved_light = dataclasses.replace(still, lights=[scenes.point_light((0, 0, 2.5), 10.0)])
    assert scenes_match(
        lit, dataclasses.replace(still, lights=[scenes.point_light((0, 0, 2), 10.0)])
    )
    assert not scenes_match(lit, moved_light)
    plane = scenes.grid_plane(-1, -1, 1, 1)
    with_plane = dataclasses.replace(still, meshes=[plane])
    assert scenes_match(with_plane, dataclasses.replace(still, meshes=[plane]))
    assert not scenes_match(
        with_plane,
        dataclasses.replace(still, meshes=[scenes.moved(plane, scenes.translation((0, 0, 0.1)))]),
    )


def test_a_shutter_without_instants_is_refused():
    with pytest.raises(SceneError, match="no instants"):
        Renderer([], bead_settings())


def test_instants_are_as_many_as_half_the_available_memory_holds():
    from engine.tracer.memory import BAKED_TRIANGLE_BYTES
    from engine.tracer.shutter import affordable_instants, scene_triangles

    assert scene_triangles(scenes.showcase_scene()) > 0
    per_instant = BAKED_TRIANGLE_BYTES * 10**6
    assert affordable_instants(8, 10**6, None) == 8  # unknown memory: no limit
    assert affordable_instants(8, 10**6, 2 * 3 * per_instant) == 3
    assert affordable_instants(8, 10**6, 2 * 3 * per_instant - 1) == 2
    assert affordable_instants(8, 10**6, 0) == 1  # the frame itself always renders
    assert affordable_instants(8, 0, 0) == 8  # spheres only: nothing to count


def test_a_shutter_curve_places_the_instants_at_its_quantiles():
    """Equal parts of the exposure: a shutter opening linearly (curve t) over [0, 1] has
    exposure t^2, so instant k of n sits at sqrt((k + 0.5) / n)."""
    ramp = np.linspace(0.0, 1.0, 1025)
    times = instant_times(0.0, 1.0, 4, ramp)
    np.testing.assert_allclose(times, np.sqrt((np.arange(4) + 0.5) / 4), atol=1e-4)
    assert instant_times(2.0, 4.0, 4, np.ones(5)) == pytest.approx([2.25, 2.75, 3.25, 3.75])
    # where the curve dips below zero (clipping off), Cycles weights by its magnitude
    assert instant_times(0.0, 1.0, 4, -ramp) == pytest.approx(times)
    # a shutter that never opens: every instant at its close, as Cycles
    assert instant_times(0.0, 1.0, 3, np.zeros(9)) == [1.0, 1.0, 1.0]


def test_a_stop_between_the_instants_bakes_ends_the_render():
    from engine.tracer.errors import RenderAborted

    asked = []

    def stop() -> bool:
        asked.append(True)
        return len(asked) >= 2

    with pytest.raises(RenderAborted):
        Renderer(sweep(0.0, 1.0, 4), bead_settings(4), should_stop=stop)
    assert len(asked) == 2  # asked before the second and third instants, not the first


def floor_and_bead(bead_x: float, camera_height: float = 5.0):
    """A lit floor (its own mesh, 8 x 8 quads) and a moving mesh bead seen from above, under
    two still cards: one in front of the bead's path, one seen only by shadow rays."""
    camera = scenes.ortho_down((0.0, 0.0), camera_height, ORTHO_SCALE)
    mats = scenes.materials(
        scenes.diffuse((0.6, 0.6, 0.6)),
        scenes.emissive((1.0, 0.5, 0.2)),
        scenes.diffuse((0.2, 0.3, 0.8)),
    )
    floor = scenes.grid_plane(-5, -5, 5, 5, cells=8, material=0, name="floor")
    bead = scenes.uv_sphere_mesh((bead_x, 0.0, 0.5), 0.4, 16, 8, material=1, name="bead")
    card = scenes.grid_plane(-0.3, -0.2, 0.3, 0.2, z=1.5, material=2, name="card")
    blocker = scenes.grid_plane(1.5, 1.0, 2.5, 2.0, z=2.0, material=2, name="blocker")
    blocker.visible_to_camera = False
    light = scenes.point_light((1.0, -1.0, 4.0), 400.0)
    return scenes.scene(camera, mats, meshes=[card, bead, floor, blocker], lights=[light])


def one_bvh_per_instant(monkeypatch, instants) -> np.ndarray:
    """The image when no instant shares an Embree scene with another."""
    import engine.tracer.renderer as renderer_module

    monkeypatch.setattr(renderer_module, "still_first", lambda scenes: (list(scenes), 0))
    alone = Renderer(instants, bead_settings(8))
    assert all(len(m.integrator.accel.by_kind["camera"].parts) == 1 for m in alone.moments)
    return alone.render_image().rgba


def test_what_stays_still_is_built_once_for_every_instant(monkeypatch):
    instants = [floor_and_bead(x) for x in (-1.0, -0.5, 0.0, 0.5)]
    shared = Renderer(instants, bead_settings(8))
    image = shared.render_image()
    for kind in ("camera", "shadow"):  # different still triangles: the blocker casts only
        parts = [m.integrator.accel.by_kind[kind].parts for m in shared.moments]
        assert all(len(p) == 2 for p in parts)  # the still scene and the bead's
        assert all(p[0] is parts[0][0] for p in parts)  # one still BVH for all four
        assert len({id(p[1]) for p in parts}) == 4
    camera_still = shared.moments[0].integrator.accel.by_kind["camera"].parts[0]
    assert camera_still is not shared.moments[0].integrator.accel.by_kind["shadow"].parts[0]
    # the card hides the bead's middle, the blocker shadows the floor: the same pixels as
    # when every instant builds everything
    np.testing.assert_array_equal(one_bvh_per_instant(monkeypatch, instants), image.rgba)


def test_a_camera_moving_along_its_axis_sees_its_own_depths(monkeypatch):
    """Instants of a camera 5 and 6 m above the floor share one geometry origin; each
    measures depth from where it is, and shadows and shading are those of one BVH per
    instant."""
    instants = [floor_and_bead(9.0, height) for height in (5.0, 6.0)]  # the bead out of view
    image = Renderer(instants, bead_settings(8)).render_image()
    ground = np.zeros(image.depth.shape, bool)
    ground[:, :20] = True  # x < -1.5 m: only the floor, well away from the card
    seen_at_6 = (image.depth[ground].astype(np.float64) - 5.0) * 8  # samples from 6 m
    np.testing.assert_allclose(seen_at_6, np.round(seen_at_6), atol=1e-4)
    assert seen_at_6.min() >= 0 and seen_at_6.max() <= 8
    assert image.depth[ground].mean() == pytest.approx(5.5, abs=0.02)
    np.testing.assert_array_equal(one_bvh_per_instant(monkeypatch, instants), image.rgba)
