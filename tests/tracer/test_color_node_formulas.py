"""Colour nodes' formulas at values where Cycles' result is known in closed form, and
graphs of colour nodes over textures (no bpy; tests/blender/test_color_nodes.py compares
every node with Cycles renders)."""

from __future__ import annotations

import numpy as np
import pytest
import scenes
from scenes import grid_plane, materials, ortho_down, render, settings, sun_light

from engine.tracer import color_nodes
from engine.tracer.color_nodes import ColorNode
from engine.tracer.errors import SceneError
from engine.tracer.textures import (
    CheckerTexture,
    ColorOp,
    CoordinateTexture,
    ImageTexture,
    TextureCoordinates,
    constant_color,
    coordinate_kinds,
    evaluate,
    texture_mean,
)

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
def test_a_ramp_reads_its_table_at_the_value(interpolate, want):
    table = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])
    assert color_nodes.ramp(np.array([0.5]), table, interpolate) == pytest.approx(
        np.full((1, 3), want)
    )


def test_colour_nodes_chain_over_a_texture_at_hits():
    """Invert then gamma over a checker of 0.2 / 0.6, read through the renderer's lookup."""
    checker = CheckerTexture((0.2, 0.2, 0.2), (0.6, 0.6, 0.6), 1.0, TextureCoordinates.OBJECT)
    inverted = ColorOp(ColorNode.INVERT, (1.0, checker))
    squared = ColorOp(ColorNode.GAMMA, (inverted, 2.0))
    coords = np.array([[0.5, 0.5, 0.5], [1.5, 0.5, 0.5]])
    assert evaluate(squared, coords)[:, 0] == pytest.approx(
        (1 - evaluate(checker, coords)[:, 0]) ** 2
    )
    assert coordinate_kinds(squared) == {TextureCoordinates.OBJECT}


CHECKER = CheckerTexture((1, 1, 1), (0, 0, 0))


@pytest.mark.parametrize(
    "op",
    [
        ColorOp(ColorNode.MIX, (0.5, CHECKER, (0, 0, 0)), (1.0, 0.0), blend="HUE"),
        ColorOp(ColorNode.GAMMA, (CHECKER, float("nan"))),
        ColorOp(ColorNode.RAMP, (CHECKER,), (1.0,), table=np.ones((1, 3))),
        ColorOp(ColorNode.CURVES, (1.0, CHECKER), (0.0, 1.0, 0.0), table=np.ones((4, 2))),
        ColorOp(ColorNode.INVERT, (CHECKER,)),
        ColorOp(ColorNode.SEPARATE, (CHECKER,), (0.0,), blend="CMYK"),
        ColorOp(ColorNode.INVERT, (1.0, (0.5, 0.5, 0.5))),
    ],
    ids=[
        "unknown blend",
        "nan input",
        "one-entry ramp",
        "two-channel curves",
        "missing input",
        "unknown mode",
        "no texture",
    ],
)
def test_a_colour_node_that_cannot_be_applied_is_a_scene_error(op):
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, 4.0),
        materials(scenes.diffuse(texture=0)),
        [grid_plane(-1, -1, 1, 1)],
    )
    sc.textures = [op]
    with pytest.raises(SceneError, match="colour node|texture graph"):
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
    checker = CheckerTexture((0.2, 0.2, 0.2), (0.8, 0.8, 0.8))
    above = ColorOp(ColorNode.MATH, (checker, 0.5, 0.0), (0.0,), blend="GREATER_THAN")
    assert texture_mean(above) == pytest.approx(np.full(3, 0.5))
    pixels = np.array([[[0.2] * 3, [0.8] * 3]], np.float32)
    powered = ColorOp(ColorNode.GAMMA, (ImageTexture(pixels), 4.0))
    assert texture_mean(powered) == pytest.approx(np.full(3, (0.2**4 + 0.8**4) / 2), rel=1e-5)


def test_rgb_curves_read_each_channel_from_its_column_and_extrapolate_past_the_ends():
    """A table whose red doubles, green halves, blue is constant 0.3, over x in [0, 1]."""
    x = np.linspace(0.0, 1.0, 257)
    table = np.stack([2.0 * x, 0.5 * x, np.full_like(x, 0.3)], axis=1)
    c = np.array([[0.25, 0.5, 0.9], [1.5, -0.5, 2.0]])
    out = color_nodes.curves(c, 1.0, table, 0.0, 1.0, True)
    assert out == pytest.approx(np.array([[0.5, 0.25, 0.3], [3.0, -0.25, 0.3]]))
    held = color_nodes.curves(c, 1.0, table, 0.0, 1.0, False)
    assert held[1] == pytest.approx([2.0, 0.0, 0.3])
    assert color_nodes.curves(c, 0.25, table, 0.0, 1.0, True)[0] == pytest.approx(
        0.75 * c[0] + 0.25 * np.array([0.5, 0.25, 0.3])
    )


def test_rgb_curves_map_their_x_range_onto_the_table():
    x = np.linspace(-1.0, 3.0, 257)
    table = np.stack([x, x, x], axis=1)  # the identity over x in [-1, 3]
    c = np.array([[-0.5, 0.7, 2.5]])
    assert color_nodes.curves(c, 1.0, table, -1.0, 3.0, False) == pytest.approx(c)


def test_clamp_range_swaps_reversed_bounds_and_min_max_does_not():
    v = np.array([-1.0, 0.5, 2.0])
    assert color_nodes.clamp(v, 0.0, 1.0, "MINMAX") == pytest.approx([0.0, 0.5, 1.0])
    assert color_nodes.clamp(v, 1.0, 0.0, "RANGE") == pytest.approx([0.0, 0.5, 1.0])
    assert color_nodes.clamp(v, 1.0, 0.0, "MINMAX") == pytest.approx([0.0, 0.0, 0.0])


@pytest.mark.parametrize("mode", ["RGB", "HSV", "HSL"])
def test_separate_then_combine_gives_back_the_colour(mode):
    rng = np.random.default_rng(3)
    c = rng.uniform(0.0, 1.0, (64, 3))
    channels = color_nodes.separate(c, mode)
    assert color_nodes.combine(*channels.T, mode) == pytest.approx(c)


def test_hsv_and_hsl_channels_of_known_colours():
    orange = np.array([[1.0, 0.5, 0.0]])
    assert color_nodes.separate(orange, "HSV")[0] == pytest.approx([30 / 360, 1.0, 1.0])
    assert color_nodes.separate(orange, "HSL")[0] == pytest.approx([30 / 360, 1.0, 0.5])
    grey = np.array([[0.4, 0.4, 0.4]])
    assert color_nodes.separate(grey, "HSV")[0] == pytest.approx([0.0, 0.0, 0.4])
    assert color_nodes.separate(grey, "HSL")[0] == pytest.approx([0.0, 0.0, 0.4])


def test_combine_hsv_puts_hues_outside_the_circle_in_cycles_last_sector():
    """Cycles' hsv_to_rgb: hue 1 is red, hue 1.5 and -0.2 fall in the magenta-to-red
    sector's branch (v, p, q) computed from the unwrapped hue."""
    h = np.array([1.0, 1.5, -0.2])
    out = color_nodes.combine(h, 1.0, 1.0, "HSV")
    assert out[0] == pytest.approx([1.0, 0.0, 0.0])
    f = h * 6.0 - np.floor(h * 6.0)
    assert out[1:, 0] == pytest.approx([1.0, 1.0])
    assert out[1:, 1] == pytest.approx([0.0, 0.0])
    assert out[1:, 2] == pytest.approx(1.0 - f[1:])


def test_a_graph_mixes_two_textures_by_a_third_each_at_its_own_coordinates():
    """Checkers on object and generated coordinates mixed by an image on UV: each leaf reads
    the coordinates of its own kind, and the result is the mix formula of the three."""
    object_checker = CheckerTexture((1, 0, 0), (0, 0, 1), 1.0, TextureCoordinates.OBJECT)
    generated = CheckerTexture((0, 1, 0), (0, 0, 0), 1.0, TextureCoordinates.GENERATED)
    ramp_image = ImageTexture(np.array([[[0.0] * 3, [1.0] * 3]], np.float32))
    mixed = ColorOp(ColorNode.MIX, (ramp_image, object_checker, generated), (1.0, 0.0))
    coords = {
        TextureCoordinates.OBJECT: np.array([[0.5, 0.5, 0.5], [1.5, 0.5, 0.5]]),
        TextureCoordinates.GENERATED: np.array([[1.5, 0.5, 0.5], [0.5, 0.5, 0.5]]),
        TextureCoordinates.UV: np.array([[0.25, 0.5, 0.0], [0.75, 0.5, 0.0]]),
    }
    asked = []

    def coords_of(kind):
        asked.append(kind)
        return coords[kind]

    out = evaluate(mixed, coords_of)
    a = evaluate(object_checker, coords[TextureCoordinates.OBJECT])
    b = evaluate(generated, coords[TextureCoordinates.GENERATED])
    t = evaluate(ramp_image, coords[TextureCoordinates.UV]) @ color_nodes.LUMINANCE
    assert out == pytest.approx((1 - t)[:, None] * a + t[:, None] * b)
    assert sorted(asked) == sorted(coords)  # each kind once
    assert coordinate_kinds(mixed) == set(coords)


def test_a_node_feeding_several_inputs_is_evaluated_once():
    calls = []
    checker = CheckerTexture((0.2, 0.2, 0.2), (0.6, 0.6, 0.6))
    squared = ColorOp(ColorNode.MATH, (checker, checker, 0.0), (0.0,), blend="MULTIPLY")
    doubled = ColorOp(ColorNode.MATH, (squared, squared, 0.0), (0.0,), blend="ADD")
    coords = np.array([[0.5, 0.5, 0.5], [1.5, 0.5, 0.5]])

    def coords_of(kind):
        calls.append(kind)
        return coords

    value = evaluate(checker, coords)[:, 0]
    assert evaluate(doubled, coords_of)[:, 0] == pytest.approx(2 * value**2)
    assert len(calls) == 1


def test_the_mean_of_a_graph_of_several_textures_is_taken_over_spread_points():
    """Two checkers of opposite cells multiplied: where one is 1 the other is 0, so the
    product (and its mean) is 0, not the product of the means (0.25)."""
    a = CheckerTexture((1, 1, 1), (0, 0, 0), 4.0)
    b = CheckerTexture((0, 0, 0), (1, 1, 1), 4.0)
    product = ColorOp(ColorNode.MIX, (1.0, a, b), (1.0, 0.0), blend="MULTIPLY")
    assert texture_mean(product) == pytest.approx(np.zeros(3), abs=1e-12)
    summed = ColorOp(ColorNode.MIX, (1.0, a, b), (1.0, 0.0), blend="ADD")
    assert texture_mean(summed) == pytest.approx(np.ones(3))


def test_a_colour_texture_below_zero_shades_black_as_a_clamped_base_colour():
    """0.2 minus 0.5 is -0.3 in every channel: the floor is black, not negative light."""
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, 4.0),
        materials(scenes.diffuse((1.0, 1.0, 1.0), texture=0)),
        [grid_plane(-20, -20, 20, 20)],
        lights=[sun_light((0.0, 0.0, -1.0), 3.0)],
    )
    grey = CheckerTexture((0.2,) * 3, (0.2,) * 3)
    sc.textures = [
        ColorOp(ColorNode.MIX, (1.0, grey, (0.5, 0.5, 0.5)), (1.0, 0.0), blend="SUBTRACT")
    ]
    assert (render(sc, settings(4, 4))[0].rgba[..., :3] == 0.0).all()
    sc.textures = [grey]
    assert render(sc, settings(4, 4))[0].rgba[..., 0] == pytest.approx(0.2 / np.pi * 3.0)


def test_a_constant_colour_input_broadcasts_against_textured_value_inputs():
    """Hue/Saturation of a constant colour with a checker as its Hue: each hit turns the
    constant by its own hue."""
    checker = CheckerTexture((0.2,) * 3, (0.7,) * 3, 1.0, TextureCoordinates.OBJECT)
    op = ColorOp(ColorNode.HUE_SATURATION, (checker, 1.0, 1.0, 1.0, (0.7, 0.2, 0.1)))
    coords = np.array([[0.5, 0.5, 0.5], [1.5, 0.5, 0.5]])
    hues = evaluate(checker, coords)[:, 0]
    color = np.array([[0.7, 0.2, 0.1]])
    want = [color_nodes.hue_saturation(color, h, 1.0, 1.0, 1.0)[0] for h in hues]
    assert evaluate(op, coords) == pytest.approx(np.array(want))
    assert len({tuple(np.round(row, 6)) for row in want}) == 2


def test_a_node_of_constants_gives_its_constant_output():
    multiply = ColorOp(ColorNode.MATH, (0.3, 2.0, 0.0), (0.0,), "MULTIPLY")
    assert constant_color(multiply) == pytest.approx([0.6] * 3)
    red = ColorOp(ColorNode.COMBINE, (0.0, 1.0, 1.0), blend="HSV")
    assert constant_color(red) == pytest.approx([1.0, 0.0, 0.0])
    huge = ColorOp(ColorNode.MATH, (10.0, 1000.0, 0.0), (0.0,), "POWER")
    assert np.isinf(constant_color(huge)).all()  # kept: a node it feeds may compare it
    with pytest.raises(ValueError, match="reads the texture"):
        constant_color(ColorOp(ColorNode.INVERT, (1.0, CHECKER)))


def test_vector_math_follows_cycles_safe_forms():
    a, b = np.array([[1.0, -2.0, 3.0]]), np.array([[0.0, 4.0, -1.5]])
    assert color_nodes.vector_math(a, b, 0, 1, "DIVIDE") == pytest.approx(
        np.array([[0.0, -0.5, -2.0]])
    )
    assert color_nodes.vector_math(a, b, 0, 1, "MODULO") == pytest.approx(
        np.array([[0.0, -2.0, 0.0]])
    )
    assert color_nodes.vector_math(a, b, 0, 1, "SNAP") == pytest.approx(
        np.array([[0.0, -4.0, 3.0]])
    )
    assert color_nodes.vector_math(a, b, 0, 1, "CROSS_PRODUCT") == pytest.approx(np.cross(a, b))
    assert color_nodes.vector_math(a, b, 0, 1, "DOT_PRODUCT") == pytest.approx([-12.5])
    assert color_nodes.vector_math(a, 0, 0, 1, "LENGTH") == pytest.approx([np.sqrt(14.0)])
    zero = np.zeros((1, 3))
    assert color_nodes.vector_math(zero, 0, 0, 1, "NORMALIZE") == pytest.approx(zero)
    assert color_nodes.vector_math(a, 0, 0, 2.5, "SCALE") == pytest.approx(2.5 * a)


def test_mapping_types_turn_scale_and_move_as_cycles_defines_them():
    """A quarter turn about Z takes x to y; Texture undoes Point; Vector ignores Location;
    Normal divides by the scale and normalises; a zero scale divides to 0."""
    v = np.array([[1.0, 0.0, 0.0]])
    turn, move, scale = (0.0, 0.0, np.pi / 2), np.array([1.0, 2.0, 3.0]), np.array([2.0, 1, 1])
    point = color_nodes.mapping(v, move, turn, scale, "POINT")
    assert point == pytest.approx(np.array([[1.0, 4.0, 3.0]]))
    assert color_nodes.mapping(point, move, turn, scale, "TEXTURE") == pytest.approx(v)
    assert color_nodes.mapping(v, move, turn, scale, "VECTOR") == pytest.approx(
        np.array([[0, 2.0, 0]])
    )
    assert color_nodes.mapping(v, move, turn, scale, "NORMAL") == pytest.approx(
        np.array([[0, 1.0, 0]])
    )
    flat = color_nodes.mapping(v, move, turn, np.array([0.0, 1, 1]), "TEXTURE")
    assert np.isfinite(flat).all() and flat[0, 0] == 0.0


def test_a_texture_reads_its_point_from_the_vector_graph_on_its_input():
    """A checker on object coordinates shifted by half a cell through Vector Math reads the
    cells of the shifted points; it reads no generated coordinates of its own."""
    shifted = ColorOp(
        ColorNode.VECTOR_MATH,
        (CoordinateTexture(TextureCoordinates.OBJECT), (0.5, 0.0, 0.0), (0, 0, 0), 1.0),
        blend="ADD",
    )
    checker = CheckerTexture((1, 1, 1), (0, 0, 0), 1.0, vector=shifted)
    plain = CheckerTexture((1, 1, 1), (0, 0, 0), 1.0)
    points = np.array([[0.25, 0.5, 0.5], [0.75, 0.5, 0.5]])
    coords = {TextureCoordinates.OBJECT: points}
    assert evaluate(checker, coords.__getitem__) == pytest.approx(
        evaluate(plain, points + [0.5, 0.0, 0.0])
    )
    assert coordinate_kinds(checker) == {TextureCoordinates.OBJECT}


def test_a_vector_read_by_a_value_input_is_the_mean_of_its_components():
    coordinates = CoordinateTexture(TextureCoordinates.GENERATED)
    doubled = ColorOp(ColorNode.MATH, (coordinates, 2.0, 0.0), (0.0,), "MULTIPLY")
    points = np.array([[0.1, 0.2, 0.9], [0.6, 0.0, 0.0]])
    assert evaluate(doubled, points)[:, 0] == pytest.approx(2.0 * points.mean(axis=1))


def test_the_fresnel_node_gives_the_exact_dielectric_reflectance():
    """IOR 1.5: 0.04 head-on, 0.387704354691473 at 80 degrees; seen from the back the
    relative index inverts (total internal reflection past the critical angle)."""
    normal = np.array([[0.0, 0.0, 1.0]] * 3)
    angles = np.radians([0.0, 80.0, 60.0])
    incoming = np.stack([np.sin(angles), np.zeros(3), np.cos(angles)], axis=1)
    front = color_nodes.fresnel(1.5, normal, incoming, np.zeros(3))
    assert front[:2] == pytest.approx([0.04, 0.387704354691473])
    back = color_nodes.fresnel(1.5, normal, incoming, np.ones(3))
    assert back[0] == pytest.approx(0.04) and back[2] == 1.0  # 60 > 41.8 degrees


def test_layer_weight_facing_bends_the_view_cosine_by_its_blend():
    normal = np.array([[0.0, 0.0, 1.0]])
    incoming = np.array([[0.6, 0.0, 0.8]])
    facing = [
        color_nodes.layer_weight(b, normal, incoming, 0.0, "FACING")[0] for b in (0.25, 0.5, 0.75)
    ]
    assert facing == pytest.approx([1 - 0.8**0.5, 1 - 0.8, 1 - 0.8**2])
    fresnel = color_nodes.layer_weight(0.5, normal, incoming, 0.0, "FRESNEL")[0]
    assert fresnel == pytest.approx(color_nodes.fresnel(2.0, normal, incoming, 0.0)[0])


def _facing(blend: float = 0.5) -> ColorOp:
    """Layer Weight's Facing at the hit's normal and view."""
    return ColorOp(
        ColorNode.LAYER_WEIGHT,
        (
            blend,
            CoordinateTexture(TextureCoordinates.NORMAL),
            CoordinateTexture(TextureCoordinates.INCOMING),
            CoordinateTexture(TextureCoordinates.BACKFACING),
        ),
        blend="FACING",
    )


def test_a_texture_reading_the_view_without_a_hit_frame_is_an_error_not_a_guess():
    from types import SimpleNamespace

    from engine.tracer.texcoords import hit_tint

    facing = _facing()

    geo = SimpleNamespace(triangles=SimpleNamespace(texcoords={}), spheres=None, origin=0.0)
    one = np.zeros(1, np.int64)
    with pytest.raises(ValueError, match="normal|incoming"):
        hit_tint([facing], one, geo, one, one, one - 1, np.zeros(1), np.zeros(1), np.zeros((1, 3)))


def test_the_mean_of_a_view_dependent_texture_is_that_of_a_ball_seen_from_afar():
    """Layer Weight Facing at blend 0.5 is 1 - |N.I|: over a ball's disk, 1 - 2/3."""
    assert texture_mean(_facing()) == pytest.approx(np.full(3, 1.0 / 3.0), abs=0.01)


def _turn(axis, angle: float) -> np.ndarray:
    """The right-handed rotation matrix about unit ``axis`` by ``angle`` (Rodrigues)."""
    a = np.asarray(axis, np.float64) / np.linalg.norm(axis)
    k = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * k @ k


@pytest.mark.parametrize(
    "kind, axis", [("AXIS_ANGLE", (1.0, 2.0, 3.0)), ("X_AXIS", (1, 0, 0)), ("Z_AXIS", (0, 0, 1))]
)
@pytest.mark.parametrize("invert", [False, True])
def test_vector_rotate_turns_about_its_centre_by_the_axis_and_angle(kind, axis, invert):
    v = np.array([[0.3, -0.7, 1.1], [2.0, 0.5, -0.4]])
    center = np.array([0.4, 0.1, -0.2])
    got = color_nodes.vector_rotate(v, center, (1.0, 2.0, 3.0), 0.8, (0, 0, 0), kind, invert)
    turn = _turn(axis, -0.8 if invert else 0.8)
    np.testing.assert_allclose(got, (v - center) @ turn.T + center, atol=1e-12)


def test_vector_rotate_by_euler_angles_turns_as_a_mapping_and_back_when_inverted():
    v = np.array([[0.3, -0.7, 1.1]])
    angles = np.array([0.3, 0.5, 0.9])
    r = _turn((0, 0, 1), 0.9) @ _turn((0, 1, 0), 0.5) @ _turn((1, 0, 0), 0.3)
    turned = color_nodes.vector_rotate(v, 0.0, (0, 0, 1), 0.0, angles, "EULER_XYZ", False)
    np.testing.assert_allclose(turned, v @ r.T, atol=1e-12)
    back = color_nodes.vector_rotate(turned, 0.0, (0, 0, 1), 0.0, angles, "EULER_XYZ", True)
    np.testing.assert_allclose(back, v, atol=1e-12)


def test_vector_rotate_about_a_zero_axis_leaves_the_vector():
    v = np.array([[0.3, -0.7, 1.1]])
    out = color_nodes.vector_rotate(v, 0.5, (0.0, 0.0, 0.0), 1.0, (0, 0, 0), "AXIS_ANGLE", False)
    np.testing.assert_array_equal(out, v)


def test_rgb_to_bw_gives_the_luminance_and_a_float_curve_reads_its_table():
    grey = ColorOp(ColorNode.GREY, ((0.7, 0.2, 0.1),))
    assert constant_color(grey)[0] == pytest.approx(0.2126 * 0.7 + 0.7152 * 0.2 + 0.0722 * 0.1)
    table = np.repeat(np.linspace(0.0, 1.0, 5)[:, None] ** 2, 3, axis=1)  # x^2 at 0, 1/4 ..
    curve = ColorOp(ColorNode.FLOAT_CURVE, (0.5, 0.5), (0.0, 1.0, 0.0), table=table)
    assert constant_color(curve)[0] == pytest.approx(0.5 * 0.5 + 0.5 * 0.25)  # mixed by 1/2


def test_a_blackbody_colour_has_luminance_one_and_holds_beyond_cycles_range():
    """Normalised to luminance 1, then clamped (as Cycles: the coolest, whose blue and green
    were negative, end brighter than 1)."""
    from engine.tracer.blackbody import blackbody

    colors = blackbody(np.array([300.0, 800.0, 2000.0, 6500.0, 12000.0, 40000.0, np.nan]))
    luminance = colors @ color_nodes.LUMINANCE
    np.testing.assert_allclose(luminance[2:6], 1.0, rtol=1e-9)
    assert luminance[1] > 1.0 and (colors >= 0.0).all()
    np.testing.assert_array_equal(colors[0], colors[1])  # below 800 K: 800 K's
    np.testing.assert_array_equal(colors[5], colors[4])  # above 12000 K: 12000 K's
    np.testing.assert_array_equal(colors[6], colors[1])
    assert colors[2][0] > colors[3][0] > colors[4][0]  # cooler is redder
    assert colors[2][2] < colors[3][2] < colors[4][2]
    op = ColorOp(ColorNode.BLACKBODY, (6500.0,))
    np.testing.assert_allclose(constant_color(op), blackbody(6500.0))
