"""Sample values are pinned to their definition: Lowbias32 hashes and the R2 sequence."""

from __future__ import annotations

import numpy as np
import pytest

from engine.tracer.sampling import hash_uniform, pixel_samples_2d, r2_points, stratified_2d

M32 = 0xFFFFFFFF


def lowbias32(x: int) -> int:
    """Chris Wellons' Lowbias32 on Python integers, the reference for the numpy version."""
    x &= M32
    x ^= x >> 16
    x = (x * 0x7FEB352D) & M32
    x ^= x >> 15
    x = (x * 0x846CA68B) & M32
    x ^= x >> 16
    return x


def reference_uniform(pixel: int, key: int, dimension: int, seed: int) -> float:
    h = lowbias32(pixel + ((seed * 0x9E3779B9) & M32))
    h = lowbias32(h ^ ((key * 0x85EBCA6B) & M32))
    h = lowbias32(h ^ ((dimension * 0xC2B2AE35 + 0x27D4EB2F) & M32))
    return h / 2.0**32


@pytest.mark.parametrize("seed", [0, 1, 12345])
def test_hash_uniform_equals_the_integer_definition(seed):
    rng = np.random.default_rng(seed)
    pixel = rng.integers(0, 2**31, 500)
    key = rng.integers(0, 2**31, 500)
    for dimension in (0, 1, 9, 40):
        got = hash_uniform(pixel.astype(np.uint64), key.astype(np.uint64), dimension, seed)
        want = [reference_uniform(int(p), int(k), dimension, seed) for p, k in zip(pixel, key)]
        np.testing.assert_array_equal(got, want)


def test_pixel_samples_are_the_r2_points_rotated_per_pixel():
    pixel = np.array([0, 7, 123456], np.uint64)
    u, v = pixel_samples_2d(pixel, 2, 6, dimension=0, seed=3)
    r2u, r2v = r2_points(np.arange(2, 6))
    for i, p in enumerate(pixel):
        ru, rv = reference_uniform(int(p), 0, 0, 3), reference_uniform(int(p), 0, 1, 3)
        np.testing.assert_array_equal(u[4 * i : 4 * i + 4], (r2u + ru) % 1.0)
        np.testing.assert_array_equal(v[4 * i : 4 * i + 4], (r2v + rv) % 1.0)


def test_stratified_points_are_sample_major_and_in_the_unit_square():
    pixel = np.arange(50, dtype=np.uint64)
    u, v = stratified_2d(pixel, pixel * np.uint64(3), 16, dimension=8, seed=0)
    assert u.shape == v.shape == (16, 50)
    assert (u >= 0).all() and (u < 1).all() and (v >= 0).all() and (v < 1).all()
    r2u, _ = r2_points(np.arange(16))
    ru = hash_uniform(pixel, pixel * np.uint64(3), 8, 0)
    np.testing.assert_array_equal(u, (r2u[:, None] + ru[None, :]) % 1.0)


def test_sample_dimensions_never_share_a_hash():
    """Filter (pair), lens (pair) and shutter instant (one) each have their own dimensions,
    below the first light's pair: a shared dimension would tie one to another."""
    from engine.tracer.sampling import (
        FILTER_DIMENSION,
        LENS_DIMENSION,
        LIGHT_DIMENSION_BASE,
        TIME_DIMENSION,
    )

    used = [FILTER_DIMENSION, FILTER_DIMENSION + 1, LENS_DIMENSION, LENS_DIMENSION + 1]
    used.append(TIME_DIMENSION)
    assert len(set(used)) == len(used)
    assert max(used) < LIGHT_DIMENSION_BASE
