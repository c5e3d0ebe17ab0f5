"""Blender's Wave Texture: bands and rings of phase, profiles, distortion (closed forms)."""

from __future__ import annotations

import numpy as np
import pytest

from engine.tracer import noise
from engine.tracer.textures import WaveTexture, evaluate

POINTS = np.random.default_rng(4).uniform(-3.0, 3.0, (500, 3))
NUDGED = (POINTS + noise.WAVE_NUDGE) * (1.0 - noise.WAVE_NUDGE)


def _wave(kind, direction, profile, phase=0.0, distortion=0.0):
    return noise.wave(POINTS, kind, direction, profile, phase, distortion, 2.0, 1.0, 0.5)


@pytest.mark.parametrize(("direction", "phase"), [("X", 0.0), ("Y", 0.3), ("Z", -1.0)])
def test_sine_bands_follow_their_axis(direction, phase):
    axis = "XYZ".index(direction)
    expected = 0.5 - 0.5 * np.cos(20.0 * NUDGED[:, axis] + phase)
    assert np.allclose(_wave("BANDS", direction, "SIN", phase), expected, atol=1e-12)


def test_diagonal_saw_bands_wrap_every_two_pi():
    n = 10.0 * NUDGED.sum(axis=1) / (2.0 * np.pi)
    assert np.allclose(_wave("BANDS", "DIAGONAL", "SAW"), n - np.floor(n), atol=1e-9)


@pytest.mark.parametrize(("direction", "kept"), [("Z", [1, 1, 0]), ("SPHERICAL", [1, 1, 1])])
def test_triangle_rings_grow_with_distance_from_their_axis(direction, kept):
    n = 20.0 * np.linalg.norm(NUDGED * kept, axis=1) / (2.0 * np.pi)
    expected = 2.0 * np.abs(n - np.floor(n + 0.5))
    assert np.allclose(_wave("RINGS", direction, "TRI"), expected, atol=1e-9)


def test_distortion_adds_a_centred_fractal_to_the_phase():
    turbulence = noise.fbm(NUDGED, 2.0, 0.5, 2.0, normalize=True)
    n = 20.0 * NUDGED[:, 0] + 1.5 * (2.0 * turbulence - 1.0)
    assert np.allclose(_wave("BANDS", "X", "SIN", 0.0, 1.5), 0.5 - 0.5 * np.cos(n), atol=1e-12)


def test_the_texture_scales_its_point_and_is_grey():
    texture = WaveTexture(scale=0.4, profile="SAW")
    grey = evaluate(texture, POINTS)
    expected = noise.wave(0.4 * POINTS, "BANDS", "X", "SAW", 0.0, 0.0, 2.0, 1.0, 0.5)
    assert np.array_equal(grey, np.repeat(expected[:, None], 3, axis=1))
    assert not evaluate(texture, np.array([[np.inf, 0.0, 0.0]])).any()


def test_distortion_detail_is_not_clamped_and_no_octave_is_black():
    many = noise.wave(POINTS, "BANDS", "X", "SIN", 0.0, 2.0, 20.0, 1.0, 1.0)
    fifteen = noise.wave(POINTS, "BANDS", "X", "SIN", 0.0, 2.0, 15.0, 1.0, 1.0)
    assert not np.allclose(many, fifteen)  # Detail 20 takes 21 octaves (Noise's stop at 15)
    texture = WaveTexture(scale=1.0, distortion=2.0, detail=-1.0)
    assert not evaluate(texture, POINTS).any()  # Cycles: NaN, shown black
