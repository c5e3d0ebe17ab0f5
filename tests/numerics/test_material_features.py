"""This session's per-hit material features at their hard cases: bumps on microscopic and
huge triangles, black and over-bright glass tints, masks exactly 0 and 1, colour nodes fed
values that make their formulas singular. Every render is checked for NaN and Inf."""

from __future__ import annotations

import numpy as np
import pytest
import scenes
from numerics_support import render_checked
from scenes import box_mesh, diffuse, glass, grid_plane, materials, ortho_down, settings, sun_light

from engine.tracer.color_nodes import ColorNode
from engine.tracer.scene import FresnelMode
from engine.tracer.textures import CheckerTexture, ColorOp, ImageTexture, TextureCoordinates

SUN = 3.0


@pytest.mark.parametrize("size", [1e-6, 1.0, 1e4])
def test_a_bump_on_tiny_and_huge_triangles_stays_finite_and_matches_across_scales(size):
    """A checker of heights (zero gradient inside its cells) on planes of 1 um to 10 km,
    seen whole: the shading stays the flat value inside cells at every scale."""
    height = ColorOp(ColorNode.GAMMA, (CheckerTexture((0.2,) * 3, (0.8,) * 3, 4.0), 2.0))
    floor = diffuse(bump_texture=0, bump_distance=0.1)
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0 * size, 2.0 * size, clip_start=0.1 * size, clip_end=10 * size),
        materials(floor),
        [grid_plane(-size, -size, size, size, cells=2)],
        lights=[sun_light((0.0, 0.0, -1.0), SUN)],
    )
    sc.textures = [height]
    img, renderer = render_checked(sc, settings(16, 16))
    assert renderer.plan.normal_maps
    flat = 0.5 / np.pi * SUN
    assert np.mean(np.isclose(img.rgba[..., 0], flat, rtol=1e-5)) > 0.75


@pytest.mark.parametrize("tint", [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (4.0, 4.0, 4.0)])
def test_black_single_channel_and_over_bright_glass_tints_stay_finite(tint):
    """A black tint passes nothing, a red one only red; an over-bright tint (allowed in the
    table, clamped by the sync for the Principled glass) amplifies but stays finite."""
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, 4.0),
        materials(diffuse(), {**glass(1.5, FresnelMode.EXACT), "transmission": tint}),
        [grid_plane(-20, -20, 20, 20), box_mesh((-1, -1, 1), (1, 1, 1.5), material=1)],
        lights=[sun_light((0.0, 0.0, -1.0), SUN)],
    )
    img, _ = render_checked(sc, settings(8, 8, max_depth=8))
    centre = img.rgba[4, 4, :3]
    if not any(tint):
        assert (centre < 1e-3).all()  # only the 4 % Fresnel reflection of a black world
    if tint == (1.0, 0.0, 0.0):
        assert centre[1] == 0.0 and centre[2] == 0.0 and centre[0] > 0.0


@pytest.mark.parametrize("value", [0.0, 1.0])
def test_masks_of_exactly_zero_and_one_are_clear_and_opaque(value):
    mask = ImageTexture(np.full((1, 1, 3), value, np.float32))
    card = {**diffuse(), "alpha_texture": 0, "ior": 1.0, "fresnel": int(FresnelMode.CONSTANT)}
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, 4.0),
        materials(diffuse((0.2, 0.2, 0.2)), card),
        [grid_plane(-20, -20, 20, 20, material=0), grid_plane(-3, -3, 3, 3, 1.0, material=1)],
        lights=[sun_light((0.0, 0.0, -1.0), SUN)],
    )
    sc.textures = [mask]
    img, _ = render_checked(sc, settings(8, 8))
    albedo = 0.5 if value == 1.0 else 0.2  # the opaque card, or the floor through it, unshadowed
    np.testing.assert_allclose(img.rgba[..., 0], albedo / np.pi * SUN, rtol=1e-5)


def _cells(color1, color2) -> CheckerTexture:
    return CheckerTexture(color1, color2, 2.0, TextureCoordinates.OBJECT)


@pytest.mark.parametrize(
    "op",
    [
        ColorOp(
            ColorNode.MATH, (0.0, _cells((0, 0, 0), (-1, -1, -1)), 0.0), (0.0,), blend="DIVIDE"
        ),
        ColorOp(ColorNode.MATH, (_cells((-2,) * 3, (0,) * 3), 0.5, 0.0), (0.0,), blend="POWER"),
        ColorOp(ColorNode.MATH, (_cells((-4,) * 3, (0,) * 3), 0.0, 0.0), (0.0,), blend="SQRT"),
        ColorOp(
            ColorNode.MAP_RANGE,
            (_cells((0.5,) * 3, (2,) * 3), 1.0, 1.0, 0.0, 1.0, 0.0),
            (0.0,),
            blend="STEPPED",
        ),
        ColorOp(ColorNode.HUE_SATURATION, (0.5, 1.0, 1.0, 1.0, _cells((0,) * 3, (1e30,) * 3))),
        ColorOp(ColorNode.GAMMA, (_cells((0,) * 3, (-1,) * 3), -2.0)),
        ColorOp(ColorNode.GAMMA, (_cells((0,) * 3, (1e30,) * 3), _cells((0,) * 3, (40,) * 3))),
        ColorOp(
            ColorNode.CURVES,
            (1.0, _cells((-1e30,) * 3, (1e30,) * 3)),
            (0.0, 1.0, 1.0),
            table=np.linspace(0.0, 1.0, 257)[:, None] * np.ones(3),
        ),
        ColorOp(ColorNode.COMBINE, (_cells((1e30,) * 3, (-1e30,) * 3), 1.0, 1.0), blend="HSV"),
        ColorOp(ColorNode.SEPARATE, (_cells((0,) * 3, (1e-300,) * 3),), (1.0,), blend="HSL"),
    ],
    ids=[
        "divide by zero",
        "negative power",
        "negative root",
        "zero-width map",
        "huge hue",
        "negative gamma",
        "textured huge exponent",
        "curves far outside their range",
        "huge hue combined",
        "tiny colours separated",
    ],
)
def test_colour_nodes_at_their_singular_inputs_give_finite_colours(op):
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, 4.0),
        materials(diffuse(texture=0)),
        [grid_plane(-20, -20, 20, 20)],
        lights=[sun_light((0.0, 0.0, -1.0), SUN)],
    )
    sc.textures = [op]
    render_checked(sc, settings(8, 8))
