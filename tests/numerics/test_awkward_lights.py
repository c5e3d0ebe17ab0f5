"""Issue 4, case 11: lights in awkward places.

A Lambert plane z = 0 (ambient and background black) is seen straight down by an
orthographic camera whose centre pixel looks exactly at the origin. The plane is
one quad whose diagonal runs through the origin, so that pixel's hit point is
rebuilt exactly from its barycentrics (1/2, 0, 1/2: Embree's float32 ones are a step
off on some CPUs, the tracer makes them again in float64) and closed forms can be
compared at the bit level:

- a point light on the plane, 1e-6 and 1e-3 above it, and below the documented
  distance clamp ``MIN_DISTANCE_M`` (engine/tracer/lights.py: ``d^2`` is clamped to
  at least ``MIN_DISTANCE_M^2``): the brightest pixel is the one under the light
  and equals ``Kd/pi * P / (4 pi max(h, MIN_DISTANCE_M)^2)``; on the plane the light
  arrives at grazing incidence and the image is exactly 0;
- a sun at exactly 0 elevation and just below the horizon lights nothing: every
  pixel exactly 0 (and just above the horizon it gives ``Kd/pi * S * sin(e)``);
- a point light 1e6 units away whose power gives irradiance S at the scene
  matches the sun of strength S within 1e-3 relative, shadow included;
- soft lights touching the plane (a point light with a radius centred on it,
  area lights lying in it or standing on it, a sun straddling the horizon) stay finite.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pytest
import scenes
from numerics_support import assert_finite, render_checked
from scenes import diffuse, grid_plane, materials, point_light, settings, sun_light

from engine.tracer.lights import MIN_DISTANCE_M
from engine.tracer.renderer import Image
from engine.tracer.scene import AreaShape, Light, Mesh

KD = 0.5
POWER_W = 100.0
SUN_STRENGTH = 2.0  # W/m^2
CAMERA_HEIGHT = 5.0
PIXELS = 9  # odd: the centre pixel looks exactly at the origin
CENTRE = PIXELS // 2
PEAK_RTOL = 1e-6  # brightest pixel against the closed form (float32 output rounding is 6e-8)
GRAZING_RTOL = 1e-6  # sun just above the horizon against Kd/pi * S * sin(e)
FAR_SUN_RTOL = 1e-3  # distant point light against the equivalent sun, per pixel
FAR_DISTANCE = 1e6
AZIMUTH_RAD = 0.5  # suns shine from a generic compass direction


def plane_image(
    light: Light,
    half: float = 1.0,
    view: float = 2.0,
    extra: Sequence[Mesh] = (),
    pixels: int = PIXELS,
) -> Image:
    """The plane [-half, half]^2 (one quad) seen from above over ``view`` units, lit by ``light``."""
    sc = scenes.scene(
        scenes.ortho_down((0.0, 0.0), CAMERA_HEIGHT, view),
        materials(diffuse((KD, KD, KD))),
        [grid_plane(-half, -half, half, half), *extra],
        lights=[light],
    )
    image, renderer = render_checked(sc, settings(pixels, pixels, shadow_samples=4))
    assert renderer.validation.counts == {}
    return image


def sun_toward(elevation_rad: float) -> np.ndarray:
    """Direction a sun at ``elevation_rad`` above the horizon shines along (down when > 0)."""
    c = np.cos(elevation_rad)
    return np.array([c * np.cos(AZIMUTH_RAD), c * np.sin(AZIMUTH_RAD), -np.sin(elevation_rad)])


def assert_sees_the_plane(image: Image) -> None:
    """Every pixel's camera ray hit the plane (so a zero pixel is an unlit plane, not a miss)."""
    assert np.all(image.depth == CAMERA_HEIGHT), "a camera ray missed the plane"


HEIGHTS = {
    "on_the_plane": 0.0,
    "1e-6_above": 1e-6,
    "1e-3_above": 1e-3,
    "below_the_clamp": MIN_DISTANCE_M / 4,
}


@pytest.mark.parametrize("height", HEIGHTS.values(), ids=HEIGHTS.keys())
def test_point_light_on_or_just_above_a_plane_peaks_at_the_clamped_inverse_square_value(height):
    image = plane_image(point_light((0.0, 0.0, height), POWER_W))
    assert_sees_the_plane(image)
    rgb = image.rgba[..., :3].astype(np.float64)
    assert rgb.min() >= 0.0
    if height == 0.0:  # every point of the plane sees the light edge-on: cos = 0 exactly
        assert rgb.max() == 0.0, f"a light in the plane gave {rgb.max():.3e}"
        return
    d = max(height, MIN_DISTANCE_M)
    peak = KD / np.pi * POWER_W / (4.0 * np.pi * d * d)
    assert rgb.max() == rgb[CENTRE, CENTRE].max(), "the brightest pixel is not under the light"
    rel = np.abs(rgb[CENTRE, CENTRE] - peak).max() / peak
    assert rel <= PEAK_RTOL, (
        f"pixel under a light {height:.1e} above: {rgb[CENTRE, CENTRE, 0]:.6e}, the clamped "
        f"inverse-square law gives {peak:.6e} (relative error {rel:.2e})"
    )


BELOW_OR_AT_HORIZON = {
    "exactly_0": 0.0,
    "minus_1e-4_deg": -np.radians(1e-4),
    "minus_1e-9_rad": -1e-9,
}


@pytest.mark.parametrize("elevation", BELOW_OR_AT_HORIZON.values(), ids=BELOW_OR_AT_HORIZON.keys())
def test_sun_at_or_below_the_horizon_leaves_the_plane_exactly_black(elevation):
    image = plane_image(sun_light(sun_toward(elevation), SUN_STRENGTH), half=10.0)
    assert_sees_the_plane(image)
    lit = int(np.count_nonzero(image.rgba[..., :3]))
    assert lit == 0, f"{lit} channel values are not exactly 0 at elevation {elevation:.1e} rad"


ABOVE_HORIZON = {"plus_1e-4_deg": np.radians(1e-4), "plus_1e-9_rad": 1e-9}


@pytest.mark.parametrize("elevation", ABOVE_HORIZON.values(), ids=ABOVE_HORIZON.keys())
def test_sun_just_above_the_horizon_gives_the_grazing_lambert_value(elevation):
    image = plane_image(sun_light(sun_toward(elevation), SUN_STRENGTH), half=10.0)
    assert_sees_the_plane(image)
    expected = KD / np.pi * SUN_STRENGTH * np.sin(elevation)
    rel = np.abs(image.rgba[..., :3].astype(np.float64) - expected).max() / expected
    assert rel <= GRAZING_RTOL, f"grazing sun off Kd/pi * S * sin(e) by {rel:.2e} relative"


ELEVATIONS_DEG = (60.0, 30.0, 5.0)
FAR_PIXELS = 33


@pytest.mark.parametrize("elevation_deg", ELEVATIONS_DEG)
def test_point_light_1e6_away_matches_the_equivalent_sun_within_1e_3(elevation_deg):
    toward = sun_toward(np.radians(elevation_deg))
    box = scenes.box_mesh((-0.4, -0.3, 0.0), (0.3, 0.5, 0.5))
    power = SUN_STRENGTH * 4.0 * np.pi * FAR_DISTANCE**2  # irradiance S at the origin
    far = point_light(-toward * FAR_DISTANCE, power)
    sun = sun_light(toward, SUN_STRENGTH)
    got, want = (
        plane_image(light, half=10.0, view=6.0, extra=[box], pixels=FAR_PIXELS)
        .rgba[..., :3]
        .astype(np.float64)
        for light in (far, sun)
    )
    shadowed = want.max(axis=2) == 0.0
    assert shadowed.any(), "the box casts no shadow on the plane"
    assert np.array_equal(got.max(axis=2) == 0.0, shadowed), "shadows differ"
    rel = np.abs(got - want)[~shadowed] / want[~shadowed]
    assert rel.max() <= FAR_SUN_RTOL, f"distant point light off the sun by {rel.max():.2e}"


SOFT = {
    "point_radius_centred_on_plane": (point_light((0, 0, 0), POWER_W, radius_m=0.5), "lit"),
    "point_radius_1e-9_above": (point_light((0, 0, 1e-9), POWER_W, radius_m=0.5), "lit"),
    "point_radius_1e-6_above": (point_light((0, 0, 1e-6), POWER_W, radius_m=1e-6), "lit"),
    "area_square_size_0_on_plane": (
        scenes.area_light((0, 0, 0), (0, 0, -1), POWER_W, AreaShape.SQUARE, 0.0),
        "dark",
    ),
    "area_disk_lying_in_plane": (
        scenes.area_light((0, 0, 0), (0, 0, -1), POWER_W, AreaShape.DISK, 1.0),
        "dark",
    ),
    "area_square_standing_on_plane": (
        scenes.area_light((0, 0, 0.25), (1, 0, 0), POWER_W, AreaShape.SQUARE, 0.5),
        "lit",
    ),
    "area_rectangle_leaning_on_plane": (
        scenes.area_light((0, 0, 0.2), (1, 0, -1), POWER_W, AreaShape.RECTANGLE, 0.6, 0.4 * 2**0.5),
        "lit",
    ),
    "spot_zero_cone": (scenes.spot_light((0, 0, 2), (0, 0, -1), POWER_W, 0.0, 0.15), "dark"),
    "spot_zero_cone_zero_blend": (
        scenes.spot_light((0, 0, 2), (0, 0, -1), POWER_W, 0.0, 0.0),
        "dark",
    ),
    "sun_half_sky": (sun_light((0, 0, -1), SUN_STRENGTH, angle_rad=np.pi), "lit"),
    "sun_disk_straddling_horizon": (
        sun_light(sun_toward(0.0), SUN_STRENGTH, angle_rad=0.1),
        "lit",
    ),
}


@pytest.mark.parametrize(("light", "expect"), SOFT.values(), ids=SOFT.keys())
def test_soft_and_degenerate_lights_touching_the_plane_give_finite_images(light, expect):
    image = plane_image(light, half=10.0)
    assert_sees_the_plane(image)
    rgb = image.rgba[..., :3]
    assert_finite(rgb)
    assert rgb.min() >= 0.0
    if expect == "dark":  # zero cone, zero size, or emitting edge-on into the plane
        assert rgb.max() == 0.0, f"expected an exactly black plane, got {rgb.max():.3e}"
    else:
        assert rgb.max() > 0.0, "the light should reach the plane"
