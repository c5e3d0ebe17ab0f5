"""Light passes (engine.tracer.aovs): the Combined image split by the path's first surface,
checked against closed forms and by the compositor's recombination."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scenes
from scenes import (
    diffuse,
    emissive,
    glass,
    grid_plane,
    materials,
    mirror,
    ortho_down,
    render,
    settings,
    sun_light,
)

from engine.tracer.aovs import LIGHT_PASSES
from engine.tracer.scene import FresnelMode, Light, LightType, World
from engine.tracer.settings import PixelFilter

LOBES = ("diffuse", "glossy", "transmission")


def recombined(aovs: dict[str, np.ndarray]) -> np.ndarray:
    """Blender's recombination of the light passes (the compositor set-up Cycles' manual
    gives): (direct + indirect) x colour per lobe, plus emission and environment."""
    lobes = sum((aovs[f"{k}_direct"] + aovs[f"{k}_indirect"]) * aovs[f"{k}_color"] for k in LOBES)
    return lobes + aovs["emission"] + aovs["environment"]


def aa_settings(width=40, height=30, **kw):
    return settings(
        width,
        height,
        samples=4,
        pixel_filter=PixelFilter.BLACKMAN_HARRIS,
        passes=LIGHT_PASSES,
        **kw,
    )


def test_the_light_passes_recombine_into_the_combined_image():
    """Mirror, glass, a highlight, soft and coloured lights, background: per pixel, to
    float32 rounding."""
    img, _ = render(scenes.showcase_scene(), aa_settings())
    combined = img.rgba[..., :3]
    np.testing.assert_allclose(recombined(img.aovs), combined, rtol=1e-5, atol=1e-6)
    for name in ("diffuse_direct", "glossy_direct", "glossy_indirect", "transmission_indirect"):
        assert img.aovs[name].max() > 0.01, name  # every path the scene has is in a pass
    assert (img.aovs["transmission_direct"] == 0.0).all()  # see engine.tracer.aovs


def test_light_passes_cast_no_rays_and_leave_the_image_unchanged():
    st = aa_settings()
    full, r_full = render(scenes.showcase_scene(), st)
    plain, r_plain = render(scenes.showcase_scene(), dataclasses.replace(st, passes=()))
    assert r_full.stats.rays == r_plain.stats.rays
    np.testing.assert_array_equal(full.rgba, plain.rgba)


def sunlit_floor(kd=(0.2, 0.5, 0.8), ambient=(0.0, 0.0, 0.0), **material):
    """A floor lit by a sun 60 degrees from the zenith (E = 2 W/m^2) and an ambient term,
    seen from above."""
    direction = (np.sin(np.radians(60.0)), 0.0, -np.cos(np.radians(60.0)))
    return scenes.scene(
        ortho_down((0.0, 0.0), 5.0, 4.0),
        materials(diffuse(kd, **material)),
        [grid_plane(-9, -9, 9, 9)],
        lights=[sun_light(direction, 2.0)],
        world=World(background=(0.0, 0.0, 0.0), ambient=ambient),
    )


def test_diffuse_direct_is_the_irradiance_over_pi_and_the_colour_the_albedo():
    kd = (0.2, 0.5, 0.8)
    img, _ = render(sunlit_floor(kd), settings(8, 8, passes=LIGHT_PASSES))
    e_cos = 2.0 * np.cos(np.radians(60.0))
    np.testing.assert_allclose(img.aovs["diffuse_direct"], e_cos / np.pi, rtol=1e-6)
    np.testing.assert_allclose(img.aovs["diffuse_color"], np.broadcast_to(kd, (8, 8, 3)), rtol=1e-6)
    for name in ("glossy_direct", "glossy_color", "emission", "environment", "diffuse_indirect"):
        assert (img.aovs[name] == 0.0).all(), name


def test_the_ambient_world_light_is_direct_light_of_the_lobe_it_lights():
    """Whitted's ambient term is the world's mean light, which Cycles counts as direct:
    Kd's share (min(Ka, Kd)) goes to Diffuse Direct, what Ka holds beyond Kd (a Principled
    highlight lobe's albedo) to Glossy Direct, whose colour it is."""
    kd, ia = np.array([0.2, 0.5, 0.8]), np.array([0.3, 0.2, 0.1])
    ka = kd + 0.1
    img, _ = render(
        sunlit_floor(tuple(kd), tuple(ia), ka=tuple(ka)), settings(8, 8, passes=LIGHT_PASSES)
    )
    e_cos = 2.0 * np.cos(np.radians(60.0))
    np.testing.assert_allclose(
        img.aovs["diffuse_direct"], np.broadcast_to(e_cos / np.pi + ia, (8, 8, 3)), rtol=1e-6
    )
    np.testing.assert_allclose(img.aovs["glossy_color"], 0.1, rtol=1e-6)
    np.testing.assert_allclose(img.aovs["glossy_direct"], np.broadcast_to(ia, (8, 8, 3)), rtol=1e-6)
    assert (img.aovs["diffuse_indirect"] == 0.0).all()  # no light bounces between surfaces


def test_the_highlight_is_glossy_direct_over_its_specular_colour():
    """A Blinn-Phong lobe seen from its mirror direction (L = V = N): glossy colour Ks, and
    direct glossy x colour the highlight's radiance Ks (e + 2) / (8 pi) E."""
    ks = (0.3, 0.2, 0.1)
    sc = sunlit_floor((0.0, 0.0, 0.0), ks=ks, shininess=20.0)
    sc.lights = [sun_light((0.0, 0.0, -1.0), 2.0)]
    img, _ = render(sc, settings(8, 8, passes=LIGHT_PASSES))
    np.testing.assert_allclose(img.aovs["glossy_color"], np.broadcast_to(ks, (8, 8, 3)), rtol=1e-6)
    lobe = (20.0 + 2.0) / (8.0 * np.pi) * 2.0  # N.H = L.H = 1
    np.testing.assert_allclose(img.aovs["glossy_direct"], lobe, rtol=1e-6)


def test_a_metals_world_light_is_glossy_and_its_diffuse_colour_black():
    """Ka without Kd (a rough metal's lobe albedo): all of the world's light is glossy."""
    ka, ia = (0.6, 0.5, 0.4), (0.3, 0.2, 0.1)
    sc = sunlit_floor((0.0, 0.0, 0.0), ia, ka=ka)
    sc.lights = []
    img, _ = render(sc, settings(8, 8, passes=LIGHT_PASSES))
    assert (img.aovs["diffuse_color"] == 0.0).all() and (img.aovs["diffuse_direct"] == 0.0).all()
    np.testing.assert_allclose(img.aovs["glossy_color"], np.broadcast_to(ka, (8, 8, 3)), rtol=1e-6)
    np.testing.assert_allclose(img.aovs["glossy_direct"], np.broadcast_to(ia, (8, 8, 3)), rtol=1e-6)


def mirror_facing_a_wall(wall: dict, reflectance=(0.9, 0.6, 0.3), lights=()):
    """A mirror tilted 45 degrees about Y under a camera looking down: it sends every
    pixel's ray along +X to a wall (material ``wall``) the camera does not see directly."""
    mats = materials(mirror(reflectance), wall)
    tilt = scenes.rotation((0.0, 1.0, 0.0), np.radians(45.0))
    floor = scenes.moved(grid_plane(-1, -1, 1, 1, material=0), tilt)
    upright = scenes.translation((3.0, 0.0, 0.0)) @ scenes.rotation((0.0, 1.0, 0.0), np.pi / 2)
    wall_mesh = scenes.moved(grid_plane(-9, -9, 9, 9, material=1), upright)
    return scenes.scene(ortho_down((0.0, 0.0), 5.0, 1.0), mats, [floor, wall_mesh], lights=lights)


def test_a_world_seen_in_a_mirror_is_glossy_direct_light():
    sc = mirror_facing_a_wall(diffuse())
    sc.meshes = sc.meshes[:1]  # no wall: the mirror shows the world
    sc.world = World(background=(0.1, 0.2, 0.3), ambient=(0.0, 0.0, 0.0))
    img, _ = render(sc, settings(8, 8, passes=LIGHT_PASSES))
    np.testing.assert_allclose(
        img.aovs["glossy_direct"], np.broadcast_to((0.1, 0.2, 0.3), (8, 8, 3)), rtol=1e-6
    )
    assert (img.aovs["glossy_indirect"] == 0.0).all() and (img.aovs["environment"] == 0.0).all()


@pytest.mark.parametrize("mirrored", [True, False])
def test_a_mirrored_highlight_takes_no_light_from_the_emissive_wall_its_mirror_shows(mirrored):
    """A smooth metal's needle-sharp highlight (e = 1e4) is the glint of its mirror lobe:
    summed over the glowing wall it would show the wall twice, as sparse fireflies. A CUSTOM
    highlight (not mirrored) keeps the classic Whitted sum over every light."""
    wall = emissive((2.0, 1.0, 0.5))
    sc = mirror_facing_a_wall(wall)
    sc.materials = materials(
        {
            **mirror((0.9, 0.6, 0.3)),
            "ks": (0.9, 0.6, 0.3),
            "shininess": 1e4,
            "mirrored_highlight": mirrored,
        },
        wall,
    )
    wall_mesh = sc.meshes[1]
    corners = wall_mesh.vertices[wall_mesh.triangles]  # the wall as the light it is
    sc.lights = [
        Light(
            LightType.MESH,
            (1.0, 1.0, 1.0),
            1.0,
            np.eye(4),
            triangles=corners,
            triangle_radiance=np.tile((2.0, 1.0, 0.5), (len(corners), 1)),
        )
    ]
    img, r = render(sc, settings(8, 8, samples=4, passes=LIGHT_PASSES, shadow_samples=16))
    seen = np.broadcast_to(np.multiply((0.9, 0.6, 0.3), (2.0, 1.0, 0.5)), (8, 8, 3))
    if mirrored:
        np.testing.assert_allclose(img.rgba[..., :3], seen, rtol=1e-6)
    else:
        assert (img.rgba[..., :3] >= seen * (1 - 1e-6)).all()
        assert (img.rgba[..., :3] > seen * 1.01).any()  # the wall's glint, on top
    assert r.stats.rays["shadow"] > 0  # the wall is sampled as a light either way


def test_a_lamp_lit_wall_seen_in_a_mirror_is_glossy_indirect_light():
    """A sun 45 degrees up from behind the mirror lights the wall (E cos = 2 cos 45): the
    mirror shows Kd / pi E cos, two steps from the lamp, so indirect."""
    sun = sun_light((1.0, 0.0, -1.0), 2.0)
    sc = mirror_facing_a_wall(diffuse((0.5, 0.5, 0.5)), lights=[sun])
    img, _ = render(sc, settings(8, 8, passes=LIGHT_PASSES))
    radiance = 0.5 / np.pi * 2.0 * np.cos(np.radians(45.0))
    np.testing.assert_allclose(img.aovs["glossy_indirect"], radiance, rtol=1e-6)
    assert (img.aovs["glossy_direct"] == 0.0).all()
    np.testing.assert_allclose(recombined(img.aovs), img.rgba[..., :3], rtol=1e-6)


def test_emission_and_background_seen_directly_are_emission_and_environment():
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, 4.0),
        materials(emissive((3.0, 2.0, 1.0))),
        [grid_plane(-1, -1, 1, 1)],
        world=World(background=(0.1, 0.2, 0.3), ambient=(0.0, 0.0, 0.0)),
    )
    img, _ = render(sc, settings(8, 8, passes=LIGHT_PASSES))
    inside = np.zeros((8, 8), bool)
    inside[2:6, 2:6] = True
    np.testing.assert_allclose(
        img.aovs["emission"][inside], np.broadcast_to((3.0, 2.0, 1.0), (16, 3))
    )
    np.testing.assert_allclose(
        img.aovs["environment"][~inside], np.broadcast_to((0.1, 0.2, 0.3), (48, 3))
    )
    assert (img.aovs["emission"][~inside] == 0.0).all()
    assert (img.aovs["environment"][inside] == 0.0).all()


def test_on_transparent_film_the_environment_pass_still_holds_the_world():
    """As in Cycles: the film is clear where the world is seen, the Environment pass is not
    (so a compositor can put the world back)."""
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, 4.0),
        materials(diffuse()),
        [],
        world=World(background=(0.1, 0.2, 0.3), camera_sees_background=False),
    )
    img, _ = render(sc, settings(8, 8, passes=LIGHT_PASSES))
    assert (img.rgba == 0.0).all()
    np.testing.assert_allclose(img.aovs["environment"], np.broadcast_to((0.1, 0.2, 0.3), (8, 8, 3)))


def test_what_glass_shows_is_transmission_indirect_light_over_its_transmittance():
    """A glass slab (Schlick, ior 1.5) face-on over a glowing floor: transmission colour
    (1 - F0) per surface the camera ray meets first, indirect the floor seen through it."""
    mats = materials(glass(1.5, FresnelMode.SCHLICK), emissive((1.0, 1.0, 1.0)))
    slab = scenes.box_mesh((-9.0, -9.0, 1.0), (9.0, 9.0, 2.0), material=0)
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, 4.0), mats, [slab, grid_plane(-9, -9, 9, 9, material=1)]
    )
    img, _ = render(sc, settings(8, 8, passes=LIGHT_PASSES, max_depth=8))
    f0 = 0.04
    np.testing.assert_allclose(img.aovs["transmission_color"], 1.0 - f0, rtol=1e-6)
    np.testing.assert_allclose(img.aovs["glossy_color"], f0, rtol=1e-6)
    np.testing.assert_allclose(recombined(img.aovs), img.rgba[..., :3], rtol=1e-5)
    assert img.aovs["transmission_indirect"].min() > 0.9  # the floor, through the exit face


def test_through_a_cut_out_the_camera_path_goes_on_to_what_lies_behind():
    """A half-clear card (ior 1, constant split) over a lit floor: Cycles treats what is
    seen through transparency as seen by the camera, so the floor's light is diffuse
    direct, and the colour blends both albedos by what reaches each."""
    kd_card, kd_floor = (0.8, 0.0, 0.0), (0.0, 0.0, 0.6)
    mats = materials(
        diffuse(kd_floor), {**glass(1.0, FresnelMode.CONSTANT, alpha=0.5), "kd": kd_card}
    )
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, 4.0),
        mats,
        [grid_plane(-9, -9, 9, 9, material=0), grid_plane(-9, -9, 9, 9, z=1.0, material=1)],
        lights=[sun_light((0.0, 0.0, -1.0), 2.0)],
    )
    sc.meshes[1].casts_shadows = False
    img, _ = render(sc, settings(8, 8, passes=LIGHT_PASSES))
    expected_color = 0.5 * np.array(kd_card) + 0.5 * np.array(kd_floor)
    np.testing.assert_allclose(
        img.aovs["diffuse_color"], np.broadcast_to(expected_color, (8, 8, 3)), rtol=1e-6
    )
    np.testing.assert_allclose(img.aovs["diffuse_direct"][..., [0, 2]], 2.0 / np.pi, rtol=1e-6)
    assert (img.aovs["transmission_indirect"] == 0.0).all()
    np.testing.assert_allclose(recombined(img.aovs), img.rgba[..., :3], rtol=1e-5)


@pytest.mark.parametrize("name", ["diffuse_direct", "glossy_indirect"])
def test_asking_for_a_direct_or_indirect_pass_brings_its_colour_pass(name):
    from engine.tracer.renderer import Renderer

    renderer = Renderer(scenes.showcase_scene(), settings(8, 8, passes=(name,)))
    assert renderer.settings.passes == (name, f"{name.split('_')[0]}_color")
