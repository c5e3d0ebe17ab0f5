"""An Image Texture's Box projection (engine.tracer.textures.box_weights, _box) against
Cycles' svm_node_tex_image_box worked by hand."""

from __future__ import annotations

import numpy as np
import pytest

from engine.tracer.textures import (
    CoordinateTexture,
    ImageTexture,
    Interpolation,
    TextureCoordinates,
    box_weights,
    evaluate,
)


@pytest.mark.parametrize(
    ("normal", "blend", "weights"),
    [
        ((1, 0, 0), 0.0, (1, 0, 0)),
        ((0, -1, 0), 0.0, (0, 1, 0)),
        ((0, 0, 2), 0.0, (0, 0, 1)),
        ((0.9, 0.1, 0.2), 0.0, (1, 0, 0)),
        ((1, 1, 0), 0.0, (1, 0, 0)),  # a tie: no face beyond the limit, Cycles takes X
        ((1, 1, 0), 1.0, (0.5, 0.5, 0)),
        ((0, 1, 1), 1.0, (0, 0.5, 0.5)),
        ((1, 1, 1), 1.0, (1 / 3, 1 / 3, 1 / 3)),
        ((3, 1, 0), 0.5, (1, 0, 0)),  # on the edge of X's corner: the ramp is at 1
        ((2, 1, 0), 0.5, (5 / 6, 1 / 6, 0)),  # the ramp (2/3 - 1/4) / (1/2)
    ],
)
def test_box_weights_follow_cycles_zones(normal, blend, weights):
    np.testing.assert_allclose(
        box_weights(np.array([normal], float), blend)[0], weights, atol=1e-12
    )


def test_box_weights_sum_to_one_whatever_the_normals_sign():
    rng = np.random.default_rng(3)
    normals = rng.normal(size=(2000, 3))
    for blend in (0.0, 0.2, 0.7, 1.0):
        weights = box_weights(normals, blend)
        np.testing.assert_allclose(weights.sum(axis=1), 1.0, atol=1e-12)
        assert (weights >= -1e-12).all()
        np.testing.assert_array_equal(weights, box_weights(-normals, blend))


def _quadrants() -> ImageTexture:
    """A 2x2 image: (0, 0) red, (1, 0) green, (0, 1) blue, (1, 1) white (row 0 at the bottom)."""
    pixels = np.array([[[1, 0, 0], [0, 1, 0]], [[0, 0, 1], [1, 1, 1]]], np.float32)
    return ImageTexture(
        pixels,
        Interpolation.CLOSEST,
        coordinates=TextureCoordinates.GENERATED,
        projection="BOX",
        box_normal=CoordinateTexture(TextureCoordinates.OBJECT_NORMAL),
    )


@pytest.mark.parametrize(
    ("normal", "expected"),
    [
        ((1, 0, 0), (1, 1, 1)),  # X reads (y, z) = (0.8, 0.7): the top right quadrant
        ((-1, 0, 0), (0, 0, 1)),  # mirrored: (1 - y, z) = (0.2, 0.7), top left
        ((0, 1, 0), (1, 1, 1)),  # Y reads (1 - x, z) = (0.9, 0.7)
        ((0, -1, 0), (0, 0, 1)),  # (x, z) = (0.1, 0.7)
        ((0, 0, 1), (1, 0, 0)),  # Z reads (1 - y, x) = (0.2, 0.1), bottom left
        ((0, 0, -1), (0, 1, 0)),  # (y, x) = (0.8, 0.1), bottom right
    ],
)
def test_each_face_reads_its_two_axes_mirrored_as_cycles_mirrors_them(normal, expected):
    point = np.array([[0.1, 0.8, 0.7]])
    coords = {
        TextureCoordinates.GENERATED: point,
        TextureCoordinates.OBJECT_NORMAL: np.array([normal], float),
    }
    np.testing.assert_allclose(evaluate(_quadrants(), coords.__getitem__)[0], expected)


def test_a_box_projected_images_mean_is_its_images():
    """The faces' weights sum to 1 wherever the normal points: the mean colour (what an
    emitter lights the scene with) is the image's mean, not a sampled estimate."""
    from engine.tracer.textures import texture_mean

    np.testing.assert_allclose(texture_mean(_quadrants()), [0.5, 0.5, 0.5], atol=1e-12)


def test_a_box_projected_image_in_the_world_faces_the_view():
    """A world's shading point faces the ray (N = -D, as Cycles' background): along
    D ~ (0.9, 0.3, 0.2) the X face reads (1 - y, z) = (0.7, 0.2), the green quadrant."""
    from engine.tracer.textures import environment

    d = np.array([[0.9, 0.3, 0.2]])
    d /= np.linalg.norm(d)
    expected = (0, 1, 0) if 1.0 - d[0, 1] >= 0.5 else (1, 0, 0)
    np.testing.assert_allclose(environment(_quadrants(), d)[0], expected)
