"""Colour nodes' formulas at values where Cycles' result is known in closed form, and the
chain of a texture through colour nodes (no bpy; tests/blender/test_color_nodes.py compares
every node with Cycles renders)."""

from __future__ import annotations

import numpy as np
import pytest
import scenes
from scenes import grid_plane, materials, ortho_down, render, settings

from engine.tracer import color_nodes
from engine.tracer.color_nodes import ColorNode
from engine.tracer.errors import SceneError
from engine.tracer.textures import CheckerTexture, ColorOp, TextureCoordinates, evaluate

GREY = np.array([[0.25, 0.5, 0.75]])


def test_mix_blends_at_factor_one_are_the_classic_operators():
    a, b = GREY, np.array([[0.5, 0.5, 0.5]])
    assert color_nodes.mix(a, b, 1.0, "MULTIPLY") == pytest.approx(a * b)
    assert color_nodes.mix(a, b, 1.0, "SCREEN") == pytest.approx(1 - (1 - a) * (1 - b))
    assert color_nodes.mix(a, b, 0.25, "MIX") == pytest.approx(0.75 * a + 0.25 * b)
    overlay = color_nodes.mix(a, b, 1.0, "OVERLAY")
    assert overlay == pytest.approx(np.where(a < 0.5, 2 * a * b, 1 - 2 * (1 - a) * (1 - b)))


def test_divide_by_zero_keeps_the_first_colour():
    out = color_nodes.mix(GREY, np.zeros((1, 3)), 1.0, "DIVIDE")
    assert out == pytest.approx(GREY)


def test_gamma_leaves_non_positive_values_and_powers_the_rest():
    c = np.array([[-0.5, 0.0, 0.25]])
    assert color_nodes.gamma(c, 2.0) == pytest.approx(np.array([[-0.5, 0.0, 0.0625]]))


def test_hue_turns_a_full_circle_back_to_its_colour():
    red = np.array([[0.8, 0.1, 0.1]])
    assert color_nodes.hue_saturation(red, 0.5, 1.0, 1.0, 1.0) == pytest.approx(red)
    turned = color_nodes.hue_saturation(red, 0.5 + 1.0 / 3.0, 1.0, 1.0, 1.0)
    assert turned == pytest.approx(np.array([[0.1, 0.8, 0.1]]))  # a third of a turn: red to green


@pytest.mark.parametrize("interpolate, want", [(True, 0.5), (False, 0.0)])
def test_a_ramp_reads_its_table_at_the_luminance(interpolate, want):
    table = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])
    mid = np.full((1, 3), 0.5)
    assert color_nodes.ramp(mid, table, interpolate) == pytest.approx(np.full((1, 3), want))


def test_colour_nodes_chain_over_a_texture_at_hits():
    """Invert then gamma over a checker of 0.2 / 0.6, read through the renderer's lookup."""
    checker = CheckerTexture((0.2, 0.2, 0.2), (0.6, 0.6, 0.6), 1.0, TextureCoordinates.OBJECT)
    inverted = ColorOp(ColorNode.INVERT, checker, (1.0,))
    squared = ColorOp(ColorNode.GAMMA, inverted, (2.0,))
    coords = np.array([[0.5, 0.5, 0.5], [1.5, 0.5, 0.5]])
    assert evaluate(squared, coords)[:, 0] == pytest.approx(
        (1 - evaluate(checker, coords)[:, 0]) ** 2
    )
    assert squared.coordinates == TextureCoordinates.OBJECT


@pytest.mark.parametrize(
    "op",
    [
        ColorOp(ColorNode.MIX, CheckerTexture((1, 1, 1), (0, 0, 0)), (0.5, 0.0), blend="HUE"),
        ColorOp(ColorNode.GAMMA, CheckerTexture((1, 1, 1), (0, 0, 0)), (float("nan"),)),
        ColorOp(
            ColorNode.RAMP, CheckerTexture((1, 1, 1), (0, 0, 0)), (1.0,), table=np.ones((1, 3))
        ),
    ],
    ids=["unknown blend", "nan parameter", "one-entry ramp"],
)
def test_a_colour_node_that_cannot_be_applied_is_a_scene_error(op):
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, 4.0),
        materials(scenes.diffuse(texture=0)),
        [grid_plane(-1, -1, 1, 1)],
    )
    sc.textures = [op]
    with pytest.raises(SceneError, match="colour node"):
        render(sc, settings(4, 4))


def test_math_is_safe_where_cycles_is():
    a, b = np.array([1.0, -8.0, 4.0]), np.array([0.0, 0.5, 2.0])
    assert color_nodes.math(a, b, 0.0, "DIVIDE") == pytest.approx([0.0, -16.0, 2.0])
    assert color_nodes.math(a, b, 0.0, "POWER") == pytest.approx([1.0, 0.0, 16.0])
    assert color_nodes.math(np.array([-4.0, 9.0]), 0.0, 0.0, "SQRT") == pytest.approx([0, 3])


def test_map_range_maps_linearly_clamps_and_steps():
    v = np.array([0.0, 0.5, 1.5])
    linear = color_nodes.map_range(v, 0.0, 1.0, 10.0, 20.0, 4.0, True, "LINEAR")
    assert linear == pytest.approx([10.0, 15.0, 20.0])
    stepped = color_nodes.map_range(np.array([0.3, 0.6]), 0.0, 1.0, 0.0, 1.0, 4.0, True, "STEPPED")
    assert stepped == pytest.approx([0.25, 0.75])
    flat = color_nodes.map_range(v, 1.0, 1.0, 2.0, 3.0, 4.0, False, "LINEAR")
    assert flat == pytest.approx([2.0, 2.0, 2.0])


def test_a_colour_node_chains_mean_is_the_mean_of_its_output_per_texel():
    """A checker of 0.2 / 0.8 through Greater Than 0.5 is half white (not f of the mean
    0.5, which is 0), and an image through Gamma 4 the mean of the powers."""
    from engine.tracer.textures import ImageTexture, texture_mean

    checker = CheckerTexture((0.2, 0.2, 0.2), (0.8, 0.8, 0.8))
    above = ColorOp(ColorNode.MATH, checker, (0.5, 0.0, 0.0), blend="GREATER_THAN")
    assert texture_mean(above) == pytest.approx(np.full(3, 0.5))
    pixels = np.array([[[0.2] * 3, [0.8] * 3]], np.float32)
    powered = ColorOp(ColorNode.GAMMA, ImageTexture(pixels), (4.0,))
    assert texture_mean(powered) == pytest.approx(np.full(3, (0.2**4 + 0.8**4) / 2), rel=1e-5)
