"""Lamps with a size seen by rays (engine.tracer.lamps), against closed forms: a mirror
floor under an orthographic camera looking straight down reflects every ray straight up,
so pixel (x, y) shows what lies above (x, y)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scenes

from engine.tracer.scene import AreaShape, LightType

BLACK = (0.0, 0.0, 0.0)
SIZE, SCALE, HEIGHT = 32, 4.0, 2.0  # pixels, ortho scale (m), the lamps' height (m)


def _seen_from_above(light, floor=None, camera_sees=False, scale=SCALE, **settings):
    """(rgb (h, w, 3), pixel x (h, w), pixel y (h, w)) of a floor (a perfect mirror unless
    given) seen from 5 m straight above by a view ``scale`` metres wide."""
    light = dataclasses.replace(light, visible_to_camera=camera_sees)
    material = scenes.mirror() if floor is None else floor
    sc = scenes.scene(
        scenes.ortho_down((0.0, 0.0), 5.0, scale),
        scenes.materials(material),
        [scenes.grid_plane(-20, -20, 20, 20)],
        lights=[light],
    )
    image, renderer = scenes.render(sc, scenes.settings(SIZE, SIZE, **settings))
    x, y = scenes.ortho_pixel_offsets(SIZE, SIZE, scale)
    return image.rgba[..., :3].astype(np.float64), x, y, renderer


def test_a_mirror_shows_a_sized_point_light_as_a_sphere_of_its_radiance():
    power, radius = 100.0, 0.6
    light = scenes.point_light((0.0, 0.0, HEIGHT), power, radius_m=radius)
    rgb, x, y, renderer = _seen_from_above(light)
    inside = x * x + y * y < (radius - 0.1) ** 2
    outside = x * x + y * y > (radius + 0.1) ** 2
    expected = power / (4.0 * math.pi**2 * radius**2)
    assert rgb[inside] == pytest.approx(np.full((inside.sum(), 3), expected), rel=1e-6)
    assert (rgb[outside] == 0.0).all()
    assert renderer.plan.lamps_seen and renderer.stats.rays["shadow"] == 0  # no rays for it


@pytest.mark.parametrize("shape", [AreaShape.SQUARE, AreaShape.DISK])
def test_a_mirror_shows_an_area_light_as_its_shape_of_radiance_p_over_pi_a(shape):
    power, size = 50.0, 1.5
    light = scenes.area_light((0.0, 0.0, HEIGHT), (0.0, 0.0, -1.0), power, shape, size)
    rgb, x, y, _ = _seen_from_above(light)
    if shape == AreaShape.SQUARE:
        inside = (np.abs(x) < size / 2 - 0.1) & (np.abs(y) < size / 2 - 0.1)
        outside = (np.abs(x) > size / 2 + 0.1) | (np.abs(y) > size / 2 + 0.1)
        area = size * size
    else:
        inside = x * x + y * y < (size / 2 - 0.1) ** 2
        outside = x * x + y * y > (size / 2 + 0.1) ** 2
        area = math.pi * size * size / 4.0
    assert rgb[inside] == pytest.approx(np.full((inside.sum(), 3), power / (math.pi * area)))
    assert (rgb[outside] == 0.0).all()


def test_an_area_light_is_seen_from_its_emitting_side_only():
    """Facing up, the camera sees its light directly and the mirror its dark back."""
    power, size = 50.0, 1.5
    light = scenes.area_light((0.0, 0.0, HEIGHT), (0.0, 0.0, 1.0), power, AreaShape.SQUARE, size)
    hidden, *_ = _seen_from_above(light)
    assert (hidden == 0.0).all()
    direct, x, y, _ = _seen_from_above(light, camera_sees=True)
    inside = (np.abs(x) < size / 2 - 0.1) & (np.abs(y) < size / 2 - 0.1)
    assert direct[inside] == pytest.approx(np.full((inside.sum(), 3), power / (math.pi * size**2)))


def test_a_sun_with_an_angle_is_a_disk_of_radiance_strength_over_pi_sin2_half_angle():
    strength, angle = 3.0, math.radians(10.0)
    sun = scenes.sun_light((0.0, 0.0, -1.0), strength, angle_rad=angle)
    rgb, *_ = _seen_from_above(sun)
    expected = strength / (math.pi * math.sin(angle / 2) ** 2)
    assert rgb == pytest.approx(np.full(rgb.shape, expected), rel=1e-6)


def test_a_spot_light_shows_only_toward_where_its_cone_points():
    power, radius = 100.0, 0.6
    down = scenes.spot_light((0.0, 0.0, HEIGHT), (0.0, 0.0, -1.0), power, math.radians(60), 0.0)
    up = scenes.spot_light((0.0, 0.0, HEIGHT), (0.0, 0.0, 1.0), power, math.radians(60), 0.0)
    lit, x, y, _ = _seen_from_above(dataclasses.replace(down, radius_m=radius))
    dark, *_ = _seen_from_above(dataclasses.replace(up, radius_m=radius))
    centre = x * x + y * y < 0.1
    assert lit[centre] == pytest.approx(
        np.full((centre.sum(), 3), power / (4.0 * math.pi**2 * radius**2))
    )
    assert (dark == 0.0).all()


def test_lamps_follow_their_ray_visibility_and_lamps_without_size_are_never_seen():
    light = scenes.point_light((0.0, 0.0, HEIGHT), 100.0, radius_m=0.6)
    unseen, *_, renderer = _seen_from_above(dataclasses.replace(light, visible_to_glossy=False))
    assert (unseen == 0.0).all() and not renderer.plan.lamps_seen
    point, *_, renderer = _seen_from_above(dataclasses.replace(light, radius_m=0.0))
    assert (point == 0.0).all() and not renderer.plan.lamps_seen
    assert "lamps seen by rays: off" in renderer.plan.summary()


def test_a_lamp_does_not_block_what_lies_behind_it():
    """The camera sees the sphere and, through it, the floor it lights: the sum."""
    power, radius, kd = 100.0, 0.6, 0.5
    light = scenes.point_light((0.0, 0.0, HEIGHT), power, radius_m=radius)
    floor = scenes.diffuse((kd,) * 3)
    behind, x, y, _ = _seen_from_above(light, floor=floor, shadow_samples=64)
    both, *_ = _seen_from_above(light, floor=floor, camera_sees=True, shadow_samples=64)
    centre = x * x + y * y < 0.1
    lamp = power / (4.0 * math.pi**2 * radius**2)
    assert both[centre] == pytest.approx(behind[centre] + lamp, rel=1e-6)  # float32 film


def test_a_smooth_lobes_glint_of_a_large_lamp_is_left_to_its_mirror():
    """A smooth plastic (mirror F0, its highlight the glint of the mirror's lobe, Ks = F0)
    under a lamp far wider than the lobe shows the lamp once, by its mirror: F0 times its
    radiance (the glint keeps 5e-6 of it, lamps.glint_weight)."""
    power, radius, f0 = 100.0, 0.6, 0.04
    light = scenes.point_light((0.0, 0.0, HEIGHT), power, radius_m=radius)
    plastic = {
        "kd": BLACK,
        "ka": BLACK,
        "ks": (f0,) * 3,
        "shininess": 10000.0,
        "mirror": (f0,) * 3,
        "mirrored_highlight": 1.0,
    }
    rgb, x, y, _ = _seen_from_above(light, floor=plastic)
    inside = x * x + y * y < (radius - 0.1) ** 2
    expected = f0 * power / (4.0 * math.pi**2 * radius**2)
    assert rgb[inside] == pytest.approx(np.full((inside.sum(), 3), expected), rel=0.03)


def test_the_glint_draws_lamps_small_against_its_lobe_and_mirror_rays_the_large_ones():
    from engine.tracer.lamps import glint_weight

    p = np.array([[0.0, 0.0, 0.0]])
    width = np.array([0.01])  # the lobe's angular width, radians
    for radius, expected in ((1e-5, 1.0), (math.tan(width[0]) * 2.0, 0.5), (1.0, 0.0)):
        light = scenes.point_light((0.0, 0.0, 2.0), 100.0, radius_m=radius)
        assert float(glint_weight(light, p, width)[0]) == pytest.approx(expected, abs=2e-3)
    glow = dataclasses.replace(light, type=LightType.SPHERE)
    assert float(glint_weight(glow, p, width)[0]) == 0.0  # mesh and sphere lights: mirror rays


def test_a_perfect_mirror_leaves_every_lamp_with_a_size_to_its_mirror_ray():
    """A lobe of width 0 (roughness 0) has no glint of a lamp with a size, however small,
    and all of one without: a 0.5 degree sun is the mirror ray's sharp disc."""
    from engine.tracer.lamps import glint_weight

    p = np.zeros((1, 3))
    sun = scenes.sun_light((0.0, 0.0, -1.0), 3.0, angle_rad=math.radians(0.526))
    assert float(glint_weight(sun, p, np.zeros(1))[0]) == 0.0
    bulb = scenes.point_light((0.0, 0.0, 2.0), 100.0, radius_m=0.0)
    assert float(glint_weight(bulb, p, np.zeros(1))[0]) == 1.0


def test_a_chrome_floor_shows_a_small_sun_as_its_disc_not_as_the_highlights_glint():
    """A roughness-0 chrome floor under a 0.526 degree sun (Blender's default), seen head on
    through a narrow lens: the pixels inside the disc's reflection carry the disc's radiance
    S / (pi sin^2 h), the rest none (the glint at the highlight's capped exponent was a blur
    0.8 degrees wide at 4 % of it)."""
    strength, angle = 3.0, math.radians(0.526)
    sun = scenes.sun_light((0.0, 0.0, -1.0), strength, angle_rad=angle)
    chrome = {
        "kd": BLACK,
        "ka": BLACK,
        "ks": (1.0,) * 3,
        "shininess": 10000.0,
        "mirror": (1.0,) * 3,
        "mirrored_highlight": 1.0,
        "mirrored_width": 0.0,
    }
    sc = scenes.scene(
        scenes.perspective_camera(scenes.translation((0.0, 0.0, 5.0)), lens_mm=800.0),
        scenes.materials(chrome),
        [scenes.grid_plane(-20, -20, 20, 20)],
        lights=[dataclasses.replace(sun, visible_to_camera=False)],
    )
    image, _ = scenes.render(sc, scenes.settings(SIZE, SIZE))
    rgb = image.rgba[..., :3].astype(np.float64)
    disc = strength / (math.pi * math.sin(0.5 * angle) ** 2)
    assert rgb.max() == pytest.approx(disc, rel=1e-3)
    assert (rgb > 0.99 * disc).sum() > 8  # a disc, not a point
    assert rgb.min() == 0.0  # and nothing outside it


@pytest.mark.parametrize("radius", [0.005, 0.028, 0.1])
def test_a_lamps_reflection_is_the_same_light_whichever_draws_it(radius):
    """A chrome floor of exponent 10000 (lobe width 0.014 rad) under bulbs of 0.18, 1 and 3.5
    lobe widths seen from 2 m: the glint draws 99.9 %, 50 % and 0.6 % of each. The light the
    floor reflects (the image's sum, 1 px box filter, 16 samples) is the bulb's I = P/(4 pi)
    whichever draws it, within 3 %."""
    power, width = 100.0, 0.6
    light = scenes.point_light((0.0, 0.0, HEIGHT), power, radius_m=radius)
    chrome = {**scenes.mirror(), "ks": (1.0,) * 3, "shininess": 10000.0, "mirrored_highlight": 1.0}
    rgb, *_ = _seen_from_above(
        light, floor=chrome, scale=width, samples=16, shadow_samples=16, filter_width_px=1.0
    )
    reflected = rgb[..., 0].sum() * (width / SIZE) ** 2
    assert reflected == pytest.approx(power / (4.0 * math.pi), rel=0.03)


@pytest.mark.parametrize("aim_deg", [0.0, 20.0, 28.0, 40.0])
def test_a_spots_cone_is_taken_along_each_ray_that_sees_it(aim_deg):
    """A sized spot (60 degrees, blend 0.5) aimed ``aim_deg`` off straight up, seen in the
    mirror along +Z: every reflected ray sees it at the cone factor of its own direction,
    as Cycles evaluates it (not from the mirror point)."""
    from engine.tracer.lights import spot_factor

    power, radius = 100.0, 0.6
    a = math.radians(aim_deg)
    direction = (math.sin(a), 0.0, -math.cos(a))  # the cone's axis, down at the mirror
    spot = scenes.spot_light((0.0, 0.0, HEIGHT), direction, power, math.radians(60), 0.5)
    spot = dataclasses.replace(spot, radius_m=radius)
    rgb, x, y, _ = _seen_from_above(dataclasses.replace(spot))
    inside = x * x + y * y < (radius - 0.1) ** 2
    factor = float(spot_factor(spot, np.array([[0.0, 0.0, -1.0]]))[0])  # toward -ray
    assert (factor > 0.0) == (aim_deg < 30.0)
    expected = factor * power / (4.0 * math.pi**2 * radius**2)
    assert rgb[inside] == pytest.approx(np.full((inside.sum(), 3), expected), rel=1e-6, abs=1e-9)


def test_lamps_beyond_the_cameras_clip_end_are_not_seen():
    light = scenes.point_light((0.0, 0.0, 2.0), 100.0, radius_m=0.6)
    sc = scenes.scene(
        scenes.ortho_camera(scenes.look_at((0.0, 0.0, -2.0), (0.0, 0.0, 2.0)), 4.0, 0.1, 3.0),
        scenes.materials(scenes.diffuse()),
        [],
        lights=[light],
    )
    image, _ = scenes.render(sc, scenes.settings(8, 8))
    assert (image.rgba[..., :3] == 0.0).all()
    near = dataclasses.replace(sc, camera=scenes.ortho_camera(sc.camera.matrix, 4.0, 0.1, 10.0))
    assert scenes.render(near, scenes.settings(8, 8))[0].rgba[..., :3].max() > 1.0


def test_mirror_rays_through_a_cut_out_keep_their_glossy_visibility():
    """A mirror floor under a half-transparent veil: the reflected rays that pass the veil
    see a lamp visible to glossy rays only, at half of its radiance."""
    power, radius = 100.0, 0.6
    light = scenes.point_light(
        (0.0, 0.0, HEIGHT), power, radius_m=radius, visible_to_transmission=False
    )
    veil = {**scenes.diffuse(BLACK), "alpha": 0.5, "ior": 1.0, "fresnel": 0}
    floor = scenes.grid_plane(-20, -20, 20, 20, material=0)
    cover = scenes.grid_plane(-20, -20, 20, 20, z=1.0, material=1, name="veil")
    cover.visible_to_camera = False
    sc = scenes.scene(
        scenes.ortho_down((0.0, 0.0), 5.0, SCALE),
        scenes.materials(scenes.mirror(), veil),
        [floor, cover],
        lights=[dataclasses.replace(light, visible_to_camera=False)],
    )
    image, _ = scenes.render(sc, scenes.settings(SIZE, SIZE))
    x, y = scenes.ortho_pixel_offsets(SIZE, SIZE, SCALE)
    inside = x * x + y * y < (radius - 0.1) ** 2
    expected = 0.5 * power / (4.0 * math.pi**2 * radius**2)
    assert image.rgba[..., :3][inside] == pytest.approx(np.full((inside.sum(), 3), expected))


def test_at_the_depth_limit_a_smooth_lobe_keeps_its_glint_of_a_lamp():
    """No mirror ray goes on at Max Depth 0: the chrome floor still shows the lamp, by the
    glint of its lobe (Cycles at no bounces: the lamp by light sampling)."""
    light = scenes.point_light((0.0, 0.0, HEIGHT), 100.0, radius_m=0.6)
    chrome = {**scenes.mirror(), "ks": (1.0,) * 3, "shininess": 10000.0, "mirrored_highlight": 1.0}
    traced, *_ = _seen_from_above(light, floor=chrome, shadow_samples=64)
    limited, *_ = _seen_from_above(light, floor=chrome, shadow_samples=64, max_depth=0)
    assert limited.sum() > 0.5 * traced.sum() > 0.0


@pytest.mark.parametrize("receives", [True, False])
def test_a_mirror_shows_a_linked_lamp_only_if_it_receives_the_lamps_light(receives):
    """Light linking: rays from a mirror the lamp does not light do not see the lamp
    either (Cycles 5.3: 0 in a chrome floor left out of the light's receivers)."""
    power, radius = 100.0, 0.6
    light = scenes.point_light(
        (0.0, 0.0, HEIGHT), power, radius_m=radius, receivers=np.array([receives, True])
    )
    floor = dataclasses.replace(
        scenes.grid_plane(-20, -20, 20, 20), instance_objects=np.array([0], np.int32)
    )
    sc = scenes.scene(
        scenes.ortho_down((0.0, 0.0), 5.0, SCALE),
        scenes.materials(scenes.mirror()),
        [floor],
        lights=[dataclasses.replace(light, visible_to_camera=False)],
    )
    image, _ = scenes.render(sc, scenes.settings(SIZE, SIZE))
    assert (image.rgba[..., :3].max() > 1.0) == receives


def test_the_camera_sees_a_sun_past_its_clip_end_where_rays_escape():
    """A sun is at infinity: a camera ray that meets nothing sees it whatever the clip end,
    and a ray that meets a surface does not."""
    strength, angle = 3.0, math.radians(10.0)
    sun = scenes.sun_light((0.0, 0.0, -1.0), strength, angle_rad=angle)
    camera = scenes.ortho_camera(scenes.look_at((0.0, 0.0, 0.0), (0.0, 0.0, 1.0)), 4.0, 0.1, 3.0)
    blocker = scenes.grid_plane(-20, -20, 20, 0, z=2.0)  # covers the half y < 0
    sc = scenes.scene(camera, scenes.materials(scenes.diffuse(BLACK)), [blocker], lights=[sun])
    rgb = scenes.render(sc, scenes.settings(8, 8))[0].rgba[..., :3].astype(np.float64)
    _, y = scenes.ortho_pixel_offsets(8, 8, 4.0)
    expected = strength / (math.pi * math.sin(angle / 2) ** 2)
    assert rgb[y > 0.3] == pytest.approx(np.full(((y > 0.3).sum(), 3), expected), rel=1e-6)
    assert (rgb[y < -0.3] == 0.0).all()


def _half_mirrored_floor_sum(width: float) -> float:
    """The image sum of a floor whose highlight is half a smooth lobe's glint (mirrored
    share 0.5, its mirror 0.5 G) and half a rough lobe's, under a 10 cm bulb: ``width`` 0
    leaves the bulb to the mirror ray, 10 to the glint."""
    from engine.tracer.lobes import blinn_phong_albedo

    g, e = 0.5, 400.0
    floor = {
        "kd": BLACK,
        "ka": BLACK,
        "ks": (g / float(blinn_phong_albedo(e)),) * 3,
        "shininess": e,
        "mirror": (0.5 * g,) * 3,
        "mirrored_highlight": 0.5,
        "mirrored_width": width,
    }
    light = scenes.point_light((0.0, 0.0, 2.0), 500.0, radius_m=0.1, visible_to_camera=False)
    sc = scenes.scene(
        scenes.ortho_down((0.0, 0.0), 5.0, 1.6, clip_start=0.01),
        scenes.materials(floor),
        [scenes.grid_plane(-5, -5, 5, 5)],
        lights=[light],
    )
    image, _ = scenes.render(sc, scenes.settings(96, 96, samples=4, shadow_samples=16))
    return float(image.rgba[..., :3].astype(np.float64).sum())


def test_a_half_mirrored_highlight_shows_a_lamp_once_whichever_draws_it():
    """The mirror ray carries only the smooth lobe, so it leaves the glint's weight of a
    lamp to the glint, not the mirrored share times it: drawn by the mirror or by the
    glint, the floor reflects the same light (it was 25 % more by the glint)."""
    by_mirror, by_glint = _half_mirrored_floor_sum(0.0), _half_mirrored_floor_sum(10.0)
    assert by_glint == pytest.approx(by_mirror, rel=0.02)


def test_a_mirror_below_min_contribution_leaves_the_lamp_to_its_glint():
    """A faint perfect mirror (0.0008, below Min Contribution 0.001, so no mirror ray goes
    on) still shows a small sun, by its glint, about as much as the mirror ray shows with
    every ray traced (it showed nothing: the perfect mirror's glint of a sized lamp is
    left to a mirror ray that was never cast)."""
    from engine.tracer.lobes import blinn_phong_albedo

    m = 8e-4
    mat = {
        "kd": BLACK,
        "ka": BLACK,
        "ks": (m / float(blinn_phong_albedo(10000.0)),) * 3,
        "shininess": 10000.0,
        "mirror": (m,) * 3,
        "mirrored_highlight": 1.0,
        "mirrored_width": 0.0,
    }
    sun = scenes.sun_light(
        (0.0, 0.0, -1.0), 3.0, angle_rad=math.radians(0.526), visible_to_camera=False
    )
    sums = []
    for threshold in (1e-3, 1e-6):
        sc = scenes.scene(
            scenes.perspective_camera(scenes.translation((0.0, 0.0, 5.0)), lens_mm=150.0),
            scenes.materials(mat),
            [scenes.grid_plane(-20, -20, 20, 20)],
            lights=[sun],
        )
        settings = scenes.settings(32, 32, samples=4, min_contribution=threshold)
        image, _ = scenes.render(sc, settings)
        sums.append(float(image.rgba[..., 0].astype(np.float64).sum()))
    culled, traced = sums
    assert traced > 0.0
    assert culled == pytest.approx(traced, rel=0.25)  # the glint's blur: 18 % more here
