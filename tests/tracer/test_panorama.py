"""Panoramic cameras' directions (engine.tracer.panorama) against their closed forms, in
Blender's camera space (-Z forward, +X right, +Y up)."""

from __future__ import annotations

import numpy as np
import pytest

from engine.tracer.panorama import Panorama, PanoramaType, fitted_sensor, panorama_directions


def _at(panorama: Panorama, u, v) -> np.ndarray:
    u, v = np.broadcast_arrays(np.atleast_1d(np.asarray(u, float)), np.asarray(v, float))
    return panorama_directions(panorama, u.copy(), v.copy())


def test_an_equirectangular_image_spans_its_longitudes_and_latitudes():
    full = Panorama(PanoramaType.EQUIRECTANGULAR)
    np.testing.assert_allclose(_at(full, 0.5, 0.5), [[0, 0, -1]], atol=1e-12)  # the centre
    np.testing.assert_allclose(_at(full, 0.75, 0.5), [[1, 0, 0]], atol=1e-12)  # a quarter right
    np.testing.assert_allclose(_at(full, 0.5, 1.0), [[0, 1, 0]], atol=1e-12)  # the top: up
    half = Panorama(PanoramaType.EQUIRECTANGULAR, longitude_min=-np.pi / 2, longitude_max=np.pi / 2)
    np.testing.assert_allclose(_at(half, 0.0, 0.5), [[-1, 0, 0]], atol=1e-12)
    low = Panorama(PanoramaType.EQUIRECTANGULAR, latitude_min=-0.3, latitude_max=0.6)
    up = _at(low, 0.5, np.array([0.0, 1.0]))[:, 1]
    np.testing.assert_allclose(np.arcsin(up), [-0.3, 0.6], atol=1e-12)


def test_an_equidistant_fisheye_turns_in_proportion_to_the_radius_and_ends_at_its_circle():
    fov = np.radians(200.0)
    fisheye = Panorama(PanoramaType.FISHEYE_EQUIDISTANT, fisheye_fov=fov)
    r = np.array([0.0, 0.25, 0.5, 1.0])
    d = _at(fisheye, 0.5 + 0.5 * r, 0.5)
    np.testing.assert_allclose(np.arccos(-d[:, 2]), r * fov / 2, atol=1e-12)
    assert (d[1:, 0] > 0).all()  # right of the centre: to the right
    assert not _at(fisheye, 0.99, 0.99).any()  # outside the circle: no direction


def test_an_equisolid_fisheye_follows_its_lens_law():
    """r = 2 f sin(theta / 2) on the sensor, f the fisheye lens (mm)."""
    lens, width, height = 10.5, 36.0, 24.0
    fisheye = Panorama(
        PanoramaType.FISHEYE_EQUISOLID,
        fisheye_lens_mm=lens,
        fisheye_fov=np.pi,
        sensor_width_mm=width,
        sensor_height_mm=height,
    )
    r_mm = np.array([0.0, 3.0, 7.0])
    d = _at(fisheye, 0.5, 0.5 + r_mm / height)
    np.testing.assert_allclose(np.arccos(-d[:, 2]), 2 * np.arcsin(r_mm / (2 * lens)), atol=1e-12)
    assert (d[1:, 1] > 0).all()  # above the centre: up
    rim = 2 * lens * np.sin(np.pi / 4)  # the 180 degree circle's radius on the sensor
    assert not _at(fisheye, 0.5, 0.5 + 1.01 * rim / height).any()


def test_a_mirror_ball_shows_ahead_at_its_centre_and_behind_at_its_rim():
    ball = Panorama(PanoramaType.MIRRORBALL)
    np.testing.assert_allclose(_at(ball, 0.5, 0.5), [[0, 0, -1]], atol=1e-12)
    np.testing.assert_allclose(_at(ball, 1.0 - 1e-12, 0.5), [[0, 0, 1]], atol=1e-4)  # grazing
    edge = _at(ball, 0.5 + 0.5 * np.sin(np.pi / 4), 0.5)  # the ball's normal 45 degrees off
    np.testing.assert_allclose(edge, [[1, 0, 0]], atol=1e-12)  # reflects 90 degrees
    assert not _at(ball, 0.95, 0.95).any()


def test_every_panorama_gives_unit_directions_where_it_sees():
    u, v = np.meshgrid(np.linspace(0, 1, 41), np.linspace(0, 1, 31))
    for kind in PanoramaType:
        d = panorama_directions(Panorama(kind), u.ravel(), v.ravel())
        seen = d.any(axis=1)
        assert seen.mean() > 0.5, kind
        np.testing.assert_allclose(np.linalg.norm(d[seen], axis=1), 1.0, atol=1e-12)


@pytest.mark.parametrize(
    ("fit", "size", "expected"),
    [
        ("AUTO", (400, 200), (36.0, 18.0)),
        ("AUTO", (200, 400), (18.0, 36.0)),
        ("VERTICAL", (400, 200), (48.0, 24.0)),
    ],
)
def test_the_lens_fisheyes_sensor_is_fitted_to_the_image(fit, size, expected):
    assert fitted_sensor(36.0, 24.0, fit, *size) == pytest.approx(expected)


def test_a_panoramas_lens_rays_meet_on_the_sphere_of_focus():
    """Cycles' panoramic depth of field: every lens ray of a pixel passes through the point
    its pinhole ray reaches at the focus distance, from an origin off that ray."""
    from engine.tracer.camera import camera_rays
    from engine.tracer.scene import Camera, DepthOfField, Projection
    from engine.tracer.settings import RenderSettings

    camera = Camera(
        matrix=np.eye(4),
        projection=Projection.PANORAMIC,
        clip_start=0.0,
        panorama=Panorama(PanoramaType.EQUIRECTANGULAR),
        depth_of_field=DepthOfField(radius=0.2, focus_distance=3.0),
    )
    settings = RenderSettings(width=64, height=32)
    x, y = np.full(16, 40.5), np.full(16, 20.5)
    rng = np.random.default_rng(5)
    lens = (rng.uniform(size=16), rng.uniform(size=16))
    _, pinhole, _ = camera_rays(camera, settings, x[:1], y[:1])
    origins, directions, _ = camera_rays(camera, settings, x, y, lens)
    focus = 3.0 * pinhole[0]
    along = np.einsum("ij,ij->i", focus - origins, directions)
    met = origins + along[:, None] * directions
    np.testing.assert_allclose(met, np.broadcast_to(focus, met.shape), atol=1e-5)
    assert np.linalg.norm(origins, axis=1).max() > 0.05  # they leave the aperture
    np.testing.assert_allclose(origins @ pinhole[0], 0.0, atol=1e-6)  # across the ray
