"""Issue 4, case 12: extreme materials through the renderer's normal pipeline.

Blinn-Phong shininess 1 to 1e9 is finite and equals the closed-form normalised
peak ``Ks r lobe E cos`` (scenes.highlight_lobe) (engine/tracer/shading.py) where the
half-vector is the normal, stays finite and below the peak 1e-4 rad off it, and
is exactly 0 once the light is at or below the horizon. Kd, Ks and mirror at 0
and 1 add up to the diffuse and highlight closed forms plus a render of what
the mirror sees; alpha 1 casts no refraction rays whatever the ior, alpha 0 with
ior 1 and constant Fresnel is invisible, and alpha 0 glass conserves a uniform
background. Every test also checks that no output value is NaN or Inf.
"""

from __future__ import annotations

import numpy as np
import pytest
import scenes
from numerics_support import assert_finite, render_checked
from scenes import (
    diffuse,
    emissive,
    grid_plane,
    highlight_lobe,
    look_at,
    materials,
    ortho_camera,
    ortho_down,
    ortho_pixel_offsets,
    perspective_camera,
    point_light,
    settings,
    sun_light,
)

from engine.tracer.lobes import view_albedo_ratio
from engine.tracer.scene import Camera, FresnelMode, Projection, World

SHININESS = [1.0, 10.0, 1e3, 1e6, 1e9]
PEAK_RTOL = 1e-6  # the bound at the exact mirror configuration
# 1e-4 rad off the peak N.H = cos(1e-4) is known to a few ulp (1e-16), which e = 1e9
# amplifies to ~3e-7 relative.
OFF_PEAK_RTOL = 1e-5
OFF_PEAK_RAD = 1e-4
# Float64 terms summed into float32 pixels at hit points rebuilt from Embree's float32
# barycentrics (~1e-7 of the distance off): measured up to 4.4e-7.
TERMS_RTOL = 2e-6
FLOAT32_ULP = 2.0**-23  # relative spacing of float32 values (pixels are stored as float32)
BLACK = (0.0, 0.0, 0.0)
BACKGROUND = (0.1, 0.2, 0.3)


def lobe_peak(
    ks: np.ndarray, e: float, irradiance_cos: float, n_dot_l: float, n_dot_v: float
) -> np.ndarray:
    """The microfacet highlight at N.H = 1, ``Ks r lobe E cos`` (scenes.highlight_lobe), r
    the lobe's view albedo ratio at N.V (checked against quadrature in test_lobes.py)."""
    ratio = float(view_albedo_ratio(np.array(e), np.array(n_dot_v)))
    lobe = float(highlight_lobe(e, 1.0, n_dot_l, n_dot_v))
    return np.asarray(ks, np.float64) * ratio * lobe * irradiance_cos


def rgb(image) -> np.ndarray:
    return image.rgba[..., :3].astype(np.float64)


# --- shininess ---------------------------------------------------------------------------------


@pytest.mark.parametrize("shininess", SHININESS)
def test_point_lit_highlight_equals_the_normalised_peak_at_the_mirror_pixel(shininess):
    """Perspective camera at (-3, 0, 4) and a point light at (3, 0, 4) look at the origin
    of the plane z = 0: the centre pixel's ray hits (0, 0, 0), where L and V are mirror
    images about the normal, so H = N and the pixel is the peak, E = P/(4 pi 5^2), cos 0.8."""
    power, ks = 100.0, np.array([0.25, 0.5, 1.0])
    mat = materials(diffuse(BLACK, ks=tuple(ks), shininess=shininess))
    cam = perspective_camera(look_at((-3.0, 0.0, 4.0), (0.0, 0.0, 0.0)))
    # 0.5 m cells, no edge or vertex through the origin: the hit point rebuilt from float32
    # barycentrics errs in proportion to the cell (5 m cells: 6.4e-7 relative at e = 1e9).
    plane = grid_plane(-4.25, -3.4, 5.75, 6.6, cells=20)
    sc = scenes.scene(cam, mat, [plane], lights=[point_light((3.0, 0.0, 4.0), power)])
    image, _ = render_checked(sc, settings(9, 9))
    want = lobe_peak(ks, shininess, power / (4.0 * np.pi * 25.0) * 0.8, 0.8, 0.8)  # H = N
    got = rgb(image)[4, 4]
    np.testing.assert_allclose(got, want, rtol=PEAK_RTOL, atol=0.0)


SUN_STRENGTH = 3.0
VIEW_ANGLE = np.radians(35.0)  # the orthographic view's angle from the normal
SUN_KS = (0.3, 0.6, 0.9)


def toward(angle_from_normal: float) -> np.ndarray:
    """Unit vector in the xz-plane ``angle_from_normal`` from +Z, tilted toward -X."""
    return np.array([-np.sin(angle_from_normal), 0.0, np.cos(angle_from_normal)])


def sun_highlight(shininess: float, toward_sun: np.ndarray, ks=SUN_KS, kd=BLACK):
    """Orthographic view from VIEW_ANGLE (x > 0 side) and a sun in direction ``toward_sun``
    (from the surface), so every pixel has the same L, V and N.H; returns the image."""
    to_viewer = np.array([np.sin(VIEW_ANGLE), 0.0, np.cos(VIEW_ANGLE)])
    mat = materials(diffuse(kd, ks=ks, shininess=shininess))
    cam = ortho_camera(look_at(5.0 * to_viewer, (0.0, 0.0, 0.0)), 1.0)
    light = sun_light(-toward_sun, SUN_STRENGTH)
    sc = scenes.scene(cam, mat, [grid_plane(-20, -20, 20, 20)], lights=[light])
    image, _ = render_checked(sc, settings(8, 8))
    return image


@pytest.mark.parametrize("shininess", SHININESS)
def test_sun_lit_highlight_equals_the_normalised_peak_in_every_pixel(shininess):
    """Sun at the mirror direction of an orthographic view: N.H = 1 in every pixel."""
    image = sun_highlight(shininess, toward(VIEW_ANGLE))
    cos_v = np.cos(VIEW_ANGLE)
    want = lobe_peak(SUN_KS, shininess, SUN_STRENGTH * cos_v, cos_v, cos_v)
    got = rgb(image)
    np.testing.assert_allclose(got, np.broadcast_to(want, got.shape), rtol=PEAK_RTOL, atol=0.0)


@pytest.mark.parametrize("shininess", [*SHININESS, 1e12, 1e300])
def test_highlight_1e_4_rad_off_the_peak_is_finite_below_it_and_on_the_lobe(shininess):
    """The sun turned 2e-4 rad past the mirror direction tilts H by 1e-4 rad off N: the pixel
    is the lobe's value at N.H = 1 for that light and view times ``cos(1e-4)^e`` (exp(-5)
    at e = 1e9, 0 at 1e12 and 1e300) and never above it."""
    light_angle = VIEW_ANGLE + 2.0 * OFF_PEAK_RAD
    got = rgb(sun_highlight(shininess, toward(light_angle)))
    # cos(d)^e = exp(e log1p(-2 sin^2(d/2))), accurate where cos(d) - 1 would cancel.
    falloff = np.exp(shininess * np.log1p(-2.0 * np.sin(0.5 * OFF_PEAK_RAD) ** 2))
    cos_l, cos_v = np.cos(light_angle), np.cos(VIEW_ANGLE)
    peak = lobe_peak(SUN_KS, shininess, SUN_STRENGTH * cos_l, cos_l, cos_v)
    want = peak * falloff
    # float32 pixels: round-to-nearest may lift a value by half an ulp, 2^-24 relative.
    assert (got <= peak * (1.0 + 0.5 * FLOAT32_ULP)).all(), (got.max(), peak)
    np.testing.assert_allclose(got, np.broadcast_to(want, got.shape), rtol=OFF_PEAK_RTOL, atol=0.0)


@pytest.mark.parametrize("elevation", [0.0, -1e-4, -0.5], ids=["horizon", "just_below", "below"])
@pytest.mark.parametrize("shininess", SHININESS)
def test_light_at_or_below_the_horizon_gives_exactly_zero(shininess, elevation):
    """cos(N, L) <= 0: no Lambert term and no highlight, exactly, even with N.H near 1."""
    toward_sun = np.array([-np.cos(elevation), 0.0, np.sin(elevation)])  # z = 0 exactly at 0
    image = sun_highlight(shininess, toward_sun, ks=(1.0, 1.0, 1.0), kd=(1.0,) * 3)
    assert (rgb(image) == 0.0).all(), rgb(image).max()


# --- Kd, Ks and mirror at 0 and 1 --------------------------------------------------------------

SIZE = 16
ORTHO_SCALE = 4.0  # pixel size 0.25 m: pixel centres at odd multiples of 0.125 m
HEIGHT = 5.0
LIGHT_POS = np.array([0.7, -0.4, 1.3])
POWER = 40.0
TERM_SHININESS = 20.0
# Emissive marker squares (edges on the 0.25 m grid, between pixel centres), colours.
MARKERS = [
    ((-1.0, -1.5, 0.0, 0.0), (0.9, 0.1, 0.2)),
    ((0.0, -1.5, 1.0, 0.0), (0.1, 0.8, 0.3)),
    ((0.5, 1.0, 1.25, 1.5), (0.2, 0.3, 0.95)),
]
MARKER_HEIGHT = 2.0


def marker_meshes(first_material: int, z: float, camera_sees: bool) -> list:
    meshes = []
    for k, ((x0, y0, x1, y1), _) in enumerate(MARKERS):
        mesh = grid_plane(x0, y0, x1, y1, z=z, material=first_material + k, name=f"marker{k}")
        mesh.visible_to_camera = camera_sees
        mesh.casts_shadows = False
        meshes.append(mesh)
    return meshes


def marker_rows() -> list[dict]:
    return [emissive(colour) for _, colour in MARKERS]


def world(film_transparent: bool = False) -> World:
    return World(background=BACKGROUND, ambient=BLACK, camera_sees_background=not film_transparent)


def plane_scene(surface: dict, markers_z: float, markers_seen_by_camera: bool, film=False):
    """The plane z = 0 (material ``surface``) under an orthographic camera looking down, a
    point light and the emissive markers at ``markers_z``."""
    mats = materials(surface, *marker_rows())
    # 2.5 m cells whose edges and diagonals pass no pixel centre.
    plane = grid_plane(-10.3, -10.1, 9.7, 9.9, cells=8)
    meshes = [plane, *marker_meshes(1, markers_z, markers_seen_by_camera)]
    cam = ortho_down((0.0, 0.0), HEIGHT, ORTHO_SCALE)
    return scenes.scene(
        cam, mats, meshes, lights=[point_light(LIGHT_POS, POWER)], world=world(film)
    )


def plane_points() -> np.ndarray:
    """World points (SIZE, SIZE, 3) the pixel centres of the downward camera see on z = 0."""
    x, y = ortho_pixel_offsets(SIZE, SIZE, ORTHO_SCALE)
    return np.stack([x, y, np.zeros_like(x)], axis=-1)


def diffuse_and_highlight() -> tuple[np.ndarray, np.ndarray]:
    """Float64 closed forms (SIZE, SIZE) of Kd = 1 Lambert and Ks = 1 Blinn-Phong on the plane."""
    to_light = LIGHT_POS - plane_points()
    d2 = (to_light**2).sum(axis=-1)
    d = np.sqrt(d2)
    irradiance_cos = POWER / (4.0 * np.pi * d2) * to_light[..., 2] / d
    half = to_light / d[..., None] + np.array([0.0, 0.0, 1.0])  # L + V
    n_dot_h = half[..., 2] / np.linalg.norm(half, axis=-1)
    lobe = highlight_lobe(TERM_SHININESS, n_dot_h, to_light[..., 2] / d, 1.0)  # V = N
    return irradiance_cos / np.pi, lobe * irradiance_cos


def mirror_view() -> np.ndarray:
    """What a mirror at z = 0 shows the downward camera: the markers rendered by the mirror
    image of the camera (at z = -HEIGHT, looking up, world Y flipped), rows flipped back."""
    m = np.diag([1.0, -1.0, -1.0, 1.0])
    m[2, 3] = -HEIGHT
    cam = Camera(m, projection=Projection.ORTHOGRAPHIC, ortho_scale=ORTHO_SCALE)
    sc = scenes.scene(
        cam, materials(*marker_rows()), marker_meshes(0, MARKER_HEIGHT, True), world=world()
    )
    image, _ = render_checked(sc, settings(SIZE, SIZE))
    return rgb(image)[::-1]


@pytest.fixture(scope="module")
def mirror_reference() -> np.ndarray:
    view = mirror_view()
    sky = np.asarray(BACKGROUND, np.float32).astype(np.float64)
    marker_pixels = int((view != sky).any(axis=-1).sum())
    assert 0 < marker_pixels < SIZE * SIZE, marker_pixels  # the reference shows markers and sky
    return view


@pytest.mark.parametrize("mirror", [0.0, 1.0])
@pytest.mark.parametrize("ks", [0.0, 1.0])
@pytest.mark.parametrize("kd", [0.0, 1.0])
def test_kd_ks_mirror_at_0_and_1_add_up_to_diffuse_highlight_and_reflected_scene(
    kd, ks, mirror, mirror_reference
):
    """Pixel = Kd * Lambert + Ks * Blinn-Phong (float64 closed forms) + mirror * the render of
    what the mirror sees; with Kd = Ks = 0 nothing else is added: the image is exactly 0
    (mirror 0) or exactly the reflected markers and sky (mirror 1)."""
    surface = diffuse((kd,) * 3, ks=(ks,) * 3, mirror=(mirror,) * 3, shininess=TERM_SHININESS)
    image, renderer = render_checked(
        plane_scene(surface, MARKER_HEIGHT, False), settings(SIZE, SIZE)
    )
    got = rgb(image)
    lambert, highlight = diffuse_and_highlight()
    want = (kd * lambert + ks * highlight)[..., None] + mirror * mirror_reference
    assert_finite(want)
    assert renderer.stats.rays["reflection"] == (SIZE * SIZE if mirror else 0)
    if kd == 0.0 and ks == 0.0:
        assert np.array_equal(got, want), np.abs(got - want).max()
    else:
        np.testing.assert_allclose(got, want, rtol=TERMS_RTOL, atol=0.0)


# --- alpha 0 and 1 -----------------------------------------------------------------------------


@pytest.mark.parametrize("fresnel", list(FresnelMode), ids=lambda f: f.name)
@pytest.mark.parametrize("ior", [1.0, 1.5])
def test_opaque_material_casts_no_refraction_rays_whatever_its_ior(ior, fresnel):
    """alpha = 1: no refraction (and, mirror 0, no reflection) rays; Lambert + highlight only."""
    surface = diffuse((1.0,) * 3, ks=(1.0,) * 3, shininess=TERM_SHININESS, alpha=1.0, ior=ior)
    surface["fresnel"] = int(fresnel)
    image, renderer = render_checked(
        plane_scene(surface, MARKER_HEIGHT, False), settings(SIZE, SIZE)
    )
    assert renderer.stats.rays["refraction"] == 0
    assert renderer.stats.rays["reflection"] == 0
    lambert, highlight = diffuse_and_highlight()
    want = np.broadcast_to((lambert + highlight)[..., None], (SIZE, SIZE, 3))
    np.testing.assert_allclose(rgb(image), want, rtol=TERMS_RTOL, atol=0.0)


@pytest.mark.parametrize("ks", [0.0, 1.0])
def test_alpha_zero_index_matched_constant_fresnel_plane_is_fully_transparent(ks):
    """alpha = 0, ior 1, constant Fresnel, Kd = mirror = 1 above markers at z = -1: the image,
    colour and film alpha, is exactly the render without the plane; a highlight (Ks = 1),
    a coat the docs keep at any alpha, adds only its closed form."""
    surface = diffuse((1.0,) * 3, ks=(ks,) * 3, mirror=(1.0,) * 3, shininess=TERM_SHININESS)
    surface.update(alpha=0.0, ior=1.0, fresnel=int(FresnelMode.CONSTANT))
    sc = plane_scene(surface, -1.0, True, film=True)
    image, renderer = render_checked(sc, settings(SIZE, SIZE))
    without = plane_scene(surface, -1.0, True, film=True)
    without.meshes = without.meshes[1:]
    bare, _ = render_checked(without, settings(SIZE, SIZE))
    clear = int((bare.rgba[..., 3] == 0.0).sum())
    assert 0 < clear < SIZE * SIZE, clear  # both sky and markers are behind the plane
    assert renderer.stats.rays["refraction"] == SIZE * SIZE
    assert np.array_equal(image.rgba[..., 3], bare.rgba[..., 3])
    if ks == 0.0:
        assert np.array_equal(image.rgba, bare.rgba), np.abs(image.rgba - bare.rgba).max()
    else:
        _, highlight = diffuse_and_highlight()
        want = rgb(bare) + highlight[..., None]
        np.testing.assert_allclose(rgb(image), want, rtol=TERMS_RTOL, atol=0.0)


@pytest.mark.parametrize("incidence_deg", [0.0, 60.0, 85.0])
@pytest.mark.parametrize("fresnel", list(FresnelMode), ids=lambda f: f.name)
def test_alpha_zero_glass_plane_conserves_a_uniform_background(fresnel, incidence_deg):
    """alpha = 0, ior 1.5, no lights, uniform sky: reflected F and refracted 1 - F both reach
    the sky, so every pixel is the background to one float32 ulp; one refraction ray per
    pixel, and one reflection ray where Fresnel reflects (not for constant Fresnel)."""
    theta = np.radians(incidence_deg)
    to_viewer = np.array([np.sin(theta), 0.0, np.cos(theta)])
    surface = diffuse(BLACK, alpha=0.0, ior=1.5, fresnel=int(fresnel))
    cam = ortho_camera(look_at(20.0 * to_viewer, (0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0)), 1.0)
    sc = scenes.scene(cam, materials(surface), [grid_plane(-100, -100, 100, 100)], world=world())
    n = 8
    image, renderer = render_checked(sc, settings(n, n))
    assert renderer.stats.rays["refraction"] == n * n
    reflects = fresnel != FresnelMode.CONSTANT
    assert renderer.stats.rays["reflection"] == (n * n if reflects else 0)
    sky = np.asarray(BACKGROUND, np.float32).astype(np.float64)
    np.testing.assert_allclose(
        rgb(image), np.broadcast_to(sky, (n, n, 3)), rtol=FLOAT32_ULP, atol=0
    )
