"""A mesh's colour attribute as a texture: corner colours interpolated at hits."""

from __future__ import annotations

import numpy as np
import scenes

from engine.tracer.texcoords import corner_coordinates, hit_coordinates, sphere_coordinates
from engine.tracer.textures import AttributeTexture, TextureCoordinates, evaluate, texture_mean

COLOR = TextureCoordinates.COLOR


def _mesh(with_colors: bool):
    mesh = scenes.grid_plane(-1.0, -1.0, 1.0, 1.0, cells=2)
    triangles = np.asarray(mesh.triangles).reshape(-1, 3)
    colors = np.random.default_rng(2).uniform(0.0, 1.0, (len(triangles), 3, 3))
    mesh.corner_colors = colors if with_colors else None
    return mesh, triangles, colors


def test_corner_colours_are_the_colour_coordinates_of_the_kept_triangles():
    mesh, triangles, colors = _mesh(True)
    keep = np.ones(len(triangles), bool)
    keep[1] = False
    corners = corner_coordinates(mesh, COLOR, triangles[keep], keep)
    assert np.array_equal(corners, colors[keep])


def test_a_mesh_without_a_colour_attribute_is_black():
    mesh, triangles, _ = _mesh(False)
    keep = np.ones(len(triangles), bool)
    assert not corner_coordinates(mesh, COLOR, triangles, keep).any()
    assert not sphere_coordinates(COLOR, np.ones((4, 3))).any()


def test_a_hit_shows_its_corners_colours_weighted_by_its_barycentrics():
    _, _, colors = _mesh(True)
    prim = np.array([0, 3, 5])
    u, v = np.array([0.2, 0.0, 0.5]), np.array([0.3, 1.0, 0.5])
    coords = hit_coordinates(colors, None, prim, np.full(3, -1), u, v, np.zeros((3, 3)), COLOR)
    rgb = evaluate(AttributeTexture(), coords)
    expected = [
        (1 - a - b) * colors[t, 0] + a * colors[t, 1] + b * colors[t, 2]
        for t, a, b in zip(prim, u, v, strict=True)
    ]
    assert np.allclose(rgb, expected, rtol=0, atol=1e-12)


def test_non_finite_colours_read_as_black():
    rgb = evaluate(AttributeTexture(), np.array([[np.nan, 0.5, np.inf], [0.1, 0.2, 0.3]]))
    assert np.array_equal(rgb, [[0.0, 0.5, 0.0], [0.1, 0.2, 0.3]])


def test_a_colour_attribute_lights_the_scene_as_mid_grey():
    assert np.array_equal(texture_mean(AttributeTexture()), [0.5, 0.5, 0.5])
