"""Shadow catchers: the camera sees only the shadows on them, as clear film darkened by the
share of their light the shadows take (1 - the mean of lit / unshadowed over channels), or
with the Shadow Catcher pass that ratio in the pass and clear film in Combined; every other
ray sees the catcher's material."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scenes

from engine.tracer.scene import World

BLACK = (0.0, 0.0, 0.0)
BACKGROUND = (0.2, 0.4, 0.8)
KD, SUN = 0.8, 3.0
CARD = (1.0, 3.0)  # the card's x extent, 1 m above the floor: its shadow under the sun


def _catcher_scene(ambient=BLACK, transparent=False, mirror_above=False):
    """A catcher floor (x in [-4, 4]) under a sun straight down, a card above x in [1, 3]
    that the camera does not see, seen from above by an orthographic camera 8 m wide."""
    catcher = {**scenes.diffuse((KD,) * 3), "ka": (KD,) * 3, "shadow_catcher": True}
    card = scenes.diffuse((0.5,) * 3)
    floor = scenes.grid_plane(-4.0, -1.0, 4.0, 1.0, material=0, name="floor")
    blocker = scenes.grid_plane(*(CARD[0], -1.0, CARD[1], 1.0), z=1.0, material=1, name="card")
    meshes = [floor, blocker]
    mats = [catcher, card]
    if mirror_above:  # over the left half, at 45 degrees: it shows the floor to a view along +Y
        mats.append(scenes.mirror())
        quad = scenes.grid_plane(-4.0, -1.0, -1.0, 1.0, material=2, name="mirror")
        tilt = scenes.translation((0.0, 0.0, 1.0)) @ scenes.rotation((1, 0, 0), math.radians(135))
        mirror = scenes.moved(quad, tilt)  # normal (0, -1, -1) / sqrt 2
        mirror.casts_shadows = False
        meshes.append(mirror)
    world = World(background=BACKGROUND, ambient=ambient, camera_sees_background=not transparent)
    sc = scenes.scene(
        scenes.ortho_down((0.0, 0.0), 6.0, 8.0),
        scenes.materials(*mats),
        meshes,
        lights=[scenes.sun_light((0.0, 0.0, -1.0), SUN)],
        world=world,
    )
    sc.meshes[1].visible_to_camera = False
    return sc


def _columns(rgba: np.ndarray) -> dict[str, np.ndarray]:
    """Mean RGBA of the middle row at a lit and at a shadowed floor column (32 px wide)."""
    row = rgba[rgba.shape[0] // 2]
    return {"lit": row[8], "shadowed": row[24]}


def test_a_catcher_on_opaque_film_shows_the_background_darkened_by_its_shadows():
    image, renderer = scenes.render(_catcher_scene(), scenes.settings(32, 8))
    seen = _columns(image.rgba)
    assert seen["lit"] == pytest.approx([*BACKGROUND, 1.0], abs=1e-6)
    assert seen["shadowed"] == pytest.approx([0.0, 0.0, 0.0, 1.0], abs=1e-6)  # all light gone
    assert renderer.plan.shadow_catchers and renderer.plan.refraction


def test_a_catcher_on_transparent_film_is_clear_but_for_its_shadows():
    image, _ = scenes.render(_catcher_scene(transparent=True), scenes.settings(32, 8))
    seen = _columns(image.rgba)
    assert seen["lit"] == pytest.approx([0.0] * 4, abs=1e-6)
    assert seen["shadowed"] == pytest.approx([0.0, 0.0, 0.0, 1.0], abs=1e-6)


def test_the_shadows_take_the_lamps_share_of_the_catchers_light():
    """Under a world of ambient Ia the shadow keeps Ka Ia of Ka Ia + Kd/pi E per channel:
    the film there is 1 - the mean of that ratio opaque."""
    ia = np.array([0.1, 0.3, 0.6])
    image, _ = scenes.render(
        _catcher_scene(ambient=tuple(ia), transparent=True), scenes.settings(32, 8)
    )
    ratio = KD * ia / (KD * ia + KD / math.pi * SUN)
    assert _columns(image.rgba)["shadowed"][3] == pytest.approx(1.0 - ratio.mean(), rel=1e-5)


def test_the_shadow_catcher_pass_holds_the_ratio_and_combined_is_clear_on_any_film():
    ia = np.array([0.1, 0.3, 0.6])
    settings = scenes.settings(32, 8, passes=("shadow_catcher",))
    image, _ = scenes.render(_catcher_scene(ambient=tuple(ia)), settings)
    ratio = KD * ia / (KD * ia + KD / math.pi * SUN)
    passed = _columns(image.aovs["shadow_catcher"])
    assert passed["lit"] == pytest.approx([1.0] * 3, abs=1e-6)
    assert passed["shadowed"] == pytest.approx(ratio, rel=1e-5)
    assert _columns(image.rgba)["lit"] == pytest.approx([0.0] * 4, abs=1e-6)


def test_mirrors_see_the_catchers_material_not_its_shadows():
    """A mirror shows the catcher floor lit by the sun: Kd/pi E (no shadow below it)."""
    sc = _catcher_scene(mirror_above=True)
    sc.camera = scenes.ortho_camera(scenes.look_at((-2.5, -3.0, 1.0), (-2.5, 0.0, 1.0)), 0.2)
    image, _ = scenes.render(sc, scenes.settings(4, 4))
    expected = KD / math.pi * SUN
    assert image.rgba[..., :3].mean(axis=(0, 1)) == pytest.approx([expected] * 3, rel=1e-4)


def test_scenes_without_a_catcher_leave_it_out_of_the_plan():
    _, renderer = scenes.render(scenes.two_boxes_and_a_sphere(), scenes.settings(8, 8))
    assert not renderer.plan.shadow_catchers
    assert "shadow catchers: off" in renderer.plan.summary()
