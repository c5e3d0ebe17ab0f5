"""Per-object values at hits (an Object Info node's Random, Color and Location): constant
over each instance of a mesh, each instance its own; checked against the closed form of a
sun-lit Lambert floor."""

from __future__ import annotations

import numpy as np
import pytest
import scenes
from scenes import diffuse, grid_plane, materials, ortho_down, render, settings, sun_light

from engine.tracer.color_nodes import ColorNode
from engine.tracer.errors import SceneError
from engine.tracer.textures import ColorOp, CoordinateTexture, TextureCoordinates

SUN = 3.0


def _two_tiles(texture, info):
    """Two unit tiles, instances of one mesh at x = -1 and x = +1, under a sun from above."""
    tile = grid_plane(-0.5, -0.5, 0.5, 0.5)
    left, right = np.eye(4), np.eye(4)
    left[0, 3], right[0, 3] = -1.0, 1.0
    tile.instances = np.stack([left, right])
    tile.instance_info = info
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, 4.0),
        materials(diffuse((1.0, 1.0, 1.0), texture=0)),
        [tile],
        lights=[sun_light((0.0, 0.0, -1.0), SUN)],
    )
    sc.textures = [texture]
    image, _ = render(sc, settings(40, 16))
    return image.rgba[8, [10, 30], :3]  # the tiles' centres, left then right


def test_each_instance_shows_its_own_random_number_and_colour():
    info = np.array([[0.2, 1.0, 0.5, 0.25], [0.7, 0.1, 0.9, 0.3]])
    random = _two_tiles(CoordinateTexture(TextureCoordinates.RANDOM), info)
    assert random == pytest.approx(np.array([[0.2] * 3, [0.7] * 3]) * SUN / np.pi)
    colour = _two_tiles(CoordinateTexture(TextureCoordinates.OBJECT_COLOR), info)
    assert colour == pytest.approx(info[:, 1:] * SUN / np.pi)


def test_the_location_is_the_instances_world_position():
    """The location's x through Separate XYZ and Map Range from [-1, 1] to [0, 1]."""
    location = CoordinateTexture(TextureCoordinates.LOCATION)
    x = ColorOp(ColorNode.SEPARATE, (location,), (0.0,), blend="RGB")
    mapped = ColorOp(ColorNode.MAP_RANGE, (x, -1.0, 1.0, 0.0, 1.0, 4.0), (0.0,), blend="LINEAR")
    shown = _two_tiles(mapped, None)
    assert shown[:, 0] == pytest.approx(np.array([0.0, 1.0]) * SUN / np.pi)


def test_without_object_info_the_random_number_is_0_and_the_colour_white():
    none = _two_tiles(CoordinateTexture(TextureCoordinates.OBJECT_COLOR), None)
    assert none == pytest.approx(np.full((2, 3), SUN / np.pi))


@pytest.mark.parametrize(
    "info", [np.zeros((3, 4)), np.array([[np.nan, 1, 1, 1], [0.5, 1, 1, 1]])], ids=["3 rows", "nan"]
)
def test_object_info_of_the_wrong_shape_or_not_finite_is_a_scene_error(info):
    with pytest.raises(SceneError, match="Object Info"):
        _two_tiles(CoordinateTexture(TextureCoordinates.RANDOM), info)
