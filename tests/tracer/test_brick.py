"""Blender's Brick Texture: rows, offsets, squash, mortar bands (closed forms)."""

from __future__ import annotations

import numpy as np

from engine.tracer import brick
from engine.tracer.textures import BrickTexture, evaluate

SETTINGS = {
    "mortar_size": 0.02,
    "mortar_smooth": 0.0,
    "bias": 0.0,
    "brick_width": 0.5,
    "row_height": 0.25,
    "offset": 0.5,
    "offset_frequency": 2,
    "squash": 1.0,
    "squash_frequency": 2,
}


def _at(x, y, **changes):
    p = np.array([[x, y, 0.0]], np.float64)
    tint, mortar = brick.brick(p, **{**SETTINGS, **changes})
    return float(tint[0]), float(mortar[0])


def test_mortar_fills_the_band_along_every_brick_edge():
    # row 1 (0.25 <= y < 0.5) is not offset: its bricks span [0, 0.5), [0.5, 1), ...
    assert _at(0.25, 0.375)[1] == 0.0  # a brick's middle
    assert _at(0.01, 0.375)[1] == 1.0  # within 0.02 of its left edge
    assert _at(0.49, 0.375)[1] == 1.0  # of its right edge
    assert _at(0.25, 0.49)[1] == 1.0  # of its top
    assert _at(0.25, 0.26)[1] == 1.0  # of its bottom
    assert _at(0.25, 0.45)[1] == 0.0


def test_every_offset_frequency_th_row_shifts_by_the_offset():
    # row 0 (0 % 2 == 0) is shifted by half a brick, row 1 is not
    assert _at(0.24, 0.1)[1] == 1.0  # row 0: an edge at x = 0.25
    assert _at(0.24, 0.35)[1] == 0.0  # row 1: the middle of a brick
    tint_left, _ = _at(0.2, 0.1)
    tint_right, _ = _at(0.3, 0.1)
    assert tint_left != tint_right  # two bricks of row 0 meet at 0.25


def test_a_brick_has_one_tint_and_the_bias_raises_it():
    tints = {_at(x, 0.4)[0] for x in np.linspace(0.05, 0.45, 9)}
    assert len(tints) == 1
    (tint,) = tints
    assert _at(0.25, 0.4, bias=0.2)[0] == min(tint + 0.2, 1.0)


def test_smooth_mortar_eases_by_a_smoothstep_over_its_share_of_the_band():
    size, smooth = 0.1, 0.5
    for edge in (0.02, 0.06, 0.09):
        depth = 1.0 - edge / size
        t = depth / smooth
        expected = t * t * (3 - 2 * t) if depth < smooth else 1.0
        got = _at(0.25, 0.5 - edge, mortar_size=size, mortar_smooth=smooth)[1]  # row 1
        assert np.isclose(got, expected, atol=1e-12)


def test_squashed_rows_have_narrower_bricks():
    # rows 0, 2, ... are squashed to 0.25-wide bricks: an edge at x = 0.125 + offset
    assert _at(0.255, 0.1, squash=0.5, offset=0.0)[1] == 1.0
    assert _at(0.255, 0.35, squash=0.5, offset=0.0)[1] == 0.0


def test_the_texture_mixes_bricks_into_the_mortar_colour():
    texture = BrickTexture(color1=(1, 0, 0), color2=(0, 0, 1), mortar=(0, 1, 0), scale=1.0)
    points = np.array([[0.01, 0.375, 0.0], [0.25, 0.375, 0.0]])
    rgb = evaluate(texture, points)
    assert np.allclose(rgb[0], [0, 1, 0])  # mortar
    tint, _ = brick.brick(points[1:], **{**SETTINGS, "mortar_smooth": 0.1})
    assert np.allclose(rgb[1], [1 - tint[0], 0, tint[0]])


def test_bricks_of_no_size_are_all_mortar():
    tint, mortar = brick.brick(np.zeros((3, 3)), **{**SETTINGS, "brick_width": 0.0})
    assert not tint.any() and (mortar == 1.0).all()
