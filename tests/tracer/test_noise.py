"""Blender's Noise Texture: the lattice, the fractal and the outputs (closed forms and the
properties Perlin noise has by construction; Cycles parity is in tests/blender)."""

from __future__ import annotations

import numpy as np
import pytest

from engine.tracer import noise
from engine.tracer.textures import NoiseTexture, TextureCoordinates, evaluate, texture_mean

RNG = np.random.default_rng(7)
POINTS = RNG.uniform(-50.0, 50.0, (2000, 3))


def test_noise_is_zero_on_the_lattice():
    corners = np.floor(POINTS)
    assert np.array_equal(noise.signed_noise(corners), np.zeros(len(corners)))


def test_noise_is_continuous_across_cell_faces():
    faces = np.floor(POINTS) + np.array([0.0, 0.37, 0.81])  # on x = integer planes
    step = np.array([1e-7, 0.0, 0.0])
    left, right = noise.signed_noise(faces - step), noise.signed_noise(faces + step)
    assert np.abs(left - right).max() < 1e-5


def test_noise_stays_within_its_scaled_range():
    values = noise.signed_noise(RNG.uniform(-1e3, 1e3, (100_000, 3)))
    assert np.abs(values).max() <= 1.0 and values.std() > 0.1


def test_noise_repeats_every_period_on_each_side_of_zero():
    positive, negative = np.abs(POINTS), -np.abs(POINTS)
    period = np.array([noise.PERIOD, 3 * noise.PERIOD, 2 * noise.PERIOD])
    for points, shift in ((positive, period), (negative, -period)):
        assert np.allclose(
            noise.signed_noise(points + shift), noise.signed_noise(points), atol=1e-6
        )


def test_one_octave_is_the_noise_mapped_into_zero_one():
    fbm = noise.fbm(POINTS, 0.0, 0.5, 2.0, normalize=True)
    assert np.array_equal(fbm, 0.5 * noise.signed_noise(POINTS) + 0.5)
    assert np.array_equal(noise.fbm(POINTS, 0.0, 0.5, 2.0, False), noise.signed_noise(POINTS))


def test_octaves_add_finer_noise_weakened_by_roughness():
    roughness, lacunarity = 0.6, 2.5
    expected = noise.signed_noise(POINTS) + roughness * noise.signed_noise(lacunarity * POINTS)
    got = noise.fbm(POINTS, 1.0, roughness, lacunarity, normalize=False)
    assert np.allclose(got, expected, rtol=0, atol=1e-12)
    normalized = noise.fbm(POINTS, 1.0, roughness, lacunarity, normalize=True)
    assert np.allclose(normalized, 0.5 * expected / (1 + roughness) + 0.5, atol=1e-12)


@pytest.mark.parametrize("normalize", [True, False])
def test_a_fractional_detail_blends_the_two_whole_details(normalize):
    low = noise.fbm(POINTS, 2.0, 0.5, 2.0, normalize)
    high = noise.fbm(POINTS, 3.0, 0.5, 2.0, normalize)
    got = noise.fbm(POINTS, 2.25, 0.5, 2.0, normalize)
    assert np.allclose(got, 0.75 * low + 0.25 * high, atol=1e-12)


def test_detail_is_clamped_to_fifteen_octaves():
    assert np.array_equal(
        noise.fbm(POINTS, 40.0, 0.5, 2.0, True), noise.fbm(POINTS, 15.0, 0.5, 2.0, True)
    )


def test_colour_is_the_factor_then_two_offset_fractals():
    color = noise.noise_texture(POINTS, 2.0, 0.5, 2.0, 0.0, True, color=True)
    factor = noise.noise_texture(POINTS, 2.0, 0.5, 2.0, 0.0, True, color=False)
    assert np.array_equal(color[:, 0], factor)
    offset = noise.seed_offset(3.0)
    assert np.all((offset >= 100.0) & (offset <= 200.0))
    assert np.array_equal(color[:, 1], noise.fbm(POINTS + offset, 2.0, 0.5, 2.0, True))
    assert not np.allclose(color[:, 1], color[:, 2])


def test_distortion_moves_the_point_by_offset_noise():
    moved = POINTS + 0.7 * np.stack(
        [noise.signed_noise(POINTS + noise.seed_offset(float(i))) for i in range(3)], axis=1
    )
    got = noise.noise_texture(POINTS, 1.0, 0.5, 2.0, 0.7, True, color=False)
    assert np.array_equal(got, noise.fbm(moved, 1.0, 0.5, 2.0, True))


def test_the_texture_scales_its_mapped_point_and_greys_its_factor():
    texture = NoiseTexture(scale=3.0, factor=True, coordinates=TextureCoordinates.OBJECT)
    rgb = evaluate(texture, POINTS)
    expected = noise.noise_texture(3.0 * POINTS, 2.0, 0.5, 2.0, 0.0, True, color=False)
    assert np.array_equal(rgb, np.repeat(expected[:, None], 3, axis=1))
    broken = evaluate(texture, np.array([[np.nan, 0.0, 0.0], [np.inf, 1.0, 2.0]]))
    assert np.array_equal(broken, np.zeros((2, 3)))


def test_a_normalized_noise_averages_one_half():
    assert np.allclose(texture_mean(NoiseTexture()), 0.5, atol=0.02)
