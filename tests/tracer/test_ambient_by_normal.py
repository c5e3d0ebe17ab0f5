"""The ambient term follows the normal under a world that varies with direction
(engine.tracer.irradiance), against closed forms: under L(d) = 1 + z the irradiance is
E(n) = pi (1 + 2/3 n_z) exactly (bands 0 and 1 hold a linear function), so Ia(n) over the
world's mean 1 is 1 + 2/3 n_z."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scenes

from engine.tracer.irradiance import ambient_coefficients, ambient_ratio
from engine.tracer.scene import World
from engine.tracer.textures import Extension, ImageTexture, TextureCoordinates

KA = 0.5


def _rising_world(height: int = 256, mapping: np.ndarray | None = None) -> ImageTexture:
    """An equirectangular map of radiance 1 + z (rows by latitude, row 0 at the bottom)."""
    latitude = ((np.arange(height) + 0.5) / height - 0.5) * np.pi
    rows = (1.0 + np.sin(latitude))[:, None, None]
    pixels = np.broadcast_to(rows, (height, 2 * height, 3)).astype(np.float32)
    return ImageTexture(
        np.ascontiguousarray(pixels),
        extension=Extension.REPEAT,
        coordinates=TextureCoordinates.GENERATED,
        mapping=np.eye(4) if mapping is None else mapping,
    )


def test_a_linear_world_gives_the_closed_form_ambient_by_normal():
    coefficients = ambient_coefficients(_rising_world())
    normals = np.array([[0, 0, 1.0], [0, 0, -1.0], [1.0, 0, 0], [0, 0.6, 0.8]])
    expected = 1.0 + 2.0 / 3.0 * normals[:, 2]
    np.testing.assert_allclose(
        ambient_ratio(coefficients, normals), expected[:, None] * np.ones(3), rtol=1e-4
    )


def test_a_uniform_world_lights_every_normal_alike():
    """Within the quadrature of 64 rows of texels (1e-4)."""
    pixels = np.full((64, 128, 3), 0.3, np.float32)
    texture = ImageTexture(pixels, coordinates=TextureCoordinates.GENERATED)
    normals = np.random.default_rng(3).normal(size=(50, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    np.testing.assert_allclose(
        ambient_ratio(ambient_coefficients(texture), normals), 1.0, atol=3e-4
    )


def test_the_maps_mapping_turns_its_light_with_it():
    """A mapping that turns world +Y onto the map's +Z brightens normals facing +Y."""
    turn = np.eye(4)
    turn[:3, :3] = [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]  # (x, y, z) -> (x, -z, y)
    coefficients = ambient_coefficients(_rising_world(mapping=turn))
    ratio = ambient_ratio(coefficients, np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]))
    np.testing.assert_allclose(ratio[:, 0], [5.0 / 3.0, 1.0], rtol=1e-4)


@pytest.mark.parametrize("facing", [1.0, -1.0])
def test_a_plane_takes_the_ambient_of_the_side_it_faces(facing):
    """An ambient-only plane seen head on from above (facing up) or below (facing down)
    under the 1 + z world of mean Ia = 1: Ka (1 + 2/3 n_z), 5/6 and 1/6."""
    eye = (0.0, 0.0, 5.0 * facing)
    camera = scenes.ortho_camera(scenes.look_at(eye, (0.0, 0.0, 0.0)), 2.0)
    texture = _rising_world()
    world = World(
        background=(1.0, 1.0, 1.0),
        ambient=(1.0, 1.0, 1.0),
        camera_sees_background=False,
        background_texture=texture,
        ambient_by_normal=ambient_coefficients(texture),
    )
    material = {"kd": scenes.BLACK, "ka": (KA, KA, KA), "ks": scenes.BLACK, "mirror": scenes.BLACK}
    sc = scenes.scene(
        camera, scenes.materials(material), [scenes.grid_plane(-5, -5, 5, 5)], world=world
    )
    image, _ = scenes.render(sc, scenes.settings(4, 4))
    expected = KA * (1.0 + 2.0 / 3.0 * facing)
    np.testing.assert_allclose(image.rgba[..., :3], expected, rtol=1e-4)
    assert math.isclose(expected, 5.0 / 6.0 if facing > 0 else 1.0 / 6.0)
