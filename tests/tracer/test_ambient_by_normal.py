"""The ambient term follows the normal under a world that varies with direction
(engine.tracer.irradiance), against closed forms: under L(d) = 1 + z the irradiance is
E(n) = pi (1 + 2/3 n_z) exactly (bands 0 and 1 hold a linear function), so Ia(n) over the
world's mean 1 is 1 + 2/3 n_z."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import scenes

from engine.tracer.irradiance import SUN_CONTRAST, ambient_by_normal, ambient_ratio, split_sun
from engine.tracer.textures import ImageTexture, TextureCoordinates

KA = 0.5

MAP = "EQUIRECTANGULAR"  # an Environment Texture's projection: a world map


def test_a_linear_world_gives_the_closed_form_ambient_by_normal():
    ambient = ambient_by_normal(scenes.rising_world_map())
    normals = np.array([[0, 0, 1.0], [0, 0, -1.0], [1.0, 0, 0], [0, 0.6, 0.8]])
    expected = 1.0 + 2.0 / 3.0 * normals[:, 2]
    np.testing.assert_allclose(
        ambient_ratio(ambient, normals), expected[:, None] * np.ones(3), rtol=1e-4
    )


def test_a_uniform_world_lights_every_normal_alike():
    """Within the quadrature of 64 rows of texels (1e-4)."""
    pixels = np.full((64, 128, 3), 0.3, np.float32)
    texture = ImageTexture(pixels, coordinates=TextureCoordinates.GENERATED, projection=MAP)
    normals = np.random.default_rng(3).normal(size=(50, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    np.testing.assert_allclose(ambient_ratio(ambient_by_normal(texture), normals), 1.0, atol=3e-4)


def test_the_maps_mapping_turns_its_light_with_it():
    """A mapping that turns world +Y onto the map's +Z brightens normals facing +Y."""
    turn = np.eye(4)
    turn[:3, :3] = [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]  # (x, y, z) -> (x, -z, y)
    ambient = ambient_by_normal(scenes.rising_world_map(mapping=turn))
    ratio = ambient_ratio(ambient, np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]))
    np.testing.assert_allclose(ratio[:, 0], [5.0 / 3.0, 1.0], rtol=1e-4)


@pytest.mark.parametrize("facing", [1.0, -1.0])
def test_a_plane_takes_the_ambient_of_the_side_it_faces(facing):
    """An ambient-only plane seen head on from above (facing up) or below (facing down)
    under the 1 + z world of mean Ia = 1: Ka (1 + 2/3 n_z), 5/6 and 1/6."""
    eye = (0.0, 0.0, 5.0 * facing)
    camera = scenes.ortho_camera(scenes.look_at(eye, (0.0, 0.0, 0.0)), 2.0)
    world = scenes.rising_world()
    material = {"kd": scenes.BLACK, "ka": (KA, KA, KA), "ks": scenes.BLACK, "mirror": scenes.BLACK}
    sc = scenes.scene(
        camera, scenes.materials(material), [scenes.grid_plane(-5, -5, 5, 5)], world=world
    )
    image, _ = scenes.render(sc, scenes.settings(4, 4))
    expected = KA * (1.0 + 2.0 / 3.0 * facing)
    np.testing.assert_allclose(image.rgba[..., :3], expected, rtol=1e-4)
    assert math.isclose(expected, 5.0 / 6.0 if facing > 0 else 1.0 / 6.0)


def _sunny_world(sun: float, scale_z: float = 1.0) -> tuple[ImageTexture, np.ndarray, np.ndarray]:
    """(a map of a 0.7 sky, a 0.1 ground and a 2 x 2 texel sun of radiance ``sun`` 40
    degrees up, its texels' world directions, their solid angles) at 256 x 128."""
    h, w = 128, 256
    latitude = ((np.arange(h) + 0.5) / h - 0.5) * np.pi
    turn = 2.0 * np.pi * (0.5 - (np.arange(w) + 0.5) / w)
    lat, phi = np.meshgrid(latitude, turn, indexing="ij")
    seen = np.stack([np.cos(lat) * np.cos(phi), np.cos(lat) * np.sin(phi), np.sin(lat)], -1)
    pixels = np.where(lat[..., None] > 0.0, 0.7, 0.1) * np.ones((h, w, 3))
    row = int((40.0 / 180.0 + 0.5) * h)
    pixels[row : row + 2, 80:82] = sun
    band = (2.0 * np.pi / w) * np.diff(np.sin((np.arange(h + 1) / h - 0.5) * np.pi))
    solid_angle = np.repeat(band, w)
    mapping = np.diag([1.0, 1.0, scale_z, 1.0])
    texture = ImageTexture(
        pixels.astype(np.float32),
        coordinates=TextureCoordinates.GENERATED,
        mapping=mapping,
        projection=MAP,
    )
    return texture, seen.reshape(-1, 3), solid_angle


def _true_ratio(pixels, directions, solid_angle, normals):
    """Ia(n) over the mean of a map seen without a mapping, by brute force over its texels."""
    radiance = pixels.reshape(-1, 3)[:, 0].astype(np.float64)
    irradiance = np.maximum(normals @ directions.T, 0.0) @ (radiance * solid_angle) / np.pi
    return irradiance / ((radiance * solid_angle).sum() / (4.0 * np.pi))


@pytest.mark.parametrize("sun", [2000.0, 20000.0])
def test_a_maps_sun_lights_by_its_cosine_without_ringing(sun):
    """A sun 4 and 17 times the sky's irradiance: nine harmonics alone would black out the
    normals facing away from it and brighten the side opposite (0 to 6.8 times the truth
    at 17 times); taken out as a sun, every normal is within 5 % of the brute-force sum,
    or 0.02 of the mean where the horizon's step leaves the harmonics a little off."""
    texture, directions, solid_angle = _sunny_world(sun)
    normals = np.random.default_rng(5).normal(size=(2000, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    ambient = ambient_by_normal(texture)
    assert len(ambient.suns) == 1
    ratio = ambient_ratio(ambient, normals)[:, 0]
    true = _true_ratio(texture.pixels, directions, solid_angle, normals)
    np.testing.assert_allclose(ratio, true, rtol=0.05, atol=0.02)


def test_a_stretching_mapping_weights_the_maps_texels_by_its_jacobian():
    """Scale z = 3 on the map's coordinates squeezes its sky toward the world's horizon;
    the texels' solid angles follow, so a uniform map stays uniform."""
    pixels = np.full((64, 128, 3), 0.3, np.float32)
    mapping = np.diag([1.0, 1.0, 3.0, 1.0])
    texture = ImageTexture(
        pixels, coordinates=TextureCoordinates.GENERATED, mapping=mapping, projection=MAP
    )
    normals = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, -0.6, -0.8]])
    np.testing.assert_allclose(ambient_ratio(ambient_by_normal(texture), normals), 1.0, atol=0.01)


def test_a_float_maps_sun_becomes_a_light_and_leaves_the_map():
    """split_sun: the light above 50 times the mean luminance of the map without its sun,
    near its brightest texel, becomes a sun of that irradiance, toward those texels and of
    their solid angle;
    the map keeps the threshold there, a patch its harmonics hold without ringing."""
    texture, directions, solid_angle = _sunny_world(20000.0)
    clipped, sun = split_sun(texture)
    radiance = texture.pixels.reshape(-1, 3)[:, 0].astype(np.float64)
    bright = radiance > 1000.0
    rest = (radiance * solid_angle)[~bright].sum() / (4.0 * np.pi)  # the map without its sun
    threshold = SUN_CONTRAST * rest
    assert bright.sum() == 4
    excess = ((radiance - threshold) * solid_angle)[bright].sum()
    np.testing.assert_allclose(sun.irradiance, excess, rtol=1e-5)
    toward = directions[bright].mean(axis=0)
    np.testing.assert_allclose(sun.toward, toward / np.linalg.norm(toward), atol=1e-3)
    disc = 2.0 * np.pi * (1.0 - np.cos(sun.diameter / 2.0))
    assert disc == pytest.approx(solid_angle[bright].sum(), rel=1e-6)
    assert clipped.pixels.max() == pytest.approx(threshold, rel=1e-5)
    rest = ambient_by_normal(clipped)
    normals = np.random.default_rng(6).normal(size=(500, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    true = _true_ratio(clipped.pixels, directions, solid_angle, normals)
    np.testing.assert_allclose(ambient_ratio(rest, normals)[:, 0], true, rtol=0.05, atol=0.02)
    assert split_sun(scenes.rising_world_map()) is None  # no sun in a smooth sky


def test_a_hot_pixel_brighter_than_the_sun_but_holding_less_light_is_not_the_sun():
    """One texel of 50000 below the horizon against the 2 x 2 texel sun of 20000: the sun
    light is the group holding the most light, the sun's."""
    texture, directions, _ = _sunny_world(20000.0)
    pixels = np.array(texture.pixels)
    pixels[20, 200] = 50000.0
    _, sun = split_sun(replace(texture, pixels=pixels))
    bright = texture.pixels.reshape(-1, 3)[:, 0] > 1000.0
    toward = directions[bright].mean(axis=0)
    np.testing.assert_allclose(sun.toward, toward / np.linalg.norm(toward), atol=1e-3)


def test_an_ambient_only_sun_is_the_group_holding_the_most_light_too():
    """In a map kept whole (here sRGB-encoded, so its sun stays ambient light) a hot pixel
    1.55 times as bright as a sun texel once decoded (24000 against 20000 encoded), but
    holding a quarter of the sun's light, is not taken for the sun either: the ambient sun
    points at the 2 x 2 sun, as split_sun's does."""
    texture, directions, _ = _sunny_world(20000.0)
    pixels = np.array(texture.pixels)
    pixels[20, 200] = 24000.0
    kept_whole = replace(texture, pixels=pixels, srgb_encoded=True)
    assert split_sun(kept_whole) is None
    (toward,) = ambient_by_normal(kept_whole).suns
    bright = texture.pixels.reshape(-1, 3)[:, 0] > 1000.0
    expected = directions[bright].mean(axis=0)
    np.testing.assert_allclose(toward, expected / np.linalg.norm(expected), atol=2e-3)
