"""Shadow catchers: the camera sees only the shadows on them, as clear film darkened by the
share of their light the shadows take (1 - the mean of lit / unshadowed over channels), or
with the Shadow Catcher pass that ratio in the pass and clear film in Combined; every other
ray sees the catcher's material."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scenes

from engine.tracer.scene import FresnelMode, World

BLACK = (0.0, 0.0, 0.0)
BACKGROUND = (0.2, 0.4, 0.8)
KD, SUN = 0.8, 3.0
CARD = (1.0, 3.0)  # the card's x extent, 1 m above the floor: its shadow under the sun


def _catcher_scene(ambient=BLACK, transparent=False, mirror_above=False, extra=()):
    """A catcher floor (x in [-4, 4]) under a sun straight down, a card above x in [1, 3]
    that the camera does not see, seen from above by an orthographic camera 8 m wide;
    materials rows 0 (the catcher) and 1 (the card), then ``extra`` from row 2 on."""
    catcher = {**scenes.diffuse((KD,) * 3), "ka": (KD,) * 3, "shadow_catcher": True}
    card = scenes.diffuse((0.5,) * 3)
    floor = scenes.grid_plane(-4.0, -1.0, 4.0, 1.0, material=0, name="floor")
    blocker = scenes.grid_plane(*(CARD[0], -1.0, CARD[1], 1.0), z=1.0, material=1, name="card")
    meshes = [floor, blocker]
    mats = [catcher, card, *extra]
    if mirror_above:  # over the left half, at 45 degrees: it shows the floor to a view along +Y
        mats.append(scenes.mirror())
        quad = scenes.grid_plane(-4.0, -1.0, -1.0, 1.0, material=len(mats) - 1, name="mirror")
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
    assert renderer.plan.shadow_catchers and not renderer.plan.refraction  # no ray goes on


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


def _transparent_alpha(sc, **settings):
    image, renderer = scenes.render(sc, scenes.settings(32, 8, **settings))
    return _columns(image.rgba), image, renderer


def test_a_catcher_needs_no_ray_beyond_it_even_at_max_depth_0():
    for depth in (0, 1):
        image, _ = scenes.render(_catcher_scene(), scenes.settings(32, 8, max_depth=depth))
        seen = _columns(image.rgba)
        assert seen["lit"] == pytest.approx([*BACKGROUND, 1.0], abs=1e-6), depth
        assert seen["shadowed"] == pytest.approx([0.0, 0.0, 0.0, 1.0], abs=1e-6), depth


def test_what_lies_behind_a_catcher_is_hidden_and_a_second_catcher_too():
    """A red box below the floor and a second catcher floor below it: the camera sees the
    world behind the first catcher only (as Cycles sends its ray to the background)."""
    sc = _catcher_scene(extra=[scenes.emissive((1.0, 0.0, 0.0))])
    red = 2
    sc.meshes.append(scenes.box_mesh((-3.5, -0.5, -1.0), (-1.5, 0.5, -0.2), material=red))
    sc.meshes.append(scenes.grid_plane(-4.0, -1.0, 4.0, 1.0, z=-2.0, material=0, name="under"))
    image, _ = scenes.render(sc, scenes.settings(32, 8))
    row = image.rgba[4]
    assert row[4] == pytest.approx([*BACKGROUND, 1.0], abs=1e-6)  # above the red box
    assert row[24] == pytest.approx([0.0, 0.0, 0.0, 1.0], abs=1e-6)  # one shadow, not two


def test_a_closed_catcher_shows_nothing_where_it_is_not_shadowed():
    """A catcher box under the sun, alone: only its top is seen, unshadowed: clear film."""
    catcher = {**scenes.diffuse((KD,) * 3), "ka": (KD,) * 3, "shadow_catcher": True}
    sc = scenes.scene(
        scenes.ortho_down((0.0, 0.0), 6.0, 8.0),
        scenes.materials(catcher),
        [scenes.box_mesh((-2.0, -1.0, 0.0), (2.0, 1.0, 1.0))],
        lights=[scenes.sun_light((0.0, 0.0, -1.0), SUN)],
        world=World(background=BACKGROUND, ambient=BLACK, camera_sees_background=False),
    )
    image, _ = scenes.render(sc, scenes.settings(32, 8))
    assert image.rgba[..., 3].max() == pytest.approx(0.0, abs=1e-6)


def test_a_catchers_highlight_counts_in_what_its_shadows_take():
    """A glossy catcher facing the sun and the camera: lit Ka Ia + Kd/pi E + Ks (n+2)/(8 pi) E
    without shadows, Ka Ia in them."""
    ia, ks, n = np.array([0.1, 0.3, 0.6]), 0.5, 20.0
    sc = _catcher_scene(ambient=tuple(ia), transparent=True)
    sc.materials.ks[0] = ks
    sc.materials.shininess[0] = n
    seen = _columns(scenes.render(sc, scenes.settings(32, 8))[0].rgba)
    unshadowed = KD * ia + KD / math.pi * SUN + ks * (n + 2.0) / (8.0 * math.pi) * SUN
    assert seen["shadowed"][3] == pytest.approx(1.0 - (KD * ia / unshadowed).mean(), rel=1e-5)


def test_the_pass_behind_a_half_transparent_card_holds_the_catchers_own_ratio():
    """The samples that reach the catcher weigh its ratio; those the card stops do not
    count it as 1."""
    ia = np.array([0.1, 0.3, 0.6])
    veil = {**scenes.diffuse(BLACK), "alpha": 0.5, "ior": 1.0, "fresnel": int(FresnelMode.CONSTANT)}
    sc = _catcher_scene(ambient=tuple(ia), extra=[veil])
    glass = 2
    card = scenes.grid_plane(-4.0, -1.0, 4.0, 1.0, z=3.0, material=glass, name="veil")
    card.casts_shadows = False
    sc.meshes.append(card)
    image, _ = scenes.render(sc, scenes.settings(32, 8, passes=("shadow_catcher",)))
    ratio = KD * ia / (KD * ia + KD / math.pi * SUN)
    assert _columns(image.aovs["shadow_catcher"])["shadowed"] == pytest.approx(ratio, rel=1e-5)


def test_a_catcher_adds_no_light_of_its_own_to_the_light_passes():
    from test_light_passes import recombined

    from engine.tracer.aovs import LIGHT_PASSES

    ia = np.array([0.1, 0.3, 0.6])
    sc = _catcher_scene(ambient=tuple(ia))
    sc.materials.ks[0] = 0.5
    image, _ = scenes.render(sc, scenes.settings(32, 8, passes=LIGHT_PASSES))
    for name in ("diffuse_direct", "glossy_direct", "emission"):
        assert np.abs(image.aovs[name]).max() == pytest.approx(0.0, abs=1e-7), name
    np.testing.assert_allclose(recombined(image.aovs), image.rgba[..., :3], rtol=1e-5, atol=1e-6)


def test_a_mirror_catcher_reflects_nothing_to_the_camera():
    sc = _catcher_scene(mirror_above=True)
    sc.materials.mirror[0] = 1.0
    seen = _columns(scenes.render(sc, scenes.settings(32, 8))[0].rgba)
    assert seen["lit"] == pytest.approx([*BACKGROUND, 1.0], abs=1e-6)


def _parallel_rectangle_share(a: float, b: float, c: float) -> float:
    """The cosine-weighted share of the hemisphere of a point that a rectangle a x b hides
    at height c, one corner above the point (the rectangle's form factor)."""
    x, y = a / c, b / c
    sx, sy = math.sqrt(1.0 + x * x), math.sqrt(1.0 + y * y)
    return (x / sx * math.atan(y / sx) + y / sy * math.atan(x / sy)) / (2.0 * math.pi)


def test_a_catcher_catches_the_ambient_occlusion_of_what_hides_the_sky():
    """With ambient occlusion rays the card hides its form factor F of the sky from the
    floor below it too: the shadow keeps Ka Ia (1 - F) of Ka Ia + Kd/pi E, not Ka Ia."""
    ia = np.array([0.1, 0.3, 0.6])
    sc = _catcher_scene(ambient=tuple(ia), transparent=True)
    sc.world.ao_distance = 100.0
    image, _ = scenes.render(sc, scenes.settings(32, 8, ambient_occlusion_samples=256))
    x, y = -4.0 + 24.5 * 0.25, -1.0 + 4.5 * 0.25  # the shadowed column's point on the floor
    hidden = sum(
        _parallel_rectangle_share(abs(ex - x), abs(ey - y), 1.0)
        for ex in CARD
        for ey in (-1.0, 1.0)
    )
    ratio = KD * ia * (1.0 - hidden) / (KD * ia + KD / math.pi * SUN)
    assert hidden > 0.3  # a share worth catching
    assert _columns(image.rgba)["shadowed"][3] == pytest.approx(1.0 - ratio.mean(), abs=3e-3)
