"""Textures and mesh lights at their hard cases: coordinates that are not numbers or are
huge, receivers on and against emitters, emitters at extreme scales and far from the origin.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import scenes
from numerics_support import fraction_within, render_checked
from scenes import diffuse, grid_plane, materials, ortho_down, settings, sun_light

from engine.tracer.scene import Light, LightType
from engine.tracer.textures import (
    CheckerTexture,
    Extension,
    ImageTexture,
    Interpolation,
    TextureCoordinates,
    evaluate,
)


def image() -> np.ndarray:
    return np.random.default_rng(1).uniform(0.0, 1.0, (8, 8, 3)).astype(np.float32)


@pytest.mark.parametrize("extension", list(Extension))
@pytest.mark.parametrize("interpolation", list(Interpolation))
def test_image_lookups_of_non_finite_and_huge_coordinates_stay_finite(extension, interpolation):
    u = np.array([np.nan, np.inf, -np.inf, 1e300, -1e300, 1e15, -1e15, 0.5])
    coords = np.stack([u, u[::-1], np.zeros_like(u)], axis=1)
    got = evaluate(ImageTexture(image(), interpolation, extension), coords)
    assert np.isfinite(got).all() and (got >= 0.0).all() and (got <= 1.0).all()
    np.testing.assert_array_equal(got[:3], 0.0)  # NaN and infinite coordinates are black


def test_checker_of_non_finite_and_huge_coordinates_picks_one_of_its_colours():
    p = np.array([[np.nan, 0, 0], [np.inf, 0, 0], [1e300, -1e300, 0], [1e15, 3.0, -2.0]])
    got = evaluate(CheckerTexture((1.0, 0.0, 0.0), (0.0, 0.0, 1.0)), p)
    assert np.isin(got, [0.0, 1.0]).all() and (got.sum(axis=1) == 1.0).all()


def test_a_mesh_with_non_finite_uvs_renders_finite_pixels():
    plane = grid_plane(-2, -2, 2, 2, cells=4)
    uvs = np.random.default_rng(2).uniform(0.0, 1.0, (len(plane.triangles), 3, 2))
    uvs[::3] = np.nan
    uvs[1::3, 0] = np.inf
    mesh = replace(plane, corner_uvs=uvs)
    sc = scenes.scene(
        ortho_down((0, 0), 5.0, 4.0),
        materials(diffuse(texture=0)),
        [mesh],
        lights=[sun_light((0.0, 0.0, -1.0), 2.0)],
    )
    sc.textures = [ImageTexture(image(), Interpolation.LINEAR)]
    render_checked(sc, settings(16, 16, samples=4))


def emitter_square(half: float, height: float, centre=(0.0, 0.0)) -> np.ndarray:
    x, y = centre
    a, b = (x - half, y - half, height), (x + half, y - half, height)
    c, d = (x + half, y + half, height), (x - half, y + half, height)
    return np.array([[a, b, c], [a, c, d]], np.float64)


def mesh_light(triangles: np.ndarray, radiance: float = 1.0) -> Light:
    return Light(LightType.MESH, (1.0, 1.0, 1.0), radiance, np.eye(4), triangles=triangles)


@pytest.mark.parametrize("height", [0.0, 1e-9, 1e-4])
def test_an_emitter_lying_on_the_receiver_stays_finite(height):
    """The floor's own points lie on (or a hair below) the emitting square: distance 0 and
    grazing cosines must not make NaN, infinite or negative light."""
    sc = scenes.scene(
        ortho_down((0, 0), 5.0, 3.0),
        materials(diffuse()),
        [grid_plane(-2, -2, 2, 2)],
        lights=[mesh_light(emitter_square(1.0, height))],
    )
    image, _ = render_checked(sc, settings(16, 16, shadow_samples=16))
    assert (image.rgba[..., :3] >= 0.0).all()


@pytest.mark.parametrize("scale", [1e-4, 1e3])
def test_a_mesh_light_scene_scaled_keeps_its_image(scale):
    """Radiance per solid angle does not change with scale, so the image must not."""

    def render(s: float) -> np.ndarray:
        sc = scenes.scene(
            ortho_down((0, 0), 5.0 * s, 4.0 * s, clip_start=0.1 * s, clip_end=1000.0 * s),
            materials(diffuse()),
            [grid_plane(-3 * s, -3 * s, 3 * s, 3 * s)],
            lights=[mesh_light(emitter_square(0.5 * s, 1.0 * s))],
        )
        return render_checked(sc, settings(16, 16, shadow_samples=64))[0].rgba

    assert fraction_within(render(scale), render(1.0)) > 0.99


def test_a_mesh_light_scene_far_from_the_origin_keeps_its_image():
    def render(offset: float) -> np.ndarray:
        o = np.array([offset, -0.5 * offset, 0.25 * offset])
        camera = ortho_down((o[0], o[1]), 5.0 + o[2], 4.0)
        floor = grid_plane(-3 + o[0], -3 + o[1], 3 + o[0], 3 + o[1], z=o[2])
        light = mesh_light(emitter_square(0.5, 1.0 + o[2], (o[0], o[1])))
        sc = scenes.scene(camera, materials(diffuse()), [floor], lights=[light])
        return render_checked(sc, settings(16, 16, shadow_samples=64))[0].rgba

    assert fraction_within(render(1e5), render(0.0)) > 0.99


def test_tiny_and_huge_emitting_triangles_in_one_light_stay_finite():
    tiny = emitter_square(1e-7, 1.0, (0.5, 0.5))
    huge = emitter_square(1e5, 50.0)
    sc = scenes.scene(
        ortho_down((0, 0), 5.0, 4.0),
        materials(diffuse()),
        [grid_plane(-3, -3, 3, 3)],
        lights=[mesh_light(np.concatenate([tiny, huge]))],
    )
    image, _ = render_checked(sc, settings(8, 8, shadow_samples=16))
    # the huge square fills the sky: E/L = pi (to 1e-6), so a Kd 0.5 floor shows 0.5 L,
    # exactly, as the light has few triangles (its sampled estimate alone would be noise)
    np.testing.assert_allclose(image.rgba[..., :3], 0.5, rtol=1e-4)


def test_object_coordinates_far_from_the_origin_keep_the_checker():
    """Object coordinates come from vertices in object space, not from the camera-relative
    float32 positions, so a textured mesh 1e5 away shows the same cells."""

    def render(offset: float) -> np.ndarray:
        plane = grid_plane(-2, -2, 2, 2, cells=2)
        mesh = replace(plane, instances=scenes.translation((offset, offset, 0.0))[None])
        sc = scenes.scene(
            ortho_down((offset, offset), 5.0, 4.0),
            materials(diffuse(texture=0)),
            [mesh],
            lights=[sun_light((0.0, 0.0, -1.0), 2.0)],
        )
        sc.textures = [CheckerTexture((1, 1, 1), (0, 0, 0), 2.0, TextureCoordinates.OBJECT)]
        return render_checked(sc, settings(32, 32))[0].rgba

    assert fraction_within(render(1e5), render(0.0)) > 0.999


def test_emitting_triangles_too_small_or_too_bright_to_sample_are_dropped_and_counted():
    """Edges of 1e-150 m pass a cross-product test but their area underflows to zero; a
    radiance of 1e308 overflows the running power sum. Both would make the image NaN."""
    good = emitter_square(0.5, 1.0)
    tiny = emitter_square(1e-150, 1.0)
    bright = emitter_square(0.5, 1.5)
    radiance = np.array([[1.0] * 3] * 4 + [[1e308] * 3] * 2)
    light = Light(
        LightType.MESH,
        (1.0, 1.0, 1.0),
        1.0,
        np.eye(4),
        triangles=np.concatenate([good, tiny, bright]),
        triangle_radiance=radiance,
    )
    sc = scenes.scene(
        ortho_down((0, 0), 5.0, 4.0), materials(diffuse()), [grid_plane(-3, -3, 3, 3)]
    )
    sc.lights = [light]
    image, renderer = render_checked(sc, settings(8, 8, shadow_samples=16))
    assert renderer.validation.counts["bad_emitter"] == 4
    assert image.rgba[..., 0].max() > 0.0


@pytest.mark.parametrize("radius", [0.0, -0.5, np.nan, np.inf])
def test_a_sphere_light_with_a_bad_radius_is_dropped_and_counted(radius):
    light = Light(
        LightType.SPHERE, (1.0, 1.0, 1.0), 1.0, scenes.translation((0, 0, 2)), radius_m=radius
    )
    sc = scenes.scene(
        ortho_down((0, 0), 5.0, 4.0), materials(diffuse()), [grid_plane(-3, -3, 3, 3)]
    )
    sc.lights = [light]
    _, renderer = render_checked(sc, settings(4, 4))
    assert renderer.validation.counts["bad_light"] == 1
    assert renderer.stats.rays["shadow"] == 0
