"""Alpha masks (cut-outs) against closed forms: a material's ``alpha_texture`` scales its
opacity at each hit, for camera and shadow rays alike.

A 4 m card at z = 1 over a floor, seen from straight above; its mask is a checker of 1 m
cells in object coordinates (1 in Color1's cells, 0 in the others), so every pixel centre
lies well inside a cell.
"""

from __future__ import annotations

import numpy as np
import pytest
import scenes
from scenes import (
    BLACK,
    diffuse,
    emissive,
    grid_plane,
    materials,
    ortho_down,
    ortho_pixel_offsets,
    render,
    settings,
    sun_light,
)
from test_textures import checker_reference

from engine.tracer.scene import FresnelMode
from engine.tracer.textures import CheckerTexture, ImageTexture, TextureCoordinates

SIZE, SCALE = 16, 4.0
RED, GREEN = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)
WHITE = (1.0, 1.0, 1.0)
SUN = 3.0
# the card's clear part passes straight through (ior 1, no Fresnel), as a cut-out does
CUT_OUT = {"alpha_texture": 0, "ior": 1.0, "fresnel": int(FresnelMode.CONSTANT)}


def checker_mask() -> CheckerTexture:
    return CheckerTexture(WHITE, BLACK, 1.0, TextureCoordinates.OBJECT)


def opaque_cells() -> np.ndarray:
    """(h, w) bool: pixels whose centre sees an opaque cell of the card."""
    x, y = ortho_pixel_offsets(SIZE, SIZE, SCALE)
    p = np.stack([x, y, np.ones_like(x)], axis=-1)
    return checker_reference(p, 1.0, WHITE, BLACK)[..., 0] > 0.5


def card_scene(card: dict, floor: dict, mask, lights=(), card_seen=True):
    card_mesh = grid_plane(-2, -2, 2, 2, z=1.0, material=1, name="card")
    card_mesh.visible_to_camera = card_seen
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, SCALE),
        materials(floor, {**card, **CUT_OUT}),
        [grid_plane(-20, -20, 20, 20, material=0), card_mesh],
        lights=list(lights),
    )
    sc.textures = [mask]
    img, renderer = render(sc, settings(SIZE, SIZE, max_depth=4))
    return img.rgba[..., :3].astype(np.float64), renderer


def test_a_masked_card_shows_its_surface_in_opaque_cells_and_the_floor_in_clear_ones():
    got, _ = card_scene(emissive(RED), emissive(GREEN), checker_mask())
    opaque = opaque_cells()
    assert 0 < opaque.sum() < opaque.size
    np.testing.assert_array_equal(got[opaque], np.broadcast_to(RED, (opaque.sum(), 3)))
    np.testing.assert_array_equal(got[~opaque], np.broadcast_to(GREEN, ((~opaque).sum(), 3)))


def test_a_masked_card_shadows_only_under_its_opaque_cells():
    """The card is hidden from the camera; the sun straight above lights the floor through
    its clear cells only."""
    got, _ = card_scene(
        diffuse(), diffuse(), checker_mask(), [sun_light((0, 0, -1), SUN)], card_seen=False
    )
    opaque = opaque_cells()
    lit = 0.5 / np.pi * SUN
    np.testing.assert_allclose(got[~opaque], lit, rtol=1e-6)
    np.testing.assert_array_equal(got[opaque], 0.0)


def test_a_partial_mask_mixes_the_surface_with_what_lies_behind():
    """A uniform mask of 0.25: a quarter of the card's light, three quarters of the
    floor's, and three quarters of the sun reaching the floor."""
    quarter = ImageTexture(np.full((1, 1, 3), 0.25, np.float32))
    got, _ = card_scene(emissive(RED), emissive(GREEN), quarter)
    np.testing.assert_allclose(got, np.broadcast_to((0.25, 0.75, 0.0), got.shape), rtol=1e-6)
    shadowed, _ = card_scene(
        diffuse(), diffuse(), quarter, [sun_light((0, 0, -1), SUN)], card_seen=False
    )
    np.testing.assert_allclose(shadowed, 0.75 * 0.5 / np.pi * SUN, rtol=1e-6)


def test_clear_texels_cost_no_light_samples_and_opaque_ones_no_continuation():
    """Only rays through clear cells continue (one refraction ray each), and only the
    card's opaque cells and the floor seen through the clear ones sample the sun."""
    _, renderer = card_scene(diffuse(), diffuse(), checker_mask(), [sun_light((0, 0, -1), SUN)])
    clear = int((~opaque_cells()).sum())
    assert renderer.stats.rays["refraction"] == clear
    # the card's opaque points, the floor's points seen through the clear cells, and those
    # floor points' shadow rays once more after crossing the card's clear cells
    assert renderer.stats.rays["shadow"] == (SIZE * SIZE - clear) + 2 * clear
    assert renderer.plan.alpha_masks
    assert "alpha masks: on, 1 material(s) cut out by a texture" in renderer.plan.summary()


@pytest.mark.parametrize("masked", [True, False])
def test_the_plan_looks_masks_up_only_when_a_material_has_one(masked):
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, SCALE),
        materials(diffuse(alpha_texture=0 if masked else -1)),
        [grid_plane(-2, -2, 2, 2)],
    )
    sc.textures = [checker_mask()]
    _, renderer = render(sc, settings(4, 4))
    assert renderer.plan.alpha_masks == masked
    assert ("alpha masks: off" in renderer.plan.summary()) != masked


def test_the_depth_pass_sees_through_clear_cells_to_the_floor():
    """As Cycles' pass alpha threshold: the card's depth (4 m from the camera at 5 m) in
    opaque cells, the floor's (5 m) through clear ones."""
    card_mesh = grid_plane(-2, -2, 2, 2, z=1.0, material=1, name="card")
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, SCALE),
        materials(diffuse(), {**diffuse(), **CUT_OUT}),
        [grid_plane(-20, -20, 20, 20, material=0), card_mesh],
        lights=[sun_light((0, 0, -1), SUN)],
    )
    sc.textures = [checker_mask()]
    img, _ = render(sc, settings(SIZE, SIZE, max_depth=4))
    opaque = opaque_cells()
    np.testing.assert_allclose(img.depth[opaque], 4.0, rtol=1e-6)
    np.testing.assert_allclose(img.depth[~opaque], 5.0, rtol=1e-6)


def test_cut_outs_stay_clear_at_max_depth_zero():
    """Rays pass cut-outs beyond Max Depth (as Cycles counts transparent bounces apart)."""
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, SCALE),
        materials(emissive(GREEN), {**emissive(RED), **CUT_OUT}),
        [grid_plane(-20, -20, 20, 20, material=0), grid_plane(-2, -2, 2, 2, 1.0, material=1)],
    )
    sc.textures = [checker_mask()]
    img, _ = render(sc, settings(SIZE, SIZE, max_depth=0))
    clear = ~opaque_cells()
    np.testing.assert_array_equal(img.rgba[clear][:, :3], np.broadcast_to(GREEN, (clear.sum(), 3)))


@pytest.mark.parametrize("alpha, seen_depth", [(0.25, 5.0), (0.75, 4.0)])
def test_the_passes_look_through_a_mostly_clear_cut_out_without_a_mask(alpha, seen_depth):
    """Cycles' pass alpha threshold (0.5) holds for any straight-through transparency."""
    card = {**diffuse(), "alpha": alpha, "ior": 1.0, "fresnel": int(FresnelMode.CONSTANT)}
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, SCALE),
        materials(diffuse(), card),
        [grid_plane(-20, -20, 20, 20, material=0), grid_plane(-3, -3, 3, 3, 1.0, material=1)],
        lights=[sun_light((0, 0, -1), SUN)],
    )
    img, _ = render(sc, settings(8, 8, max_depth=4))
    np.testing.assert_allclose(img.depth, seen_depth, rtol=1e-6)


def test_a_masked_analytic_sphere_casts_a_partial_shadow():
    """A uniform 0.25 mask on a sphere: a shadow ray crosses it twice, 0.75^2 of the sun."""
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, 0.2),
        materials(diffuse(), {**diffuse(), **CUT_OUT}),
        [grid_plane(-20, -20, 20, 20, material=0)],
        scenes.spheres([(0.0, 0.0, 2.0)], [0.5], [1]),
        lights=[sun_light((0, 0, -1), SUN)],
    )
    sc.spheres.visible_to_camera = np.zeros(1, bool)
    sc.textures = [ImageTexture(np.full((1, 1, 3), 0.25, np.float32))]
    img, _ = render(sc, settings(4, 4))
    np.testing.assert_allclose(img.rgba[..., :3], 0.75**2 * 0.5 / np.pi * SUN, rtol=1e-5)


def test_what_the_camera_does_not_see_stays_unseen_through_a_cut_out():
    """An emitter hidden from the camera below a half-transparent card: the rays passing the
    card are still the camera's (as in Cycles), so they miss it and see the world."""
    card = {**diffuse(BLACK), "alpha": 0.5, "ior": 1.0, "fresnel": int(FresnelMode.CONSTANT)}
    marker = grid_plane(-2.0, -2.0, 2.0, 2.0, z=0.0, material=1, name="marker")
    marker.visible_to_camera = False
    world = scenes.World(background=(0.2, 0.2, 0.2), ambient=BLACK)
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, 2.0),
        materials(card, emissive((5.0, 5.0, 5.0))),
        [grid_plane(-2.0, -2.0, 2.0, 2.0, z=1.0, material=0, name="card"), marker],
        world=world,
    )
    image, _ = render(sc, settings(4, 4))
    assert image.rgba[..., :3] == pytest.approx(np.full((4, 4, 3), 0.5 * 0.2), abs=1e-6)
