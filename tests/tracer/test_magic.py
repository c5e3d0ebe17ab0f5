"""Blender's Magic Texture: its three waves and turbulence steps (closed forms)."""

from __future__ import annotations

import numpy as np

from engine.tracer import magic
from engine.tracer.textures import MagicTexture, evaluate

POINTS = np.random.default_rng(9).uniform(-2.0, 2.0, (400, 3))


def test_without_turbulence_the_colour_is_three_waves_of_the_point():
    px, py, pz = POINTS.T
    x, y, z = np.sin(5 * (px + py + pz)), np.cos(5 * (-px + py - pz)), -np.cos(5 * (-px - py + pz))
    expected = 0.5 - np.stack([x, y, z], axis=1) / (2 * 1.5)
    assert np.allclose(magic.magic(POINTS, 0, 1.5), expected, atol=1e-12)
    assert np.allclose(magic.magic(POINTS, 0, 0.0), 0.5 - np.stack([x, y, z], axis=1))


def test_the_first_two_steps_rewrite_y_then_x():
    px, py, pz = POINTS.T
    d = 1.3
    x, y, z = (
        d * np.sin(5 * (px + py + pz)),
        d * np.cos(5 * (-px + py - pz)),
        d * -np.cos(5 * (-px - py + pz)),
    )
    y = -np.cos(x - y + z) * d
    x = np.cos(x - y - z) * d
    expected = 0.5 - np.stack([x, y, z], axis=1) / (2 * d)
    assert np.allclose(magic.magic(POINTS, 2, d), expected, atol=1e-12)


def test_depth_beyond_ten_takes_ten_steps():
    assert np.array_equal(magic.magic(POINTS, 25, 0.9), magic.magic(POINTS, 10, 0.9))


def test_the_factor_is_the_mean_of_the_colour():
    color = evaluate(MagicTexture(scale=0.7), POINTS)
    grey = evaluate(MagicTexture(scale=0.7, factor=True), POINTS)
    assert np.allclose(grey, np.repeat(color.mean(axis=1, keepdims=True), 3, axis=1))
    assert np.allclose(color, magic.magic(0.7 * POINTS, 2, 1.0))
