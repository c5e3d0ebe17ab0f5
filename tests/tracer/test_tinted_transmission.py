"""Coloured transmission against closed forms: a material's ``transmission`` tints the light
at every crossing, for camera, mirror and shadow rays alike, and ``reflection_tint`` the
Fresnel-reflected share of its transmissive part.

Straight-down orthographic views of a slab over a floor: a ray through the slab crosses it
twice, so it leaves with C^2; with CONSTANT Fresnel nothing else is reflected.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scenes
from scenes import (
    BLACK,
    area_light,
    box_mesh,
    diffuse,
    emissive,
    glass,
    grid_plane,
    materials,
    ortho_down,
    render,
    settings,
    sun_light,
)

from engine.tracer.errors import SceneError
from engine.tracer.scene import AreaShape, FresnelMode, Light, LightType, World

TINT = (0.8, 0.4, 0.2)
SLAB = ((-1.0, -20.0, 1.0), (1.0, 20.0, 1.2))  # a strip across the view, |x| < 1


def tinted_glass(fresnel=FresnelMode.CONSTANT, ior=1.5, **extra) -> dict:
    return {**glass(ior, fresnel), "transmission": TINT, **extra}


def slab_over(floor: dict, slab: dict, lights=(), world=None, shadow_samples=1, x=0.0):
    """(h, w, 3) image of a floor (material 0) under a slab (material 1) whose centre is at
    ``x``, seen from straight above through a 4 m wide view; and the pixels' x (w,)."""
    lo, hi = np.array(SLAB[0]), np.array(SLAB[1])
    lo[0] += x
    hi[0] += x
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, 4.0),
        materials(floor, slab),
        [grid_plane(-20, -20, 20, 20, material=0), box_mesh(lo, hi, material=1)],
        lights=list(lights),
        world=world,
    )
    img, _ = render(sc, settings(16, 16, max_depth=8, shadow_samples=shadow_samples))
    xs = (np.arange(16) + 0.5) / 16 * 4.0 - 2.0
    return img.rgba[..., :3].astype(np.float64), xs


def test_a_tinted_slab_colours_what_is_seen_through_it_once_per_crossing():
    got, xs = slab_over(emissive((1.0, 1.0, 1.0)), tinted_glass())
    inside = np.abs(xs) < 0.9
    np.testing.assert_allclose(got[:, inside], np.broadcast_to(np.square(TINT), (16, 8, 3)))
    np.testing.assert_allclose(got[:, ~inside], 1.0)


def test_exact_fresnel_keeps_its_split_under_a_tint():
    """Normal incidence on ior 1.5: (1 - 0.04)^2 C^2, and inner reflections (untinted
    reflection, two more crossings' worth of paths) add 0.04^2 0.96^2 C^2 + ... (under 2e-3)."""
    got, xs = slab_over(emissive((1.0, 1.0, 1.0)), tinted_glass(FresnelMode.EXACT))
    inside = np.abs(xs) < 0.9
    want = 0.96**2 * np.square(TINT)
    np.testing.assert_allclose(got[:, inside], np.broadcast_to(want, (16, 8, 3)), atol=2e-3)


def test_the_fresnel_reflection_takes_the_reflection_tint_and_not_the_transmission():
    """A glass plane over a black floor under a white sky: only the Fresnel reflection,
    0.04 at normal incidence, is seen, tinted by ``reflection_tint``."""
    reflection_tint = (0.2, 0.5, 1.0)
    plane = {**tinted_glass(FresnelMode.EXACT), "reflection_tint": reflection_tint}
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, 4.0),
        materials(diffuse(BLACK), plane),
        [grid_plane(-20, -20, 20, 20, material=0), grid_plane(-20, -20, 20, 20, 1.0, material=1)],
        world=World(background=(1.0, 1.0, 1.0), ambient=BLACK),
    )
    img, _ = render(sc, settings(8, 8, max_depth=4))
    want = 0.04 * np.array(reflection_tint)
    np.testing.assert_allclose(img.rgba[..., :3], np.broadcast_to(want, (8, 8, 3)), rtol=1e-4)


def lambert_floor(irradiance: float) -> np.ndarray:
    return np.full(3, 0.5 / np.pi * irradiance)


@pytest.mark.parametrize(
    "light",
    [
        sun_light((0.0, 0.0, -1.0), 3.0),
        area_light((0.0, 0.0, 3.0), (0.0, 0.0, -1.0), 100.0, AreaShape.SQUARE, 0.5),
    ],
    ids=["sun", "area"],
)
def test_coloured_glass_casts_a_shadow_of_its_colour(light):
    """Light through the slab reaches the floor with C^2, and the view through the slab
    adds C^2 again: C^4 under the slab, the plain Lambert value beside it."""
    floor = diffuse((0.5, 0.5, 0.5))
    got, xs = slab_over(floor, tinted_glass(), [light], shadow_samples=16)
    unshadowed, _ = slab_over(floor, tinted_glass(), [light], shadow_samples=16, x=50.0)
    inside = np.abs(xs) < 0.9
    want = unshadowed[:, inside] * np.power(TINT, 4)
    np.testing.assert_allclose(got[:, inside], want, rtol=1e-5)
    if light.type == LightType.SUN:  # beside the slab, the sun's light is unshadowed
        beside = np.abs(xs) > 1.1
        np.testing.assert_allclose(got[:, beside], unshadowed[:, beside])
        floor_value = np.broadcast_to(lambert_floor(3.0), want.shape)
        np.testing.assert_allclose(unshadowed[:, inside], floor_value, rtol=1e-5)


def test_a_mesh_lights_exact_irradiance_is_tinted_by_the_glass_between():
    """A two-triangle emitter (exact polygon irradiance) above the slab: C^4 of the
    unshadowed floor, as for the other lights."""
    a, b, c, d = np.array([[-0.3, -0.3, 3.0], [0.3, -0.3, 3.0], [0.3, 0.3, 3.0], [-0.3, 0.3, 3.0]])
    light = Light(
        LightType.MESH, (1.0, 1.0, 1.0), 5.0, np.eye(4), triangles=np.array([[a, b, c], [a, c, d]])
    )
    floor = diffuse((0.5, 0.5, 0.5))
    got, xs = slab_over(floor, tinted_glass(), [light], shadow_samples=16)
    unshadowed, _ = slab_over(floor, tinted_glass(), [light], shadow_samples=16, x=50.0)
    inside = np.abs(xs) < 0.9
    np.testing.assert_allclose(got[:, inside], unshadowed[:, inside] * np.power(TINT, 4), rtol=1e-5)


def test_untinted_glass_keeps_grey_shadows():
    """White transmission: the scalar shadow path, the same light in every channel."""
    got, xs = slab_over(
        diffuse((0.5, 0.5, 0.5)), glass(1.5, FresnelMode.CONSTANT), [sun_light((0, 0, -1), 3.0)]
    )
    np.testing.assert_allclose(got[..., 0], got[..., 2])
    np.testing.assert_allclose(
        got[:, np.abs(xs) < 0.9], np.broadcast_to(lambert_floor(3.0), (16, 8, 3)), rtol=1e-5
    )


@pytest.mark.parametrize("bad", [(np.nan, 1.0, 1.0), (-0.5, 1.0, 1.0)])
def test_a_transmission_colour_must_be_finite_and_non_negative(bad):
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, 4.0),
        materials(diffuse(), tinted_glass(transmission=bad)),
        [grid_plane(-1, -1, 1, 1, material=1)],
    )
    with pytest.raises(SceneError, match="transmission"):
        render(sc, settings(4, 4))


@pytest.mark.parametrize(
    "tint, coloured", [(TINT, True), ((0.8, 0.8, 0.8), False), ((1.0, 1.0, 1.0), False)]
)
def test_shadows_carry_colour_only_when_a_caster_tints_in_colour(tint, coloured):
    """White and grey glass keep one shadow value per ray (a grey tint scales it); the plan
    says which. Under the slab the floor is C^4 of its open value either way."""
    floor = diffuse((0.5, 0.5, 0.5))
    slab = {**glass(1.5, FresnelMode.CONSTANT), "transmission": tint}
    sun = [sun_light((0.0, 0.0, -1.0), 3.0)]
    got, xs = slab_over(floor, slab, sun)
    _, renderer = render(
        scenes.scene(
            ortho_down((0.0, 0.0), 5.0, 4.0),
            materials(floor, slab),
            [grid_plane(-20, -20, 20, 20, material=0), box_mesh(*SLAB, material=1)],
            lights=sun,
        ),
        settings(4, 4),
    )
    assert renderer.plan.transparent_shadows and renderer.plan.coloured_shadows == coloured
    assert ("transmits and tints them" in renderer.plan.summary()) == coloured
    want = lambert_floor(3.0) * np.power(tint, 4)
    np.testing.assert_allclose(
        got[:, np.abs(xs) < 0.9], np.broadcast_to(want, (16, 8, 3)), rtol=1e-5
    )


def test_highlights_behind_coloured_glass_are_tinted_as_the_diffuse_light():
    """A glossy floor (Ks 0.3, exponent 20) under a point light: C^4 of the unshadowed
    floor, highlight included."""
    floor = {**diffuse((0.5, 0.5, 0.5)), "ks": (0.3, 0.3, 0.3), "shininess": 20.0}
    light = [scenes.point_light((0.2, 0.1, 3.0), 200.0)]
    got, xs = slab_over(floor, tinted_glass(), light)
    unshadowed, _ = slab_over(floor, tinted_glass(), light, x=50.0)
    plain, _ = slab_over(diffuse((0.5, 0.5, 0.5)), tinted_glass(), light, x=50.0)
    inside = np.abs(xs) < 0.9
    assert (unshadowed[:, inside] > 1.05 * plain[:, inside]).any()  # the highlight shows
    want = unshadowed[:, inside] * np.power(TINT, 4)
    np.testing.assert_allclose(got[:, inside], want, rtol=1e-5)


def test_a_sun_past_the_critical_angle_shines_through_a_glass_slab_by_fresnel_twice():
    """A sun 60 degrees off the normal through a clear slab of exact-Fresnel glass (IOR
    1.5), which the camera does not see: the floor behind keeps (1 - R)^2 of its light,
    R the unpolarised Fresnel reflectance at 60 degrees from air, taken at both faces (a
    straight shadow ray meets the exit face at 60 degrees too, past glass's critical 41.8
    degrees, and was wrongly totally reflected there)."""
    theta = math.radians(60.0)
    sun = sun_light((-math.sin(theta), 0.0, -math.cos(theta)), 3.0)
    clear = {**glass(1.5, FresnelMode.EXACT), "transmission": (1.0, 1.0, 1.0)}
    floor = diffuse((0.5, 0.5, 0.5))
    images = []
    for x in (0.0, 50.0):
        lo, hi = np.array(SLAB[0]), np.array(SLAB[1])
        lo[0] += x
        hi[0] += x
        slab = box_mesh(lo, hi, material=1)
        slab.visible_to_camera = False
        sc = scenes.scene(
            ortho_down((0.0, 0.0), 5.0, 4.0),
            materials(floor, clear),
            [grid_plane(-20, -20, 20, 20, material=0), slab],
            lights=[sun],
        )
        image, _ = render(sc, settings(16, 16))
        images.append(image.rgba[..., 0].astype(np.float64))
    through, open_ = images
    xs = (np.arange(16) + 0.5) / 16 * 4.0 - 2.0
    behind = xs < -1.15  # the shadow rays cross the slab's bottom and top faces only
    cos_t = math.sqrt(1.0 - (math.sin(theta) / 1.5) ** 2)
    cos_i = math.cos(theta)
    rs = ((cos_i - 1.5 * cos_t) / (cos_i + 1.5 * cos_t)) ** 2
    rp = ((1.5 * cos_i - cos_t) / (1.5 * cos_i + cos_t)) ** 2
    passed = (1.0 - 0.5 * (rs + rp)) ** 2
    np.testing.assert_allclose(through[:, behind], open_[:, behind] * passed, rtol=1e-5)
