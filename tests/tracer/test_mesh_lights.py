"""Mesh lights (emissive triangles) against closed forms: Lambert's polygon formula.

A plane z = 0 (Kd, black world) seen from straight above, lit by emissive triangles of
radiance L emitting from both sides, as Cycles' mesh lights do: E = L * E/L(polygon).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import scenes
from scenes import area_light, diffuse, grid_plane, materials, ortho_down, render, settings
from test_direct_lighting import KD, lambert, polygon_irradiance_factor, render_plane

from engine.tracer.scene import AreaShape, Light, LightType

RADIANCE = 3.0
SQUARE = np.array([[-1.0, -1.0, 2.0], [1.0, -1.0, 2.0], [1.0, 1.0, 2.0], [-1.0, 1.0, 2.0]])


def mesh_light(triangles, radiance=RADIANCE, **kw) -> Light:
    return Light(LightType.MESH, (1.0, 1.0, 1.0), radiance, np.eye(4), triangles=triangles, **kw)


def square_triangles(corners=SQUARE, flip=False) -> np.ndarray:
    a, b, c, d = corners
    tris = np.array([[a, b, c], [a, c, d]])
    return tris[:, [0, 2, 1]] if flip else tris


def test_an_emissive_square_gives_lamberts_polygon_irradiance():
    """1024 stratified samples: within 2 % per pixel, 0.3 % on average (the sampled estimate
    has a relative standard deviation of about 0.15 here, so 3 sigma / 32 = 1.4 %)."""
    got, p = render_plane(mesh_light(square_triangles()), shadow_samples=1024, size=16, scale=3.0)
    want = lambert(RADIANCE * polygon_irradiance_factor(SQUARE, p))
    error = np.abs(got / want - 1.0)
    assert error.max() < 0.02 and error.mean() < 0.003, (error.max(), error.mean())


def test_mesh_lights_emit_from_both_sides():
    """Facing the floor or facing away, the square gives the same light (to sampling noise:
    turned triangles place their samples differently)."""
    front, _ = render_plane(mesh_light(square_triangles()), shadow_samples=1024, size=8)
    back, _ = render_plane(mesh_light(square_triangles(flip=True)), shadow_samples=1024, size=8)
    assert np.abs(back / front - 1.0).max() < 0.02


def test_triangles_are_picked_by_area():
    """A 2 x 2 square and a small far triangle: the sum of both polygons' irradiance."""
    small = np.array([[3.0, 3.0, 1.0], [3.5, 3.0, 1.0], [3.0, 3.5, 1.0]])
    tris = np.concatenate([square_triangles(), small[None]])
    got, p = render_plane(mesh_light(tris), shadow_samples=1024, size=16, scale=6.0)
    want = lambert(
        RADIANCE * (polygon_irradiance_factor(SQUARE, p) + polygon_irradiance_factor(small, p))
    )
    error = np.abs(got / want - 1.0)
    assert error.mean() < 0.005, error.mean()


def test_a_mesh_light_matches_the_area_light_of_the_same_radiance():
    """Cycles: an area light of power P emits L = P / (pi A); the same square as triangles of
    radiance L lights the floor alike (to sampling noise, the area light being exact)."""
    area = area_light(
        (0.0, 0.0, 2.0), (0.0, 0.0, -1.0), RADIANCE * np.pi * 4.0, AreaShape.SQUARE, 2.0
    )
    a, _ = render_plane(area, size=16, scale=3.0)
    m, _ = render_plane(mesh_light(square_triangles()), shadow_samples=1024, size=16, scale=3.0)
    assert np.abs(m / a - 1.0).mean() < 0.003


def test_a_closed_emitter_lights_the_floor_below_it_with_its_bottom_face_only():
    """An emissive cube above the floor's centre: from there the cube's own bottom face hides
    its sides and top (the cube casts shadows), so the floor gets the bottom square's light,
    to sampling noise; seen through (no shadows) the rest adds more than 10 %."""
    box = scenes.box_mesh((-0.5, -0.5, 1.0), (0.5, 0.5, 2.0))
    light = mesh_light(box.vertices[box.triangles])
    corners = np.array([[-0.5, -0.5, 1.0], [0.5, -0.5, 1.0], [0.5, 0.5, 1.0], [-0.5, 0.5, 1.0]])
    bottom = lambert(RADIANCE * polygon_irradiance_factor(corners, np.zeros((1, 3))))[0]

    def centre(casts_shadows: bool) -> np.ndarray:
        cube = replace(box, visible_to_camera=False, casts_shadows=casts_shadows)
        floor = grid_plane(-9, -9, 9, 9)
        sc = scenes.scene(
            ortho_down((0.0, 0.0), 5.0, 0.2),
            materials(diffuse(tuple(KD))),
            [floor, cube],
            lights=[light],
        )
        img, _ = render(sc, settings(3, 3, shadow_samples=4096))
        return img.rgba[1, 1, :3]

    assert np.abs(centre(True) / bottom - 1.0).max() < 0.03
    assert (centre(False) > 1.1 * bottom).all()


def test_zero_area_and_non_finite_emitting_triangles_are_dropped_and_counted():
    bad = np.array(
        [[[0, 0, 2.0], [1, 0, 2.0], [2, 0, 2.0]], [[np.nan, 0, 2], [1, 0, 2], [0, 1, 2]]]
    )
    tris = np.concatenate([square_triangles(), bad])
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, 3.0), materials(diffuse()), [grid_plane(-9, -9, 9, 9)]
    )
    sc.lights = [mesh_light(tris)]
    img, renderer = render(sc, settings(4, 4))
    assert renderer.validation.counts["bad_emitter"] == 2
    assert np.isfinite(img.rgba).all() and img.rgba[..., 0].min() > 0.0


def test_a_mesh_light_without_triangles_costs_no_rays():
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, 3.0), materials(diffuse()), [grid_plane(-9, -9, 9, 9)]
    )
    sc.lights = [mesh_light(np.zeros((0, 3, 3)))]
    _, renderer = render(sc, settings(4, 4))
    assert renderer.stats.rays["shadow"] == 0
    assert replace(sc.lights[0]).is_soft


def split_square(corners: np.ndarray, cells: int) -> np.ndarray:
    """The square ``corners`` (4, 3) as 2 cells^2 triangles."""
    a, b, _, d = corners
    tris = []
    for i in range(cells):
        for j in range(cells):
            p00 = a + (b - a) * i / cells + (d - a) * j / cells
            p10, p01 = p00 + (b - a) / cells, p00 + (d - a) / cells
            p11 = p10 + (d - a) / cells
            tris += [[p00, p10, p11], [p00, p11, p01]]
    return np.array(tris)


@pytest.mark.parametrize("cells", [1, 3])
def test_emitters_of_several_colours_share_one_light_picked_by_power(cells):
    """A red square and a dimmer blue one in one mesh light: each channel gets its own
    square's polygon irradiance. With 4 triangles the light is exact (Lambert's formula per
    triangle and channel); with 36 the samples pick triangles by power (the blue square, 6 %
    of the power, gets about 250 of 4096 samples), within 1 % on average."""
    left = SQUARE + (-1.5, 0.0, 0.0)
    right = SQUARE * (0.5, 0.5, 1.0) + (1.5, 0.0, 0.0)
    reds, blues = split_square(left, cells), split_square(right, cells)
    tris = np.concatenate([reds, blues])
    radiance = np.array([[4.0, 0.0, 0.0]] * len(reds) + [[0.0, 0.0, 1.0]] * len(blues))
    light = mesh_light(tris, radiance=1.0, triangle_radiance=radiance)
    got, p = render_plane(light, shadow_samples=4096 if cells > 1 else 16, size=8, scale=6.0)
    want = np.zeros_like(got)
    want[..., 0] = KD[0] / np.pi * 4.0 * polygon_irradiance_factor(left, p)
    want[..., 2] = KD[2] / np.pi * 1.0 * polygon_irradiance_factor(right, p)
    assert got[..., 1].max() == 0.0
    for c in (0, 2):
        error = np.abs(got[..., c] / want[..., c] - 1.0)
        assert error.mean() < (0.01 if cells > 1 else 1e-6), (c, error.mean())


def test_one_radiance_for_all_triangles_is_the_plain_colour():
    radiance = np.full((2, 3), 0.5) * (1.0, 2.0, 4.0)
    tinted, _ = render_plane(mesh_light(square_triangles(), 1.0, triangle_radiance=radiance))
    plain = mesh_light(square_triangles(), 1.0)
    plain.color = (0.5, 1.0, 2.0)
    expected, _ = render_plane(plain)
    np.testing.assert_allclose(tinted, expected, rtol=1e-12)


@pytest.mark.parametrize("cells", [1, 3])
@pytest.mark.parametrize("tilt_deg", [0.0, 37.0, 66.0])
def test_an_emissive_diffuse_surface_does_not_light_itself(tilt_deg, cells):
    """A tilted emissive plane with a diffuse colour, alone: it shows its emission only. Its
    own triangles (and coplanar ones) are in its plane, where rounding puts hit points a
    hair below it and would make them fill its sky (a single quad tilted 37 degrees showed
    1.8 on one of its two triangles before samples had to lie above the hit's plane)."""
    turn = scenes.rotation((1.0, 0.3, 0.0), np.radians(tilt_deg))
    plane = scenes.moved(grid_plane(-2, -2, 2, 2, cells=cells), turn)
    light = mesh_light(plane.vertices[plane.triangles], radiance=1.0)
    row = diffuse((0.8, 0.8, 0.8), emission=(1.0, 1.0, 1.0))
    eye = turn[:3, :3] @ np.array([0.0, 0.0, 5.0])
    cam = scenes.ortho_camera(scenes.look_at(eye, (0, 0, 0), up=(0, 1, 0.2)), 3.0)
    sc = scenes.scene(cam, materials(row), [plane], lights=[light])
    img, _ = render(sc, settings(32, 32, shadow_samples=64))
    np.testing.assert_allclose(img.rgba[..., :3], 1.0, rtol=1e-6)


def test_a_triangle_below_the_geometric_plane_adds_no_exact_light():
    """A smooth receiver (shading normal tilted 40 degrees off its geometric one) under a
    blue square, with a red triangle below its geometric plane but above its shading plane:
    the red triangle reaches the point only through the surface, so neither the samples nor
    the exact formula may count it (the exact path falls back to the samples there)."""
    from engine.tracer.shading import Lighting, MaterialTerms, ShadingPoints, shade
    from engine.tracer.stats import Stats

    below = np.array([[[1.0, -1.0, -0.2], [1.0, 1.0, -0.2], [1.5, 0.0, -0.6]]])
    tris = np.concatenate([below, square_triangles()])
    radiance = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 1.0]])
    light = mesh_light(tris, radiance=1.0, triangle_radiance=radiance)
    row = materials(diffuse((1.0, 1.0, 1.0)))
    lighting = Lighting(MaterialTerms.of(row, np.zeros(3)), [light], None, 256, 1)
    tilt = np.radians(40.0)
    one = np.zeros((1, 3))
    points = ShadingPoints(
        p=one,
        shadow_base=one,
        p_error=np.full((1, 3), 1e-7),
        ng=np.array([[0.0, 0.0, 1.0]]),
        ns=np.array([[np.sin(tilt), 0.0, np.cos(tilt)]]),
        view=np.array([[0.0, 0.0, 1.0]]),
        material=np.zeros(1, np.int64),
        sphere=np.full(1, -1),
        pixel=np.zeros(1, np.int64),
        sample=np.zeros(1, np.int64),
        depth=0,
    )
    radiance_out = shade(points, lighting, Stats())[0]
    assert radiance_out[0] == 0.0 and radiance_out[2] > 0.0


@pytest.mark.parametrize(
    ("with_geometry", "seed"), [(False, 0), *((True, seed) for seed in range(6))]
)
def test_an_emissive_sphere_gives_the_closed_form_irradiance(with_geometry, seed):
    """A sphere of radiance L and radius r at height h lights the floor point below it at
    distance d (from the centre) with E = pi L (r/d)^2 cos, the whole sphere above the
    horizon; the analytic sphere itself, in the scene, must not shadow its own light,
    whatever samples fall near its silhouette (seeds)."""
    h, r, radiance = 2.0, 0.5, 3.0
    light = Light(
        LightType.SPHERE, (1.0, 1.0, 1.0), radiance, scenes.translation((0.0, 0.0, h)), radius_m=r
    )
    sph = None
    if with_geometry:  # a caster, hidden from the camera (which looks down through it)
        sph = replace(
            scenes.spheres([(0.0, 0.0, h)], [r], [0]), visible_to_camera=np.zeros(1, bool)
        )
    cam = ortho_down((0.0, 0.0), 5.0, 3.0)
    sc = scenes.scene(
        cam, materials(diffuse(tuple(KD))), [grid_plane(-9, -9, 9, 9)], sph=sph, lights=[light]
    )
    size = 16
    img, renderer = render(sc, settings(size, size, shadow_samples=16, seed=seed))
    x, y = scenes.ortho_pixel_offsets(size, size, 3.0)
    d2 = x * x + y * y + h * h
    cos = h / np.sqrt(d2)
    want = KD[None, None, :] / np.pi * (np.pi * radiance * r * r / d2 * cos)[..., None]
    np.testing.assert_allclose(img.rgba[..., :3], want, rtol=1e-5)
    assert renderer.stats.rays["shadow"] > 0


def test_a_sphere_lights_samples_estimate_a_partly_hidden_sphere():
    """A receiver whose horizon cuts through the sphere (no exact value: NaN) takes the
    sampled estimate, sum of weight max(0, N.L): it must match L times the integral of
    max(0, N.w) over the cone the sphere subtends (a fine (theta, phi) grid here)."""
    from engine.tracer.lights import SPHERE_RIM, sample_light
    from engine.tracer.sampling import stratified_2d

    r, radiance = 0.5, 1.0
    light = Light(
        LightType.SPHERE, (1.0, 1.0, 1.0), radiance, scenes.translation((0, 0, 1.0)), radius_m=r
    )
    p = np.array([[2.0, 0.0, 0.8]])
    n = np.array([[0.0, 0.0, 1.0]])
    u, v = stratified_2d(np.zeros(1, np.int64), 0, 8192, 8)
    ls = sample_light(light, p, u, v, n)
    assert np.isnan(ls.exact_polygon[0])
    estimate = float((ls.weight * np.maximum(0.0, ls.direction[2])).sum())
    to_centre = np.array([-2.0, 0.0, 0.2])
    d = np.linalg.norm(to_centre)
    w = to_centre / d
    half = np.arcsin(r / d * (1.0 - SPHERE_RIM))
    theta = (np.arange(2000) + 0.5) / 2000 * half
    phi = (np.arange(2000) + 0.5) / 2000 * 2 * np.pi
    t_axis = np.cross(w, [0.0, 1.0, 0.0])
    t_axis /= np.linalg.norm(t_axis)
    s_axis = np.cross(w, t_axis)
    tt, pp = np.meshgrid(theta, phi, indexing="ij")
    dirs = (
        np.sin(tt)[..., None] * (np.cos(pp)[..., None] * t_axis + np.sin(pp)[..., None] * s_axis)
        + np.cos(tt)[..., None] * w
    )
    d_omega = np.sin(tt) * (half / 2000) * (2 * np.pi / 2000)
    reference = radiance * float((np.maximum(0.0, dirs[..., 2]) * d_omega).sum())
    assert estimate == pytest.approx(reference, rel=0.01)
