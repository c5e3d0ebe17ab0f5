"""White noise: a hash of the point's float32 bits (Cycles parity, bit for bit of the input,
is in tests/blender/test_object_info.py)."""

from __future__ import annotations

import numpy as np
import pytest

from engine.tracer.white_noise import white_noise


@pytest.mark.parametrize("dimensions", [1, 2, 3, 4])
def test_white_noise_is_uniform_in_the_unit_interval_and_repeatable(dimensions):
    points = np.random.default_rng(4).uniform(-50.0, 50.0, (20000, 3))
    w = np.random.default_rng(5).uniform(-5.0, 5.0, 20000)
    value = white_noise(points, w, dimensions, False)
    assert ((value >= 0.0) & (value <= 1.0)).all()
    assert value.mean() == pytest.approx(0.5, abs=0.01) and value.std() == pytest.approx(
        np.sqrt(1 / 12), abs=0.01
    )
    assert (white_noise(points, w, dimensions, False) == value).all()
    color = white_noise(points, w, dimensions, True)
    assert (color[:, 0] == value).all()  # the colour's red is the value
    assert abs(np.corrcoef(color[:, 1], color[:, 2])[0, 1]) < 0.03


def test_a_point_differing_in_its_last_float32_bit_gets_an_unrelated_value():
    point = np.array([[0.25, 0.5, 0.75]])
    nudged = np.array([[np.nextafter(np.float32(0.25), np.float32(1.0)), 0.5, 0.75]])
    assert white_noise(point, 0.0, 3, False)[0] != white_noise(nudged, 0.0, 3, False)[0]
    same = np.array([[0.25 + 1e-12, 0.5, 0.75]])  # the same float32
    assert white_noise(point, 0.0, 3, False)[0] == white_noise(same, 0.0, 3, False)[0]


def test_only_the_dimensions_read_matter():
    a, b = np.array([[1.0, 2.0, 3.0]]), np.array([[1.0, 2.0, 9.0]])
    assert white_noise(a, 0.0, 2, False) == white_noise(b, 0.0, 2, False)  # z unread in 2D
    assert white_noise(a, 0.0, 3, False) != white_noise(b, 0.0, 3, False)
    assert white_noise(a, 0.5, 1, False) == white_noise(b, 0.5, 1, False)  # 1D: W alone
