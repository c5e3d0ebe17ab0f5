"""Per-hit Mix Shaders: a hit on a row that mixes two rows by a texture shades as both,
weighted 1 - f and f, in closed form on a sun-lit floor; rows of weight 0 cost nothing."""

from __future__ import annotations

import numpy as np
import pytest
import scenes
from scenes import diffuse, emissive, grid_plane, materials, ortho_down, render, settings, sun_light

from engine.tracer.errors import SceneError
from engine.tracer.textures import CheckerTexture, TextureCoordinates

SUN = 3.0
RED, BLUE = (0.8, 0.1, 0.1), (0.1, 0.2, 0.9)


def _floor(mix: dict, *rows: dict, texture=None, sph=None):
    """A floor of material 0 (``mix``) under a sun from above; rows 1.. as given."""
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, 4.0),
        materials(mix, *rows),
        [grid_plane(-2.0, -2.0, 2.0, 2.0)],
        sph=sph,
        lights=[sun_light((0.0, 0.0, -1.0), SUN)],
    )
    sc.textures = [texture or CheckerTexture((1, 1, 1), (0, 0, 0), 1.0, TextureCoordinates.OBJECT)]
    return sc


def test_a_mix_by_a_checker_shows_each_row_in_its_cells():
    """Factor 1 in the checker's white cells (the second row, blue), 0 elsewhere (red)."""
    sc = _floor(
        diffuse((0.5, 0.5, 0.5), mix_texture=0, mix_rows=(1, 2)), diffuse(RED), diffuse(BLUE)
    )
    image, renderer = render(sc, settings(16, 16))
    rgb = image.rgba[..., :3].reshape(-1, 3).astype(np.float64)
    shown = np.unique(np.round(rgb, 4), axis=0)
    expected = np.array(sorted([BLUE, RED])) / np.pi * SUN
    assert shown == pytest.approx(expected, abs=1e-4)
    assert "per-hit shader mixes: 1" in " ".join(renderer.plan.reasons)


def test_a_mix_by_a_grey_factor_is_the_weighted_sum_of_both_rows():
    grey = CheckerTexture((0.3, 0.3, 0.3), (0.3, 0.3, 0.3))
    mix = diffuse((0.5, 0.5, 0.5), mix_texture=0, mix_rows=(1, 2))
    sc = _floor(mix, diffuse(RED), diffuse(BLUE), texture=grey)
    image, _ = render(sc, settings(8, 8))
    want = (0.7 * np.array(RED) + 0.3 * np.array(BLUE)) / np.pi * SUN
    assert image.rgba[..., :3].reshape(-1, 3) == pytest.approx(np.tile(want, (64, 1)))


def test_nested_mixes_weight_every_row_by_the_product_of_their_factors():
    """Row 0 mixes rows 1 and 2 by 0.3; row 2 mixes rows 3 and 4 by 0.3 too."""
    grey = CheckerTexture((0.3, 0.3, 0.3), (0.3, 0.3, 0.3))
    outer = diffuse((0.5,) * 3, mix_texture=0, mix_rows=(1, 2))
    inner = diffuse((0.5,) * 3, mix_texture=0, mix_rows=(3, 4))
    green = (0.1, 0.9, 0.2)
    sc = _floor(outer, diffuse(RED), inner, diffuse(BLUE), diffuse(green), texture=grey)
    image, _ = render(sc, settings(4, 4))
    want = 0.7 * np.array(RED) + 0.3 * (0.7 * np.array(BLUE) + 0.3 * np.array(green))
    assert image.rgba[0, 0, :3] == pytest.approx(want / np.pi * SUN)


def test_a_mixed_rows_emission_and_mirror_follow_its_weight():
    """A glowing row and a mirror row mixed by 0.25: a quarter of the mirror's view (a red
    glowing sphere overhead, seen straight up) plus three quarters of the glow."""
    from engine.tracer.scene import Spheres

    grey = CheckerTexture((0.25,) * 3, (0.25,) * 3)
    mix = diffuse((0.0,) * 3, mix_texture=0, mix_rows=(1, 2))
    sph = Spheres(np.array([[0.0, 0.0, 60.0]]), np.array([50.0]), np.array([3], np.int32))
    sc = _floor(
        mix,
        emissive((0.2, 0.4, 0.6)),
        scenes.mirror(),
        emissive((1.0, 0.0, 0.0)),
        texture=grey,
        sph=sph,
    )
    sc.lights = []
    image, _ = render(sc, settings(4, 4))
    want = 0.75 * np.array((0.2, 0.4, 0.6)) + 0.25 * np.array((1.0, 0.0, 0.0))
    assert image.rgba[1, 1, :3] == pytest.approx(want, rel=1e-5)


def test_a_mix_of_rows_the_table_does_not_have_is_a_scene_error():
    sc = _floor(diffuse((0.5,) * 3, mix_texture=0, mix_rows=(1, 7)), diffuse(RED))
    with pytest.raises(SceneError, match="mixes rows"):
        render(sc, settings(4, 4))
