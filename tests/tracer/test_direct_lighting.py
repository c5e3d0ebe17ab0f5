"""Direct lighting of a Lambert plane against closed forms, pixel centre by pixel centre.

A plane z = 0 (Kd, no ambient, black world) is seen by an orthographic camera
looking straight down, so pixel (i, j) shows the world point (x_i, y_j, 0)
exactly (Blender's view plane; samples = 1 puts each ray through the pixel
centre). Each test evaluates Cycles' light units (blender_engine_notes.md §6)
at that point and compares.
"""

from __future__ import annotations

import dataclasses
from dataclasses import replace

import numpy as np
import pytest
import scenes
from scenes import (
    area_light,
    diffuse,
    grid_plane,
    materials,
    ortho_down,
    ortho_pixel_offsets,
    point_light,
    render,
    settings,
    spot_light,
    sun_light,
)

from engine.tracer.scene import AreaShape

SIZE = 32
ORTHO_SCALE = 4.0
KD = np.array([0.5, 0.25, 0.125])  # per channel, so RGB is checked too
RTOL = 1e-4


def render_plane(light, shadow_samples=16, seed=0, size=SIZE, scale=ORTHO_SCALE, camera_xy=(0, 0)):
    """Render the lit plane; returns (rgb (h, w, 3), world points (h, w, 3)). The light is
    hidden from the camera, whose view of the plane its surface would otherwise cover."""
    cam = ortho_down(camera_xy, 5.0, scale)
    light = dataclasses.replace(light, visible_to_camera=False)
    sc = scenes.scene(
        cam, materials(diffuse(tuple(KD))), [grid_plane(-20, -20, 20, 20, cells=4)], lights=[light]
    )
    img, _ = render(sc, settings(size, size, shadow_samples=shadow_samples, seed=seed))
    x, y = ortho_pixel_offsets(size, size, scale)
    p = np.stack([x + camera_xy[0], y + camera_xy[1], np.zeros_like(x)], axis=-1)
    assert np.isfinite(img.rgba).all()
    return img.rgba[..., :3].astype(np.float64), p


def lambert(irradiance_at_normal_incidence_times_cos: np.ndarray) -> np.ndarray:
    """Outgoing radiance Kd/pi * E * cos for every channel, (h, w, 3)."""
    return KD / np.pi * irradiance_at_normal_incidence_times_cos[..., None]


def point_irradiance(position, power_w, p):
    """E*cos on the plane (normal +Z) from an isotropic point of power P: P/(4 pi d^2) * cos."""
    d = np.asarray(position) - p
    d2 = (d * d).sum(-1)
    return power_w / (4 * np.pi * d2) * d[..., 2] / np.sqrt(d2), d / np.sqrt(d2)[..., None]


def polygon_irradiance_factor(corners: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Lambert's formula E/L = 1/2 sum_j Theta_j (n . Gamma_j) for a receiver with normal +Z.

    ``corners`` (k, 3) in order around the polygon; Theta_j is the angle the
    edge j subtends at p and Gamma_j the unit normal of the plane through p
    and the edge (Arvo, "Applications of Irradiance Tensors", eq. 1).
    """
    n = np.array([0.0, 0.0, 1.0])
    total = np.zeros(p.shape[:-1])
    for j in range(len(corners)):
        a = corners[j] - p
        b = corners[(j + 1) % len(corners)] - p
        a /= np.linalg.norm(a, axis=-1, keepdims=True)
        b /= np.linalg.norm(b, axis=-1, keepdims=True)
        theta = np.arccos(np.clip((a * b).sum(-1), -1, 1))
        g = np.cross(a, b)
        g /= np.linalg.norm(g, axis=-1, keepdims=True)
        total += theta * (g @ n)
    return 0.5 * np.abs(total)


def square_corner_factor(a: float, b: float, c: float) -> float:
    """E/L below the corner of an a x b rectangle parallel to the receiver at height c.

    The classic form factor (Howell's catalogue, configuration B-3) times pi.
    """
    x, y = a / c, b / c
    sx, sy = np.sqrt(1 + x * x), np.sqrt(1 + y * y)
    return 0.5 * (x / sx * np.arctan(y / sx) + y / sy * np.arctan(x / sy))


def test_point_light_irradiance_matches_inverse_square_law():
    light = point_light((0.3, -0.2, 2.0), 100.0)
    got, p = render_plane(light)
    e_cos, _ = point_irradiance(light.position, 100.0, p)
    np.testing.assert_allclose(got, lambert(e_cos), rtol=RTOL, atol=0)


def test_point_light_colour_scales_each_channel():
    light = point_light((0.0, 0.0, 2.0), 100.0, color=(1.0, 0.5, 0.25))
    got, p = render_plane(light)
    e_cos, _ = point_irradiance(light.position, 100.0, p)
    np.testing.assert_allclose(got, lambert(e_cos) * [1.0, 0.5, 0.25], rtol=RTOL, atol=0)


@pytest.mark.parametrize("tilt_deg", [0.0, 20.0], ids=["on_axis", "tilted"])
def test_spot_light_matches_point_law_times_cycles_smoothstep_blend(tilt_deg):
    size, blend = np.radians(60.0), 0.5
    axis = np.array([np.sin(np.radians(tilt_deg)), 0.0, -np.cos(np.radians(tilt_deg))])
    light = spot_light((0.1, 0.0, 2.0), axis, 100.0, size, blend)
    got, p = render_plane(light)
    e_cos, to_light = point_irradiance(light.position, 100.0, p)
    cos_a = -(to_light @ axis)
    cos_half = np.cos(size / 2)
    x = np.clip((cos_a - cos_half) / ((1 - cos_half) * blend), 0.0, 1.0)
    factor = x * x * (3 - 2 * x)
    want = lambert(e_cos * factor)
    inside, blending, outside = factor == 1.0, (factor > 0) & (factor < 1), factor == 0.0
    assert inside.sum() > 20 and blending.sum() > 40 and outside.sum() > 20  # all three zones seen
    clear = factor >= 0.01
    np.testing.assert_allclose(got[clear], want[clear], rtol=RTOL, atol=0)
    # Right at the cone's edge smoothstep is ~3x^2: a float32 hit point (1e-7 m) moves it by more
    # than 1e-4 relative, so there the bound is 1e-4 of the on-axis value.
    np.testing.assert_allclose(got[~clear], want[~clear], rtol=0, atol=RTOL * want.max())
    assert (got[outside] == 0.0).all()


def test_sun_irradiance_is_strength_times_cosine():
    theta = np.radians(60.0)
    light = sun_light((np.sin(theta), 0.3 * np.sin(theta), -np.cos(theta)), 3.0)
    got, p = render_plane(light)
    d = -light.direction
    want = lambert(np.full(p.shape[:2], 3.0 * d[2]))
    np.testing.assert_allclose(got, want, rtol=RTOL, atol=0)


def test_small_square_area_light_matches_point_source_radiance_law():
    """A 2 mm square of radiance P/(pi A): E*cos = P cos_l cos_r / (pi R^2) to O((a/R)^2) = 1e-6."""
    direction = np.array([0.3, 0.0, -1.0]) / np.hypot(0.3, 1.0)
    light = area_light((0.2, 0.1, 2.0), direction, 100.0, AreaShape.SQUARE, 0.002)
    got, p = render_plane(light)
    r = light.position - p
    r2 = (r * r).sum(-1)
    u = r / np.sqrt(r2)[..., None]
    cos_r, cos_l = u[..., 2], -(u @ direction)
    want = lambert(100.0 * cos_l * cos_r / (np.pi * r2))
    np.testing.assert_allclose(got, want, rtol=RTOL, atol=0)


@pytest.mark.parametrize(
    "shape,size_x,size_y",
    [
        (AreaShape.DISK, 1e-4, None),
        (AreaShape.ELLIPSE, 2e-4, 1e-4),
        (AreaShape.RECTANGLE, 2e-3, 1e-3),
    ],
    ids=["disk", "ellipse", "rectangle"],
)
def test_small_area_lights_of_every_shape_match_point_source_radiance_law(shape, size_x, size_y):
    """Radiance P/(pi A) over any small shape gives E*cos = P cos_l cos_r / (pi R^2).

    Disks and ellipses are sampled (16 points), and the integrand varies by about
    a/R across the light, so they are 0.1 mm across (variation 5e-5 < 1e-4);
    rectangles use the exact formula.
    """
    direction = np.array([0.0, -0.2, -1.0]) / np.hypot(0.2, 1.0)
    light = area_light((0.2, 0.1, 2.0), direction, 100.0, shape, size_x, size_y)
    got, p = render_plane(light)
    r = light.position - p
    r2 = (r * r).sum(-1)
    u = r / np.sqrt(r2)[..., None]
    want = lambert(100.0 * u[..., 2] * -(u @ direction) / (np.pi * r2))
    np.testing.assert_allclose(got, want, rtol=RTOL, atol=0)


def test_lambert_polygon_oracle_agrees_with_rectangle_form_factor():
    """The test's own oracle, checked on axis against the corner form factor (4 corners)."""
    on_axis = polygon_irradiance_factor(
        np.array([[-1, -1, 2], [1, -1, 2], [1, 1, 2], [-1, 1, 2.0]]), np.zeros((1, 3))
    )
    assert on_axis[0] == pytest.approx(4 * square_corner_factor(1.0, 1.0, 2.0), rel=1e-12)


def test_large_square_area_light_equals_exact_form_factor():
    """2 x 2 m, 100 W at h = 2: L = P/(pi A); E = L * (Lambert's polygon formula), per pixel."""
    light = area_light((0.0, 0.0, 2.0), (0.0, 0.0, -1.0), 100.0, AreaShape.SQUARE, 2.0)
    got, p = render_plane(light, scale=8.0)
    m = light.matrix
    corners = np.array(
        [
            m[:3, 3] + sx * m[:3, 0] + sy * m[:3, 1]
            for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))
        ]
    )
    radiance = 100.0 / (np.pi * 4.0)
    want = lambert(radiance * polygon_irradiance_factor(corners, p))
    np.testing.assert_allclose(got, want, rtol=1e-6, atol=0)
    # Cycles 5.3 measured 0.952765 for Kd = 0.5 right below the centre (blender_engine_notes §6.3).
    centre = 0.5 / np.pi * radiance * 4 * square_corner_factor(1.0, 1.0, 2.0)
    assert centre == pytest.approx(0.952765, rel=1e-5)


def test_rectangle_area_light_equals_exact_form_factor_off_axis():
    direction = np.array([0.2, -0.1, -1.0])
    light = area_light((0.5, 0.0, 1.5), direction, 60.0, AreaShape.RECTANGLE, 1.0, 0.5)
    got, p = render_plane(light, scale=3.0)
    m = light.matrix
    ax, ay = m[:3, 0] * 1.0, m[:3, 1] * 0.5
    corners = np.array(
        [m[:3, 3] + 0.5 * (sx * ax + sy * ay) for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
    )
    radiance = 60.0 / (np.pi * 0.5)
    want = lambert(radiance * polygon_irradiance_factor(corners, p))
    np.testing.assert_allclose(got, want, rtol=1e-6, atol=0)


def disk_relative_std(h: float, radius: float) -> float:
    """Relative standard deviation of the per-sample estimate A cos_l cos_r / d^2 on axis.

    With uniform area sampling the estimate is A h^2 / (h^2 + rho^2)^2 at radius rho;
    its moments over the disk follow from integrating in rho (closed form below).
    """
    # mean = (1/(pi R^2)) int_0^R A h^2 / (h^2 + rho^2)^2 2 pi rho drho = A / (h^2 + R^2)
    area = np.pi * radius**2
    mean = area / (h * h + radius**2)
    # E[f^2] = (A^2 h^4 / R^2) int_0^R 2 rho / (h^2+rho^2)^4 drho = A^2 h^4/(3 R^2) (h^-6 - (h^2+R^2)^-3)
    second = area**2 * h**4 / (3 * radius**2) * (h**-6 - (h * h + radius**2) ** -3)
    return float(np.sqrt(second - mean * mean) / mean)


@pytest.mark.parametrize("samples", [16, 64, 1024])
def test_disk_area_light_converges_to_analytic_on_axis_irradiance(samples):
    """E = L pi R^2 / (h^2 + R^2) below the centre of a disk of radius R (diameter 2 m, h = 2).

    Tolerance: the shadow samples are a rotated low-discrepancy set, which is
    never worse than independent sampling here, so the on-axis estimate must lie
    within 3 standard errors of plain Monte Carlo, 3 sigma_rel / sqrt(N), for
    every one of 8 seeds: sigma_rel = 0.129 here, so 9.7 % at N = 16 and 1.2 % at
    N = 1024 (the pre-4.0 P/(4A) law or a missing cosine would be off by > 20 %).
    """
    h, radius, power = 2.0, 1.0, 100.0
    light = area_light((0.0, 0.0, h), (0.0, 0.0, -1.0), power, AreaShape.DISK, 2 * radius)
    radiance = power / (np.pi * np.pi * radius**2)
    want = KD / np.pi * radiance * np.pi * radius**2 / (h * h + radius**2)
    tolerance = 3 * disk_relative_std(h, radius) / np.sqrt(samples)
    errors = []
    for seed in range(8):
        got, p = render_plane(light, shadow_samples=samples, seed=seed, size=3, scale=0.3)
        assert np.allclose(p[1, 1], 0.0)  # the centre pixel sits exactly on the axis
        errors.append(np.abs(got[1, 1] / want - 1).max())
    assert max(errors) <= tolerance, (errors, tolerance)


@pytest.mark.parametrize("samples", [64, 1024])
def test_soft_point_light_converges_to_disk_irradiance_on_axis(samples):
    """Radius r: a disk of radiance P/(4 pi^2 r^2) facing the point, so E = P/(4 pi (d^2 + r^2)).

    The estimate is the uniform-disk one of the area-light test (same sigma), so the
    same 3-sigma Monte Carlo bound applies. Cycles 5.3: ratio d^2/(d^2 + r^2) = 0.941
    at r = 0.5, d = 2 (blender_engine_notes §6.3).
    """
    d, radius, power = 2.0, 0.5, 100.0
    light = point_light((0.0, 0.0, d), power, radius_m=radius)
    want = KD / np.pi * power / (4 * np.pi * (d * d + radius**2))
    tolerance = 3 * disk_relative_std(d, radius) / np.sqrt(samples)
    for seed in range(4):
        got, _ = render_plane(light, shadow_samples=samples, seed=seed, size=3, scale=0.3)
        assert np.abs(got[1, 1] / want - 1).max() <= tolerance


def cone_cos_relative_std(half_angle: float) -> float:
    """Relative std of cos(theta) for directions uniform in a cone (about the normal)."""
    c = np.cos(half_angle)
    mean, second = (1 + c) / 2, (1 + c + c * c) / 3
    return float(np.sqrt(second - mean * mean) / mean)


@pytest.mark.parametrize("angle_deg", [30.0, 90.0])
def test_sun_with_angle_still_delivers_strength_at_normal_incidence(angle_deg):
    """Cycles: a sun of strength S and angle a is a disk of radiance S/(pi sin^2(a/2)), so
    E = L * integral of cos over the cone = L pi sin^2(a/2) = S facing it, whatever the angle."""
    half = np.radians(angle_deg) / 2
    samples = 1024
    got, _ = render_plane(sun_light((0, 0, -1), 3.0, angle_rad=2 * half), samples, size=3)
    want = KD / np.pi * 3.0
    tolerance = 3 * cone_cos_relative_std(half) / np.sqrt(samples)
    assert np.abs(got[1, 1] / want - 1).max() <= tolerance


def test_area_light_emits_from_its_front_side_only():
    light = area_light((0.0, 0.0, 1.0), (0.0, 0.0, 1.0), 100.0, AreaShape.SQUARE, 1.0)  # faces up
    got, _ = render_plane(light)
    assert (got == 0.0).all()
    light = area_light((0.0, 0.0, 1.0), (0.0, 0.0, 1.0), 100.0, AreaShape.DISK, 1.0)
    got, _ = render_plane(light)
    assert (got == 0.0).all()


@pytest.mark.parametrize("spread_deg", [170.0, 90.0, 30.0, 5.0, 2.0])
def test_an_area_lights_spread_narrows_its_light_and_keeps_its_power(spread_deg):
    """Cycles' soft box: the factor on light leaving at angle a, integrated against cos a
    over the hemisphere, keeps the open light's pi; it is 0 beyond half the spread."""
    from engine.tracer.lights import spread_factor

    a = np.linspace(0.0, np.pi / 2, 200001)[:-1] + np.pi / 4 / 200000
    factor = spread_factor(np.cos(a), np.radians(spread_deg))
    power = np.sum(2 * np.pi * np.cos(a) * np.sin(a) * factor) * (np.pi / 2 / 200000)
    assert power == pytest.approx(np.pi, rel=2e-3)
    assert (factor[a > np.radians(spread_deg) / 2 + 1e-6] == 0.0).all()


def spread_irradiance_grid(light, p: np.ndarray) -> np.ndarray:
    """E / L on the floor (normal +Z) below an area light with a spread, by a 1000 x 1000
    midpoint grid over the light: sum of spread(cos_l) cos_l cos_r / d^2 dA."""
    from engine.tracer.lights import area_axes, spread_factor

    ax, ay, normal, area = area_axes(light)
    cells = 1000
    s = (np.arange(cells) + 0.5) / cells - 0.5
    gx, gy = np.meshgrid(s, s, indexing="ij")
    grid = light.position + gx[..., None] * ax + gy[..., None] * ay
    on_light = np.ones(gx.shape, bool)
    if light.shape in (AreaShape.DISK, AreaShape.ELLIPSE):
        on_light = 4.0 * (gx * gx + gy * gy) <= 1.0
        area = area * 4.0 / np.pi  # the grid covers the bounding square
    out = []
    for point in p:
        d = grid - point
        r2 = (d * d).sum(-1)
        cos_r = d[..., 2] / np.sqrt(r2)
        cos_l = np.maximum(-(d @ normal) / np.sqrt(r2), 0.0)
        factor = spread_factor(cos_l, light.spread_rad)
        contribution = factor * cos_l * np.maximum(cos_r, 0.0) / r2
        out.append(contribution[on_light].sum() * area / cells**2)
    return np.array(out)


@pytest.mark.parametrize(
    "direction, shape",
    [
        ((0.0, 0.0, -1.0), AreaShape.SQUARE),
        ((0.2, 0.1, -1.0), AreaShape.SQUARE),
        ((0.2, 0.1, -1.0), AreaShape.DISK),
    ],
    ids=["straight down", "tilted", "tilted disk"],
)
def test_a_narrow_spread_is_sampled_where_its_light_can_reach(direction, shape):
    """A 10 degree soft box, 1 m square or disk at 1.5 m (straight down, or tilted and so
    turned off the world axes): only a 0.26 m wide part of the light reaches a floor point, and the
    samples go there (as Cycles clamps them for rectangles), so 64 shadow samples give the
    fine-grid integral within 5 % per pixel and 1.5 % on average where the light is at least
    5 % of its peak (uniform samples over the whole light were up to 32 % off). The disk
    samples its window uniformly and drops those off the disk: within 10 % and 3 % (113 %
    and 28 % over the whole disk)."""
    spread = np.radians(10.0)
    light = area_light((0.0, 0.0, 1.5), direction, 100.0, shape, 1.0)
    # Blender's matrices are float32: the axes meet at right angles only to its rounding
    light = replace(light, spread_rad=spread, matrix=light.matrix.astype(np.float32) * 1.0)
    got, p = render_plane(light, shadow_samples=64, size=6, scale=0.8)
    factor = spread_irradiance_grid(light, p.reshape(-1, 3)).reshape(p.shape[:2])
    from engine.tracer.lights import area_axes

    _, _, _, area = area_axes(light)
    want = KD / np.pi * (100.0 / (np.pi * area)) * factor[..., None]
    lit = want[..., 0] > 0.05 * want.max()
    error = np.abs(got[lit] / want[lit] - 1.0)
    worst, mean = (0.05, 0.015) if shape == AreaShape.SQUARE else (0.1, 0.03)
    assert error.max() < worst and error.mean() < mean, (error.max(), error.mean())
