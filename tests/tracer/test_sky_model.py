"""The Sky Texture's models (engine.tracer.sky) against closed forms: where the sun is
placed, the sun's disc without an atmosphere, a thin Rayleigh sky's zenith, the symmetry
about the sun, the fade below the horizon, and finite values for any setting."""

from __future__ import annotations

import math

import numpy as np
import pytest

from engine.tracer import sky
from engine.tracer.blackbody import XYZ_TO_REC709, matching_functions

DIAMETER = 0.009512  # Blender's default Sun Size, radians
# The disc's solid angle as Cycles takes it, 2 pi (1 - cos h) in float32
DISC = 2.0 * math.pi * float(np.float32(1.0) - np.cos(np.float32(DIAMETER / 2)))


def _directions(count: int = 400) -> np.ndarray:
    """Unit directions spread over the sphere, the poles and the horizon included."""
    i = np.arange(count) + 0.5
    z = 1.0 - 2.0 * i / count
    angle = np.pi * (3.0 - np.sqrt(5.0)) * i
    ring = np.sqrt(1.0 - z * z)
    spread = np.stack([ring * np.cos(angle), ring * np.sin(angle), z], axis=1)
    poles = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
    return np.concatenate([spread, poles])


@pytest.mark.parametrize(
    ("rotation_deg", "toward"), [(0.0, (0.0, 1.0)), (90.0, (1.0, 0.0)), (180.0, (0.0, -1.0))]
)
def test_sun_rotation_turns_the_sun_from_plus_y_toward_plus_x(rotation_deg, toward):
    elevation, azimuth = sky.placed_sun(math.radians(30.0), math.radians(rotation_deg))
    assert elevation == pytest.approx(math.radians(30.0))
    assert (math.cos(azimuth), math.sin(azimuth)) == pytest.approx(toward, abs=1e-12)


def test_an_elevation_past_the_zenith_comes_down_on_the_other_side():
    """100 degrees is 80 degrees half a turn away, as Cycles wraps an animated sun."""
    elevation, azimuth = sky.placed_sun(math.radians(100.0), 0.0)
    assert elevation == pytest.approx(math.radians(80.0))
    assert (math.cos(azimuth), math.sin(azimuth)) == pytest.approx((0.0, -1.0), abs=1e-12)
    assert sky.placed_sun(math.radians(-370.0), 0.0)[0] == pytest.approx(math.radians(-10.0))


def test_without_an_atmosphere_the_multiple_scattering_sun_is_its_irradiance_over_its_disc():
    """No air, aerosols or ozone: the disc's radiance is the model's irradiance above the
    atmosphere (4 wavelengths into XYZ) over the disc's solid angle, at any elevation."""
    xyz = sky.MS_SUN_IRRADIANCE @ sky.MS_SPECTRUM_TO_XYZ / DISC
    expected = np.maximum(XYZ_TO_REC709 @ xyz, 0.0)
    for elevation in (0.05, 0.7, 1.4):
        bottom, top = sky.sun_disc_radiance(False, elevation, DIAMETER, 100.0, 0.0, 0.0, 0.0)
        np.testing.assert_allclose(bottom, expected, rtol=1e-12)
        np.testing.assert_allclose(top, expected, rtol=1e-12)


def test_without_an_atmosphere_the_single_scattering_sun_is_a_5778_k_black_body():
    """The disc's radiance is then the sun's irradiance, a 5778 K black body's radiance
    (Planck) times the solid angle the sun fills from 1 AU, over the disc's solid angle,
    through the CIE functions at 20 nm steps."""
    nm = np.linspace(380.0, 780.0, 21)
    metres = nm * 1e-9
    h, c, k = 6.62607015e-34, 2.99792458e8, 1.380649e-23
    planck = 2 * h * c * c / metres**5 / np.expm1(h * c / (metres * k * 5778.0))  # W/(m^3 sr)
    xyz = (planck * 1e-9 * sky.SS_SUN_SOLID_ANGLE / DISC) @ matching_functions(nm) * 20.0
    bottom, top = sky.sun_disc_radiance(True, 0.5, DIAMETER, 100.0, 0.0, 0.0, 0.0)
    np.testing.assert_allclose(top, np.maximum(XYZ_TO_REC709 @ xyz, 0.0), rtol=1e-6)
    np.testing.assert_allclose(bottom, top, rtol=1e-12)


def test_a_thin_rayleigh_sky_scatters_the_closed_form_toward_the_zenith():
    """Air at 1e-4 of Earth's, no aerosols or ozone: the zenith's spectral radiance is
    E(lambda) beta(lambda) P(theta) times the air's column, H (e^(-a/H) - e^(-top/H)) for a
    layer of scale height H seen from altitude a (attenuation below 1e-5)."""
    altitude, elevation = 100.0, math.radians(40.0)
    table = sky.sky_table(True, elevation, 0.0, altitude, 1e-4, 0.0, 0.0)
    seen = sky.sky_radiance(table, np.array([[0.0, 0.0, 1.0]]))[0]
    scale = sky.SS_RAYLEIGH_SCALE_M
    top = sky.SS_ATMOSPHERE_M - sky.SS_EARTH_M
    column = scale * (math.exp(-altitude / scale) - math.exp(-top / scale))
    cos_theta = math.sin(elevation)  # between the zenith and the sun
    phase = 3.0 / (16.0 * math.pi) * (1.0 + cos_theta**2)
    nm = sky.SS_WAVELENGTHS_NM
    beta = sky.SS_RAYLEIGH_550 * (550.0 / nm) ** 4
    spectrum = 1e-4 * sky._ss_irradiance() * beta * phase * column
    expected = XYZ_TO_REC709 @ (spectrum @ matching_functions(nm) * 20.0)
    np.testing.assert_allclose(seen, expected, rtol=5e-3)  # 32 midpoint steps


@pytest.mark.parametrize("single", [False, True])
def test_the_sky_mirrors_about_the_suns_vertical_plane(single):
    table = sky.sky_table(single, math.radians(20.0), math.radians(35.0), 100.0, 1.0, 1.0, 1.0)
    d = _directions()
    sun = table.sun_direction
    across = np.cross([0.0, 0.0, 1.0], sun)
    across /= np.linalg.norm(across)
    mirrored = d - 2.0 * (d @ across)[:, None] * across
    np.testing.assert_allclose(sky.sky_radiance(table, mirrored), sky.sky_radiance(table, d))


def test_single_scattering_fades_below_the_horizon_to_black_at_minus_0_4():
    """Below the horizon Cycles shows the horizon's colour times (1 + 2.5 z)^3.1 (measured),
    black from z = -0.4: Nishita's sky has no ground."""
    table = sky.sky_table(True, math.radians(20.0), 0.0, 100.0, 1.0, 1.0, 1.0)
    z = np.array([-0.1, -0.3, -0.41, -0.9])
    ring = np.sqrt(1.0 - z * z)
    below = np.stack([ring, np.zeros(4), z], axis=1)
    horizon = sky.sky_radiance(table, np.array([[1.0, 0.0, 0.0]]))[0]
    seen = sky.sky_radiance(table, below)
    fade = (1.0 + 2.5 * z[:2]) ** 3.1
    np.testing.assert_allclose(seen[:2], fade[:, None] * horizon[None], rtol=0.02)
    assert (seen[2:] == 0.0).all()


@pytest.mark.parametrize(
    ("single", "elevation_deg", "altitude", "densities"),
    [
        (False, -90.0, 0.0, (0.0, 0.0, 0.0)),
        (False, 180.0, 1e6, (10.0, 10.0, 10.0)),
        (True, 0.0, 0.0, (10.0, 0.0, 10.0)),
        (True, -5.0, 1e6, (1.0, 10.0, 0.0)),
    ],
)
def test_the_sky_and_its_sun_are_finite_and_non_negative_for_any_setting(
    single, elevation_deg, altitude, densities
):
    table = sky.sky_table(single, math.radians(elevation_deg), 1.0, altitude, *densities)
    seen = sky.sky_radiance(table, _directions())
    assert np.isfinite(seen).all() and (seen >= 0.0).all()
    disc = sky.sun_disc_radiance(single, table.sun_elevation, DIAMETER, altitude, *densities)
    assert all(np.isfinite(part).all() and (part >= 0.0).all() for part in disc)


def test_cycles_float32_solid_angle_dims_small_discs_as_its_renders_show():
    """Cycles divides the sun's irradiance by 2 pi (1 - cos h) in float32: for a disc of
    0.0005 rad 1 - cos h rounds up to a whole float32 step, 1.9 times its value, and the
    disc comes out that much dimmer than float64 would make it."""
    diameter = sky.MIN_SUN_DIAMETER
    top = sky.sun_disc_radiance(False, 0.5, diameter, 100.0, 0.0, 0.0, 0.0)[1]
    exact = 2.0 * math.pi * (1.0 - math.cos(diameter / 2))
    expected = np.maximum(XYZ_TO_REC709 @ (sky.MS_SUN_IRRADIANCE @ sky.MS_SPECTRUM_TO_XYZ), 0)
    assert top[1] / (expected[1] / exact) == pytest.approx(1.0 / 1.9, rel=0.05)


@pytest.mark.parametrize("single", [False, True])
def test_a_disc_half_below_the_earths_edge_gives_half_its_light_from_its_upper_half(single):
    """Without an atmosphere the disc is uniform but for its limb: with its centre on the
    Earth's edge the upper half lights, half the light of a disc high up (the polar grid's
    sums to 1 %), from a direction above its centre."""
    altitude = 100.0
    edge = -sky.earth_angle(altitude)
    low = sky.sky_table(single, edge, 0.0, altitude, 0.0, 0.0, 0.0)
    high = sky.sky_table(single, 0.5, 0.0, altitude, 0.0, 0.0, 0.0)
    diameter = math.radians(2.0)
    half_lit, toward = sky.sun_disc_light(low, diameter)
    whole, _ = sky.sun_disc_light(high, diameter)
    if single:  # Single Scattering's disc is black once its top is below the horizon
        assert half_lit.max() == 0.0 or half_lit[1] > 0.0
    else:
        np.testing.assert_allclose(half_lit, 0.5 * whole, rtol=0.01)
        assert math.asin(toward[2]) > edge + 0.1 * diameter
    below = sky.sky_table(single, edge - diameter, 0.0, altitude, 0.0, 0.0, 0.0)
    assert sky.sun_disc_light(below, diameter) is None


def test_the_disc_light_goes_through_the_colour_nodes_sample_by_sample():
    table = sky.sky_table(False, 0.5, 0.0, 100.0, 1.0, 1.0, 1.0)
    plain, toward = sky.sun_disc_light(table, DIAMETER)
    halved, same = sky.sun_disc_light(table, DIAMETER, lambda c: 0.5 * c)
    np.testing.assert_allclose(halved, 0.5 * plain, rtol=1e-12)
    np.testing.assert_allclose(same, toward, atol=1e-12)


@pytest.mark.parametrize(("turbidity", "sun_zenith_deg"), [(2.0, 30.0), (5.0, 70.0)])
def test_preethams_zenith_is_its_zenith_luminance_and_chromaticity(turbidity, sun_zenith_deg):
    """Straight up, Perez's distribution is its own normalisation: Y is the paper's zenith
    luminance (kcd/m^2) times Cycles' 0.06, (4.0453 T - 4.9710) tan chi - 0.2155 T + 2.4192
    with chi = (4/9 - T/120)(pi - 2 theta_s), and x the zenith chromaticity's polynomial."""
    from engine.tracer.preetham import preetham_xyz

    theta = math.radians(sun_zenith_deg)
    sun = np.array([math.sin(theta), 0.0, math.cos(theta)])
    xyz = preetham_xyz(np.array([[0.0, 0.0, 1.0]]), sun, turbidity)[0]
    t = turbidity
    chi = (4.0 / 9.0 - t / 120.0) * (math.pi - 2.0 * theta)
    luminance = 0.06 * ((4.0453 * t - 4.9710) * math.tan(chi) - 0.2155 * t + 2.4192)
    x = (
        t * t * (0.00166 * theta**3 - 0.00375 * theta**2 + 0.00209 * theta)
        + t * (-0.02903 * theta**3 + 0.06377 * theta**2 - 0.03202 * theta + 0.00394)
        + (0.11693 * theta**3 - 0.21196 * theta**2 + 0.06052 * theta + 0.25886)
    )
    assert xyz[1] == pytest.approx(luminance, rel=1e-12)
    assert xyz[0] / xyz.sum() == pytest.approx(x, rel=1e-12)


def test_preethams_ground_shows_the_horizons_colour():
    """Zenith angles are clamped just above the horizon, so a direction below it reads the
    horizon's light at the same angle from the sun (90 degrees from a sun on the horizon
    along +X, for directions in the YZ plane)."""
    from engine.tracer.preetham import preetham_xyz

    sun = np.array([1.0, 0.0, 0.0])
    below = np.array([0.0, math.cos(0.5), -math.sin(0.5)])
    horizon = np.array([0.0, 1.0, 0.0])
    seen = preetham_xyz(np.stack([below, horizon]), sun, 3.0)
    np.testing.assert_allclose(seen[0], seen[1], rtol=1e-12)
    assert seen[0, 1] > 0.0
