"""Holdouts (Materials.holdout): what the camera sees of them is clear film, as in Cycles."""

from __future__ import annotations

import numpy as np
import scenes
from scenes import diffuse, glass, grid_plane, materials, mirror, ortho_down, render, settings

from engine.tracer.scene import FresnelMode, World

BACKGROUND = (0.2, 0.4, 0.6)
HOLDOUT = {**diffuse((0.0, 0.0, 0.0)), "holdout": 1.0}


def card_over_floor(card: dict, floor: dict | None = None, **settings_kw):
    """A card 1 m above a floor, under a camera looking down, on an opaque film."""
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, 4.0),
        materials(floor or diffuse((0.5, 0.5, 0.5), ka=(0.5, 0.5, 0.5)), card),
        [grid_plane(-9, -9, 9, 9, material=0), grid_plane(-1, -1, 1, 1, z=1.0, material=1)],
        world=World(background=BACKGROUND, ambient=BACKGROUND),
    )
    return render(sc, settings(8, 8, **settings_kw))


def test_a_holdout_seen_by_the_camera_is_clear_film_even_on_an_opaque_film():
    img, r = card_over_floor(HOLDOUT)
    inside = np.zeros((8, 8), bool)
    inside[2:6, 2:6] = True
    assert (img.rgba[inside] == 0.0).all()
    assert (img.rgba[~inside, 3] == 1.0).all() and (img.rgba[~inside, :3] > 0.0).all()
    assert r.plan.holdouts


def test_half_a_holdout_halves_the_alpha_and_keeps_the_rest_of_the_surface():
    half = {**diffuse((0.4, 0.4, 0.4), ka=(0.4, 0.4, 0.4)), "holdout": 0.5}
    img, _ = card_over_floor(half)
    np.testing.assert_allclose(img.rgba[4, 4, 3], 0.5)
    np.testing.assert_allclose(img.rgba[4, 4, :3], 0.4 * np.array(BACKGROUND), rtol=1e-6)


def test_a_holdout_behind_a_half_clear_card_clears_what_reaches_it():
    """The card passes half of the camera's path on to the holdout below it."""
    card = {**glass(1.0, FresnelMode.CONSTANT, alpha=0.5), "kd": (0.0, 0.0, 0.0)}
    img, _ = card_over_floor(card, HOLDOUT)
    np.testing.assert_allclose(img.rgba[4, 4, 3], 0.5)


def test_a_holdout_seen_in_a_mirror_is_black_and_leaves_the_film_opaque():
    """Only what the camera sees of a holdout clears the film; a mirror shows it black."""
    mats = materials(mirror((1.0, 1.0, 1.0)), HOLDOUT)
    tilt = scenes.rotation((0.0, 1.0, 0.0), np.radians(45.0))
    upright = scenes.translation((3.0, 0.0, 0.0)) @ scenes.rotation((0.0, 1.0, 0.0), np.pi / 2)
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, 1.0),
        mats,
        [
            scenes.moved(grid_plane(-1, -1, 1, 1, material=0), tilt),
            scenes.moved(grid_plane(-9, -9, 9, 9, material=1), upright),
        ],
        world=World(background=BACKGROUND, ambient=(0.0, 0.0, 0.0)),
    )
    img, _ = render(sc, settings(8, 8))
    assert (img.rgba[..., :3] == 0.0).all() and (img.rgba[..., 3] == 1.0).all()


def test_scenes_without_holdouts_plan_none():
    _, r = card_over_floor(diffuse())
    assert not r.plan.holdouts
