"""A metal whose base colour is a texture: its reflection (mirror, highlight and the world
light its lobe holds) takes the texture's colour over its mean at each hit, in closed form
on a mirror floor under a white world and on a rough floor under an ambient world."""

from __future__ import annotations

import numpy as np
import pytest
import scenes
from scenes import diffuse, grid_plane, materials, ortho_down, render, settings, sun_light

from engine.tracer.scene import World
from engine.tracer.textures import CheckerTexture, TextureCoordinates

RED, BLUE = (0.9, 0.1, 0.1), (0.1, 0.2, 0.8)
MEAN = tuple((np.array(RED) + np.array(BLUE)) / 2)


def _floor(row: dict, world: World):
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, 4.0),
        materials(row),
        [grid_plane(-2.0, -2.0, 2.0, 2.0)],
        world=world,
    )
    sc.textures = [CheckerTexture(RED, BLUE, 1.0, TextureCoordinates.OBJECT)]
    return sc


def _cells(image) -> np.ndarray:
    """The distinct colours (rounded) the floor shows."""
    rgb = image.rgba[..., :3].reshape(-1, 3).astype(np.float64)
    return np.unique(np.round(rgb, 5), axis=0)


def test_a_textured_metal_mirror_shows_the_world_in_each_cells_colour():
    """mirror F0 = the texture's mean; at a hit it reflects F0 C / mean = C of the white sky."""
    row = diffuse((0.0, 0.0, 0.0), mirror=MEAN, texture=0, glossy_tint_mean=MEAN)
    world = World(background=(1.0, 1.0, 1.0), ambient=(0.0, 0.0, 0.0))
    image, _ = render(_floor(row, world), settings(16, 16))
    assert _cells(image) == pytest.approx(np.array(sorted([BLUE, RED])), abs=1e-5)


def test_a_textured_rough_metal_holds_its_world_light_in_each_cells_colour():
    """The rough lobe's world light, Ka Ia with Ka the lobe's albedo (here the mean), takes
    C / mean: Ka C / mean Ia per cell."""
    row = diffuse((0.0, 0.0, 0.0), ka=MEAN, texture=0, glossy_tint_mean=MEAN)
    world = World(background=(0.0, 0.0, 0.0), ambient=(0.5, 0.5, 0.5))
    image, _ = render(_floor(row, world), settings(16, 16))
    assert _cells(image) == pytest.approx(0.5 * np.array(sorted([BLUE, RED])), abs=1e-5)


def test_without_a_tint_mean_the_texture_tints_only_the_diffuse_part():
    row = diffuse((0.0, 0.0, 0.0), mirror=MEAN, texture=0)
    world = World(background=(1.0, 1.0, 1.0), ambient=(0.0, 0.0, 0.0))
    image, _ = render(_floor(row, world), settings(16, 16))
    assert _cells(image) == pytest.approx(np.array([MEAN]), abs=1e-5)


def test_a_textured_metals_highlight_takes_each_cells_colour():
    """Under a sun straight above, seen head on: the highlight Ks lobe E of a cell is
    Ks C / mean times the same lobe, so two cells' colours stand as their texture colours."""
    row = diffuse((0.0, 0.0, 0.0), ks=MEAN, shininess=10.0, texture=0, glossy_tint_mean=MEAN)
    sc = _floor(row, World(background=(0.0, 0.0, 0.0), ambient=(0.0, 0.0, 0.0)))
    sc.lights = [sun_light((0.0, 0.0, -1.0), 2.0)]
    image, _ = render(sc, settings(16, 16))
    cells = _cells(image)
    assert cells.shape == (2, 3)
    blue, red = (cells[0], cells[1]) if cells[0][2] > cells[1][2] else (cells[1], cells[0])
    np.testing.assert_allclose(red / blue, np.array(RED) / np.array(BLUE), rtol=1e-4)  # 5 digits


def test_a_textured_metal_mirror_rises_from_each_cells_colour_to_white_toward_grazing():
    """Seen at N.V = 0.3: the mirror F0 C / mean plus its rise (1 - mean) S times
    (1 - C) / (1 - mean), Schlick's S = (1 - 0.3)^5: C + (1 - C) S per cell, never above 1."""
    row = diffuse(
        (0.0, 0.0, 0.0),
        mirror=MEAN,
        mirror_rise=tuple(1.0 - np.array(MEAN)),
        texture=0,
        glossy_tint_mean=MEAN,
    )
    world = World(background=(1.0, 1.0, 1.0), ambient=(0.0, 0.0, 0.0))
    sc = _floor(row, world)
    cos = 0.3
    eye = np.array([0.0, -np.sqrt(1.0 - cos * cos), cos]) * 5.0
    sc.camera = scenes.ortho_camera(scenes.look_at(eye, (0.0, 0.0, 0.0)), 1.0)
    image, _ = render(sc, settings(16, 16))
    s = (1.0 - cos) ** 5
    want = np.array(sorted(tuple(np.array(c) + (1.0 - np.array(c)) * s) for c in (BLUE, RED)))
    assert _cells(image) == pytest.approx(want, abs=2e-3)


def test_a_textured_metals_reflectance_is_at_most_one_as_cycles_clamps_it():
    """A checker of 1.5 and 0.1 (mean 0.8) on a smooth metal under a white sky: the bright
    cells mirror 1, the dark ones 0.1."""
    row = diffuse((0.0,) * 3, mirror=(0.8,) * 3, texture=0, glossy_tint_mean=(0.8,) * 3)
    sc = _floor(row, World(background=(1.0, 1.0, 1.0), ambient=(0.0, 0.0, 0.0)))
    sc.textures = [CheckerTexture((1.5,) * 3, (0.1,) * 3, 1.0, TextureCoordinates.OBJECT)]
    image, _ = render(sc, settings(16, 16))
    assert _cells(image) == pytest.approx(np.array([[0.1] * 3, [1.0] * 3]), abs=1e-5)
