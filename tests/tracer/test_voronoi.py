"""Blender's Voronoi Texture (F1): nearest feature points of hashed cells (closed forms and
brute force; Cycles parity is in tests/blender/test_procedural_parity.py)."""

from __future__ import annotations

import numpy as np

from engine.tracer import voronoi
from engine.tracer.textures import VoronoiTexture, evaluate

RNG = np.random.default_rng(11)
POINTS = RNG.uniform(-20.0, 20.0, (3000, 3))


def _brute_force(p: np.ndarray, randomness: float, reach: int = 2):
    """Nearest feature point over a wider block of cells (5^3), plainly."""
    cell = np.floor(p).astype(np.int32)
    best = np.full(len(p), np.inf)
    color = np.zeros((len(p), 3))
    span = range(-reach, reach + 1)
    for offset in np.array([(x, y, z) for z in span for y in span for x in span], np.int32):
        neighbour = cell + offset
        feature = neighbour + voronoi.cell_random(neighbour) * randomness
        distance = np.linalg.norm(feature - p, axis=1)
        closer = distance < best
        best[closer], color[closer] = distance[closer], voronoi.cell_random(neighbour)[closer]
    return best, color


def test_the_nearest_feature_point_lies_among_the_neighbouring_cells():
    for randomness in (1.0, 0.6, 0.0):
        distance, color = voronoi.voronoi_f1(POINTS, randomness)
        expected_distance, expected_color = _brute_force(POINTS, randomness)
        assert np.allclose(distance, expected_distance, rtol=0, atol=1e-12)
        assert np.array_equal(color, expected_color)


def test_without_randomness_feature_points_are_the_cell_corners():
    distance, _ = voronoi.voronoi_f1(POINTS, 0.0)
    nearest_corner = np.linalg.norm(POINTS - np.round(POINTS), axis=1)
    assert np.allclose(distance, nearest_corner, rtol=0, atol=1e-12)


def test_a_feature_point_is_at_distance_zero_and_shows_its_cells_colour():
    cells = RNG.integers(-1000, 1000, (50, 3)).astype(np.int32)
    features = cells + voronoi.cell_random(cells) * 0.9
    distance, color = voronoi.voronoi_f1(features, 0.9)
    assert np.allclose(distance, 0.0, atol=1e-9)
    assert np.array_equal(color, voronoi.cell_random(cells))


def test_cell_hashes_are_uniform_in_the_unit_cube():
    values = voronoi.cell_random(RNG.integers(-(2**20), 2**20, (200_000, 3)).astype(np.int32))
    assert values.min() >= 0.0 and values.max() <= 1.0
    assert np.allclose(values.mean(axis=0), 0.5, atol=0.01)
    assert np.allclose(values.std(axis=0), np.sqrt(1 / 12), atol=0.01)


def test_the_texture_scales_its_point_and_greys_its_distance():
    texture = VoronoiTexture(scale=2.5, randomness=0.7, distance=True)
    distance, _ = voronoi.voronoi_f1(2.5 * POINTS, 0.7)
    assert np.array_equal(evaluate(texture, POINTS), np.repeat(distance[:, None], 3, axis=1))
    colored = evaluate(VoronoiTexture(scale=2.5, randomness=0.7), POINTS)
    assert np.array_equal(colored, voronoi.voronoi_f1(2.5 * POINTS, 0.7)[1])
    assert not evaluate(texture, np.array([[np.nan, 0.0, 0.0]])).any()
