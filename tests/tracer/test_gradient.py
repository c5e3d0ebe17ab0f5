"""Blender's Gradient Texture: each kind's ramp at known points, clamped to [0, 1]."""

from __future__ import annotations

import numpy as np
import pytest

from engine.tracer.textures import GradientTexture, evaluate

POINTS = np.array([[0.25, 0.5, 0.0], [-0.5, 0.5, 0.0], [1.5, 0.0, 0.0], [0.0, -0.6, 0.8]])
EXPECTED = {
    "LINEAR": [0.25, 0.0, 1.0, 0.0],
    "QUADRATIC": [0.0625, 0.0, 1.0, 0.0],
    "EASING": [3 * 0.0625 - 2 * 0.015625, 0.0, 1.0, 0.0],
    "DIAGONAL": [0.375, 0.0, 0.75, 0.0],
    "RADIAL": [
        np.arctan2(0.5, 0.25) / (2 * np.pi) + 0.5,
        0.875,
        0.5,
        0.25,
    ],
    "SPHERICAL": [0.999999 - np.sqrt(0.3125), 0.999999 - np.sqrt(0.5), 0.0, 0.0],
    "QUADRATIC_SPHERE": [
        (0.999999 - np.sqrt(0.3125)) ** 2,
        (0.999999 - np.sqrt(0.5)) ** 2,
        0.0,
        0.0,
    ],
}


@pytest.mark.parametrize("kind", EXPECTED)
def test_each_gradient_kind_ramps_as_cycles_formula(kind):
    grey = evaluate(GradientTexture(kind), POINTS)
    assert np.allclose(grey, np.repeat(np.array(EXPECTED[kind])[:, None], 3, axis=1), atol=1e-12)


def test_a_unit_sphere_gets_exactly_zero_and_broken_points_black():
    on_sphere = np.array([[0.6, 0.8, 0.0], [np.nan, 0.0, 0.0]])
    assert not evaluate(GradientTexture("SPHERICAL"), on_sphere).any()
