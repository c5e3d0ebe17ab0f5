"""The Ambient Occlusion pass (aovs "ao"): the share of the cosine-weighted hemisphere that
nothing hides within the world's AO distance, against the form factor of a square card."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scenes

from engine.tracer.scene import World


def _unhidden_below_square(half: float, height: float) -> float:
    """1 - the form factor from a point to a parallel square of half-side ``half`` centred
    ``height`` above it (four corner rectangles, Hottel's formula)."""
    x = y = half / height
    corner = (
        x / math.sqrt(1 + x * x) * math.atan(y / math.sqrt(1 + x * x))
        + y / math.sqrt(1 + y * y) * math.atan(x / math.sqrt(1 + y * y))
    ) / (2.0 * math.pi)
    return 1.0 - 4.0 * corner


def _floor_under_card(distance: float, samples: int, lights=()):
    floor = scenes.grid_plane(-4.0, -4.0, 4.0, 4.0, material=0, name="floor")
    card = scenes.grid_plane(-1.0, -1.0, 1.0, 1.0, z=1.0, material=0, name="card")
    card.visible_to_camera = False
    sc = scenes.scene(
        scenes.ortho_down((0.0, 0.0), 5.0, 0.02),
        scenes.materials(scenes.diffuse()),
        [floor, card],
        lights=list(lights),
        world=World(background=(0.0, 0.0, 0.0), ambient=(0.0, 0.0, 0.0), ao_distance=distance),
    )
    settings = scenes.settings(2, 2, samples=samples, passes=("ao",))
    return scenes.render(sc, settings)


@pytest.mark.parametrize("lights", [(), (scenes.sun_light((0.0, 0.0, -1.0), 1.0),)])
def test_the_pass_is_the_unhidden_share_of_the_hemisphere(lights):
    """Under the middle of a 2 m card 1 m up: 1 - F = 0.4459 (Cycles 5.3: 0.449), with or
    without a light casting shadows, at 1024 samples within 3 %."""
    image, renderer = _floor_under_card(10.0, 1024, lights)
    ao = image.aovs["ao"]
    assert ao[..., 0] == pytest.approx(np.full((2, 2), _unhidden_below_square(1.0, 1.0)), rel=0.03)
    assert (ao[..., 0] == ao[..., 1]).all() and (ao[..., 1] == ao[..., 2]).all()  # grey
    assert renderer.stats.rays["shadow"] >= 1024 * 4  # one occlusion ray per sample


def test_nothing_beyond_the_distance_occludes_and_the_world_is_black():
    image, _ = _floor_under_card(0.5, 16)
    assert image.aovs["ao"] == pytest.approx(np.ones((2, 2, 3)))
    sky = scenes.scene(
        scenes.ortho_down((0.0, 0.0), 5.0, 1.0),
        scenes.materials(scenes.diffuse()),
        [],
        world=World(background=(1.0, 1.0, 1.0), ambient=(0.0, 0.0, 0.0)),
    )
    image, _ = scenes.render(sky, scenes.settings(2, 2, passes=("ao",)))
    assert (image.aovs["ao"] == 0.0).all()


def test_without_the_pass_no_occlusion_ray_is_cast():
    floor = scenes.grid_plane(-4.0, -4.0, 4.0, 4.0, material=0, name="floor")
    sc = scenes.scene(
        scenes.ortho_down((0.0, 0.0), 5.0, 1.0), scenes.materials(scenes.diffuse()), [floor]
    )
    _, renderer = scenes.render(sc, scenes.settings(4, 4, samples=4))
    assert renderer.stats.rays["shadow"] == 0


def test_behind_a_cut_out_the_pass_blends_both_surfaces_by_its_opacity():
    """A half-transparent veil (casting no shadow) over the floor under the card: half the
    veil's own 1 and half the floor's 1 - F, as Cycles blends along the camera's path."""
    from engine.tracer.scene import FresnelMode

    floor = scenes.grid_plane(-4.0, -4.0, 4.0, 4.0, material=0, name="floor")
    card = scenes.grid_plane(-1.0, -1.0, 1.0, 1.0, z=1.0, material=0, name="card")
    card.visible_to_camera = False
    veil = scenes.grid_plane(-4.0, -4.0, 4.0, 4.0, z=3.0, material=1, name="veil")
    veil.casts_shadows = False
    half = {**scenes.diffuse(), "alpha": 0.5, "ior": 1.0, "fresnel": int(FresnelMode.CONSTANT)}
    sc = scenes.scene(
        scenes.ortho_down((0.0, 0.0), 5.0, 0.02),
        scenes.materials(scenes.diffuse(), half),
        [floor, card, veil],
        world=World(background=(0.0, 0.0, 0.0), ambient=(0.0, 0.0, 0.0)),
    )
    image, _ = scenes.render(sc, scenes.settings(2, 2, samples=1024, passes=("ao",)))
    expected = 0.5 * 1.0 + 0.5 * _unhidden_below_square(1.0, 1.0)
    assert image.aovs["ao"][..., 0] == pytest.approx(np.full((2, 2), expected), rel=0.03)


@pytest.mark.parametrize(("card_kind", "passes_half"), [("cut-out", True), ("glass", False)])
def test_a_cut_out_lets_occlusion_rays_through_and_glass_stops_them(card_kind, passes_half):
    """Without any light: under a half-transparent card the pass is 1 - F/2 (half of what
    the card covers shows through it); under glass 1 - F, as Cycles' AO stops at glass."""
    from engine.tracer.scene import FresnelMode

    floor = scenes.grid_plane(-4.0, -4.0, 4.0, 4.0, material=0, name="floor")
    card = scenes.grid_plane(-1.0, -1.0, 1.0, 1.0, z=1.0, material=1, name="card")
    card.visible_to_camera = False
    if card_kind == "cut-out":
        cover = {**scenes.diffuse(), "alpha": 0.5, "ior": 1.0, "fresnel": int(FresnelMode.CONSTANT)}
    else:
        cover = scenes.glass(1.5, FresnelMode.EXACT)
    sc = scenes.scene(
        scenes.ortho_down((0.0, 0.0), 5.0, 0.02),
        scenes.materials(scenes.diffuse(), cover),
        [floor, card],
        world=World(background=(0.0, 0.0, 0.0), ambient=(0.0, 0.0, 0.0)),
    )
    image, renderer = scenes.render(sc, scenes.settings(2, 2, samples=1024, passes=("ao",)))
    covered = 1.0 - _unhidden_below_square(1.0, 1.0)
    expected = 1.0 - covered * (0.5 if passes_half else 1.0)
    assert image.aovs["ao"][..., 0] == pytest.approx(np.full((2, 2), expected), rel=0.03)
    assert renderer.plan.transparent_shadows  # the pass's rays walk through transmissive casters
