"""Per-hit Mix Shaders: a hit on a row that mixes two rows by a texture shades as both,
weighted 1 - f and f, in closed form on a sun-lit floor; rows of weight 0 cost nothing."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import scenes
from scenes import (
    area_light,
    diffuse,
    emissive,
    grid_plane,
    materials,
    ortho_down,
    render,
    settings,
    sun_light,
)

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


def test_a_shadow_catcher_whose_material_mixes_per_hit_still_catches():
    """The catcher's row mixes two diffuse rows by a checker: the camera sees the
    background where the floor is lit, as for an unmixed catcher."""
    from test_shadow_catcher import BACKGROUND, _catcher_scene, _columns

    red, blue = diffuse(RED), diffuse(BLUE)
    sc = _catcher_scene(extra=(red, blue))
    catcher = sc.materials
    catcher.mix_texture[0], catcher.mix_rows[0] = 0, (2, 3)
    sc.textures = [CheckerTexture((1, 1, 1), (0, 0, 0), 2.0, TextureCoordinates.OBJECT)]
    image, renderer = render(sc, settings(32, 8))
    assert renderer.plan.mixes
    assert _columns(image.rgba)["lit"] == pytest.approx([*BACKGROUND, 1.0], abs=1e-6)


def test_a_holdout_mixed_by_a_checker_clears_the_film_cell_by_cell():
    """A diffuse row and a holdout row mixed by a checker: alpha 1 in one cell kind, 0 in
    the other (not the mean 0.5 everywhere)."""
    holdout = {**diffuse((0.0,) * 3), "holdout": 1.0}
    sc = _floor(diffuse((0.5,) * 3, mix_texture=0, mix_rows=(1, 2)), diffuse(RED), holdout)
    image, _ = render(sc, settings(16, 16))
    assert sorted(np.unique(np.round(image.rgba[..., 3], 6))) == [0.0, 1.0]


def test_mixes_nested_deeper_than_the_limit_shade_as_their_own_row():
    """A chain of four mixes: the fourth level shades as its row's own terms (its mix at
    the factor's mean), so no hit shades more than 2^3 rows."""
    from engine.tracer.scene import MAX_MIX_DEPTH

    grey = CheckerTexture((0.5,) * 3, (0.5,) * 3)
    rows = [diffuse((0.1 * (i + 1),) * 3, mix_texture=0, mix_rows=(i + 1, i + 1)) for i in range(5)]
    rows.append(diffuse(BLUE))
    sc = _floor(*rows, texture=grey)
    image, _ = render(sc, settings(4, 4))
    # rows 0..2 mix into themselves' successors; row MAX_MIX_DEPTH shades as itself
    want = np.array([0.1 * (MAX_MIX_DEPTH + 1)] * 3) / np.pi * SUN
    assert image.rgba[0, 0, :3] == pytest.approx(want)


def test_the_shaders_of_a_mixed_hit_share_its_shadow_rays():
    """Under a sun and an occluding card, a grey factor makes every floor hit shade as two
    rows: they cast the one shadow ray a plain floor casts, and the shadow falls the same
    (the weighted sum of the rows, dark under the card)."""
    grey = CheckerTexture((0.3, 0.3, 0.3), (0.3, 0.3, 0.3))
    card = replace(grid_plane(-0.5, -0.5, 0.5, 0.5, z=1.0, material=3), visible_to_camera=False)
    plain = _floor(diffuse(RED), diffuse(RED), diffuse(BLUE), diffuse((0.5,) * 3), texture=grey)
    mixed = _floor(
        diffuse((0.5,) * 3, mix_texture=0, mix_rows=(1, 2)),
        diffuse(RED),
        diffuse(BLUE),
        diffuse((0.5,) * 3),
        texture=grey,
    )
    for sc in (plain, mixed):
        sc.meshes.append(card)
    (plain_image, plain_renderer), (image, renderer) = (
        render(sc, settings(16, 16)) for sc in (plain, mixed)
    )
    assert renderer.stats.rays["shadow"] == plain_renderer.stats.rays["shadow"]
    rgb = image.rgba[..., :3].reshape(16, 16, 3).astype(np.float64)
    want = (0.7 * np.array(RED) + 0.3 * np.array(BLUE)) / np.pi * SUN
    assert rgb[0, 0] == pytest.approx(want)
    shadowed = plain_image.rgba[..., 0] < 0.5 * plain_image.rgba[..., 0].max()
    assert shadowed.sum() > 10
    np.testing.assert_array_equal(rgb[..., 0] < 0.5 * rgb[..., 0].max(), shadowed)


@pytest.mark.parametrize("tile", [64, 16])
def test_a_mixed_hit_shares_its_shadow_rays_in_shading_runs_of_any_tile(tile):
    """Sixteen shadow samples of a square light per hit: the hits of a 64 x 64 image shade
    in several runs; the rows of one hit stay in one run, so a mixed floor casts the plain
    floor's shadow rays whatever the tile size."""
    grey = CheckerTexture((0.3, 0.3, 0.3), (0.3, 0.3, 0.3))
    lamp = area_light((0.0, 0.0, 3.0), (0.0, 0.0, -1.0), 100.0, "SQUARE", 1.0)
    rows = (diffuse(RED), diffuse(BLUE))
    plain = _floor(diffuse(RED), *rows, texture=grey)
    mixed = _floor(diffuse((0.5,) * 3, mix_texture=0, mix_rows=(1, 2)), *rows, texture=grey)
    counts = []
    for sc in (plain, mixed):
        sc.lights = [lamp]
        _, renderer = render(sc, settings(64, 64, tile_size=tile, shadow_samples=16))
        counts.append(renderer.stats.rays["shadow"])
    assert counts[0] == counts[1] > 64 * 64 * 16 // 2
