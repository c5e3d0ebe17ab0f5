"""Bump maps against closed forms: a height rising linearly along u tilts a plane's shading
normal by atan(d dH/dx), as Cycles' Bump node bends it (tests/blender/test_bump_maps.py
compares with Cycles renders)."""

from __future__ import annotations

import numpy as np
import pytest
import scenes
from scenes import diffuse, materials, ortho_down, render, settings, sun_light
from test_textures import HALF, uv_plane

from engine.tracer.textures import Extension, ImageTexture, Interpolation

SIZE, SCALE, SUN = 16, 2.0, 2.0  # the camera sees [-1, 1]^2 of the 4 m plane


def ramp() -> ImageTexture:
    """Two texels, 0 and 1, Linear: H = 2 u - 1/2 between the texel centres (u 1/4 to 3/4)."""
    pixels = np.array([[[0.0] * 3, [1.0] * 3]], np.float32)
    return ImageTexture(pixels, Interpolation.LINEAR, Extension.EXTEND)


def render_bumped(strength: float, distance: float, sun_direction=(0.0, 0.0, -1.0)):
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, SCALE),
        materials(diffuse(bump_texture=0, bump_strength=strength, bump_distance=distance)),
        [uv_plane()],
        lights=[sun_light(sun_direction, SUN)],
    )
    sc.textures = [ramp()]
    img, renderer = render(sc, settings(SIZE, SIZE))
    return img.rgba[..., 0].astype(np.float64), renderer


@pytest.mark.parametrize("distance", [0.5, 2.0, -1.0])
def test_a_linear_height_tilts_the_normal_by_its_slope(distance):
    """dH/dx = 2 / (2 HALF): N' = unit(-d dH/dx, 0, 1); under a sun from straight above
    Lambert gives cos = 1 / sqrt(1 + (d dH/dx)^2)."""
    got, renderer = render_bumped(1.0, distance)
    slope = distance * 2.0 / (2.0 * HALF)
    want = 0.5 / np.pi * SUN / np.sqrt(1.0 + slope * slope)
    np.testing.assert_allclose(got, want, rtol=1e-4)
    assert "normal maps: on, 1 material(s)" in renderer.plan.summary()


def test_the_tilt_faces_down_the_slope_and_inverting_turns_it():
    """A sun from +x lights the side of a bump whose normal leans toward +x: with distance
    d > 0 the height rising along +x leans the normal toward -x (darker), inverted brighter."""
    light = (-np.sin(0.6), 0.0, -np.cos(0.6))  # travelling toward -x: light comes from +x
    flat, _ = render_bumped(0.0, 1.0, light)
    raised, _ = render_bumped(1.0, 1.0, light)
    inverted, _ = render_bumped(1.0, -1.0, light)
    assert (raised < flat).all() and (inverted > flat).all()


def test_half_strength_blends_the_bent_and_the_plain_normal():
    slope = 2.0 / (2.0 * HALF)
    bent = np.array([-slope, 0.0, 1.0]) / np.hypot(slope, 1.0)
    half = 0.5 * bent + 0.5 * np.array([0.0, 0.0, 1.0])
    got, _ = render_bumped(0.5, 1.0)
    np.testing.assert_allclose(got, 0.5 / np.pi * SUN * half[2] / np.linalg.norm(half), rtol=1e-4)
