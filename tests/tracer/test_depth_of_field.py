"""Depth of field: a thin lens as Cycles models it, against its closed forms.

Every ray of a pixel leaves a point of the aperture and passes through the point
where the pinhole ray meets the plane of focus. A point at depth z then shows,
from aperture point a, displaced from its pinhole image by ``a (1/F - 1/z)`` (in
view-plane units at distance 1): a uniform aperture of radius R blurs it into a
uniform disk of radius ``R |1/F - 1/z|``, whose intensity has second moment
``rho^2 / 2`` about its centre, and the blur moves no light in or out.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scenes

from engine.tracer.camera import aperture_points, camera_rays
from engine.tracer.errors import SceneError
from engine.tracer.renderer import Renderer
from engine.tracer.scene import DepthOfField, Projection
from engine.tracer.settings import PixelFilter

rng = np.random.default_rng(7)


def uniform(n):
    return rng.random(n), rng.random(n)


def camera_space(camera_matrix, p):
    """Camera-relative world points (n, 3) in the camera's own axes."""
    rot = camera_matrix[:3, :3] / np.linalg.norm(camera_matrix[:3, :3], axis=0)
    return p @ rot


@pytest.mark.parametrize("projection", [Projection.PERSPECTIVE, Projection.ORTHOGRAPHIC])
def test_lens_rays_of_an_image_point_meet_its_pinhole_ray_on_the_plane_of_focus(projection):
    m = scenes.look_at((1.0, -2.0, 0.5), (0.0, 3.0, 1.0))
    focus = 3.7
    dof = DepthOfField(radius=0.08, focus_distance=focus, blades=6, rotation=0.3, ratio=1.5)
    camera = dataclasses.replace(
        scenes.perspective_camera(m, clip_start=0.2)
        if projection == Projection.PERSPECTIVE
        else scenes.ortho_camera(m, 4.0, clip_start=0.2),
        depth_of_field=dof,
    )
    st = scenes.settings(40, 30)
    n = 2000
    x, y = np.full(n, 13.25), np.full(n, 21.5)  # one image position, many aperture points
    pin_o, pin_d, _ = camera_rays(dataclasses.replace(camera, depth_of_field=None), st, x, y)
    o, d, far = camera_rays(camera, st, x, y, uniform(n))
    o_cam, d_cam = camera_space(m, o), camera_space(m, d)
    pin_o, pin_d = camera_space(m, pin_o), camera_space(m, pin_d)
    # Where each ray reaches camera z = -focus: the pinhole ray's point there.
    at_focus = o_cam + d_cam * ((-focus - o_cam[:, 2]) / d_cam[:, 2])[:, None]
    want = pin_o + pin_d * ((-focus - pin_o[:, 2]) / pin_d[:, 2])[:, None]
    np.testing.assert_allclose(at_focus, want, atol=1e-6)
    # Followed back to the lens plane (z = 0), the rays leave the aperture polygon; for an
    # orthographic camera the aperture sits beside the pinhole ray.
    at_lens = o_cam - d_cam * (o_cam[:, 2] / d_cam[:, 2])[:, None]
    if projection == Projection.ORTHOGRAPHIC:
        at_lens[:, :2] -= pin_o[:, :2]
    lens = at_lens[:, :2] * [dof.ratio, 1.0] / dof.radius
    assert np.abs(at_lens[:, 2]).max() < 1e-6
    assert _inside_polygon(lens, dof.blades, dof.rotation, slack=1e-5).all()
    assert np.hypot(*lens.T).max() > 0.95  # the corners are reached
    assert (d_cam[:, 2] < 0).all() and (far > 0).all()
    if projection == Projection.PERSPECTIVE:
        # The origin is as far along the lens ray as the pinhole ray's is along its own.
        np.testing.assert_allclose(
            np.linalg.norm(o_cam - at_lens, axis=1), np.linalg.norm(pin_o, axis=1), rtol=1e-6
        )
    else:  # on the near clip plane, as the pinhole ray's
        np.testing.assert_allclose(o_cam[:, 2], -0.2, rtol=1e-6)


def _inside_polygon(p, corners, rotation, slack):
    """Whether points (n, 2) lie in the regular polygon inscribed in the unit circle with
    corners at rotation + pi/corners + 2 pi k/corners."""
    inside = np.ones(len(p), bool)
    half = np.pi / corners
    for k in range(corners):
        mid = rotation + 2 * half * k  # the edge's outward normal
        inside &= p @ [np.cos(mid), np.sin(mid)] <= np.cos(half) + slack
    return inside


def test_a_round_aperture_is_filled_uniformly():
    dof = DepthOfField(radius=0.5, focus_distance=1.0)
    x, y = aperture_points(dof, *uniform(200_000))
    r = np.hypot(x, y) / dof.radius
    assert r.max() <= 1.0 + 1e-12
    # uniform over the disk: P(r < s) = s^2, and no direction preferred
    for s in (0.25, 0.5, 0.9):
        assert abs((r < s).mean() - s * s) < 0.005
    angle = np.arctan2(y, x)
    counts = np.histogram(angle, bins=8, range=(-np.pi, np.pi))[0] / len(angle)
    np.testing.assert_allclose(counts, 1 / 8, atol=0.005)


@pytest.mark.parametrize("blades", [3, 5, 8])
def test_a_bladed_aperture_is_filled_uniformly_to_its_corners(blades):
    dof = DepthOfField(radius=1.0, focus_distance=1.0, blades=blades, rotation=0.4)
    x, y = aperture_points(dof, *uniform(200_000))
    p = np.stack([x, y], 1)
    assert _inside_polygon(p, blades, 0.4, slack=1e-12).all()
    # uniform: the inner polygon scaled by 1/2 holds a quarter of the points
    assert abs(_inside_polygon(2 * p, blades, 0.4, slack=0).mean() - 0.25) < 0.005
    corner = 0.4 + np.pi / blades
    assert (p @ [np.cos(corner), np.sin(corner)]).max() > 0.99


def test_the_anamorphic_ratio_narrows_the_aperture_in_x():
    x, y = aperture_points(
        DepthOfField(radius=1.0, focus_distance=1.0, ratio=2.0), *uniform(50_000)
    )
    assert 0.49 < np.abs(x).max() <= 0.5 and 0.99 < np.abs(y).max() <= 1.0


# --- images ------------------------------------------------------------------------------------

WIDTH = HEIGHT = 48
LENS_MM, SENSOR_MM = 50.0, 36.0
PIXELS_PER_UNIT = LENS_MM / SENSOR_MM * WIDTH  # view-plane units at distance 1 -> pixels


def point_scene(depth, dof):
    """A tiny emissive sphere straight ahead at ``depth`` (camera at the origin looking -Z)."""
    camera = dataclasses.replace(
        scenes.perspective_camera(np.eye(4), LENS_MM, SENSOR_MM), depth_of_field=dof
    )
    mats = scenes.materials(scenes.emissive((1.0, 1.0, 1.0)))
    sph = scenes.spheres([(0.0, 0.0, -depth)], [0.02 * depth], [0])  # 1.3 px radius
    return scenes.scene(camera, mats, sph=sph)


def intensity_moments(image):
    """Total, centroid (x, y) and mean squared distance from it, in pixels."""
    w = image.rgba[..., 0]
    j, i = np.mgrid[0 : w.shape[0], 0 : w.shape[1]] + 0.5
    total = w.sum()
    cx, cy = (w * i).sum() / total, (w * j).sum() / total
    spread = (w * ((i - cx) ** 2 + (j - cy) ** 2)).sum() / total
    return total, (cx, cy), spread


def render_point(depth, dof, samples=256):
    st = scenes.settings(WIDTH, HEIGHT, samples=samples, pixel_filter=PixelFilter.BOX)
    st.filter_width_px = 1.0
    st.adaptive_threshold = 0.0
    return Renderer(point_scene(depth, dof), st).render_image()


@pytest.mark.parametrize("depth", [1.25, 4.0])
def test_an_out_of_focus_point_spreads_into_a_disk_of_the_thin_lens_radius(depth):
    focus, radius = 2.0, 0.2
    blurred = render_point(depth, DepthOfField(radius=radius, focus_distance=focus))
    sharp = render_point(depth, None)
    rho = radius * abs(1.0 / focus - 1.0 / depth) * PIXELS_PER_UNIT
    assert rho > 3.0  # a blur of several pixels, far above the sphere's own size
    total, centre, spread = intensity_moments(blurred)
    sharp_total, sharp_centre, sharp_spread = intensity_moments(sharp)
    # A uniform disk of radius rho, plus the box filter's (1/12 per axis) and the sharp
    # image's own spread.
    assert spread == pytest.approx(rho * rho / 2 + sharp_spread, rel=0.04)
    np.testing.assert_allclose(centre, sharp_centre, atol=0.05)
    assert total == pytest.approx(sharp_total, rel=0.03)  # no light gained or lost


def test_a_point_on_the_plane_of_focus_stays_sharp():
    dof = DepthOfField(radius=0.1, focus_distance=3.0)
    blurred = intensity_moments(render_point(3.0, dof))
    sharp = intensity_moments(render_point(3.0, None))
    assert blurred[2] == pytest.approx(sharp[2], rel=0.05, abs=0.01)
    np.testing.assert_allclose(blurred[1], sharp[1], atol=0.02)


def test_a_closed_aperture_renders_the_pinhole_image_and_draws_no_lens_samples():
    closed = Renderer(point_scene(4.0, DepthOfField(radius=0.0, focus_distance=2.0)), _few())
    pinhole = Renderer(point_scene(4.0, None), _few())
    assert not closed.plan.depth_of_field
    assert "depth of field: off" in closed.plan.summary()
    np.testing.assert_array_equal(closed.render_image().rgba, pinhole.render_image().rgba)
    opened = Renderer(point_scene(4.0, DepthOfField(radius=0.1, focus_distance=2.0)), _few())
    assert opened.plan.depth_of_field and "depth of field: on" in opened.plan.summary()
    opened.render_image()
    # Depth of field adds no rays, only where camera rays start.
    assert opened.stats.rays == closed.stats.rays


def _few():
    return scenes.settings(WIDTH, HEIGHT, samples=4)


def test_depth_of_field_images_do_not_depend_on_tiles_or_threads():
    sc = scenes.showcase_scene()
    sc.camera = dataclasses.replace(
        sc.camera, depth_of_field=DepthOfField(radius=0.05, focus_distance=4.0, blades=5)
    )
    images = []
    for tile, threads in ((8, 1), (64, 2)):
        st = scenes.settings(40, 30, samples=4, tile_size=tile, threads=threads)
        images.append(Renderer(sc, st).render_image().rgba)
    np.testing.assert_array_equal(images[0], images[1])


@pytest.mark.parametrize(
    "dof, message",
    [
        (DepthOfField(radius=-0.1, focus_distance=1.0), "aperture radius"),
        (DepthOfField(radius=float("nan"), focus_distance=1.0), "aperture radius"),
        (DepthOfField(radius=0.1, focus_distance=0.0), "focus distance"),
        (DepthOfField(radius=0.1, focus_distance=1.0, ratio=0.0), "ratio"),
    ],
)
def test_impossible_lens_settings_are_refused_with_a_clear_error(dof, message):
    with pytest.raises(SceneError, match=message):
        Renderer(point_scene(2.0, dof), _few())
