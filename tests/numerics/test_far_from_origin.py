"""Issue 4, case 1: acne far from the origin.

A tilted 16x16-quad plane, a 64x32 UV-sphere mesh and an analytic unit sphere
lit by a point light are placed 0, 1e3, 1e5 and 1e7 units from the world origin
along a generic direction, the camera moving with them, and rendered through the
normal pipeline. Every pixel is checked against a float64 oracle computed here
(closed forms for the plane and the analytic sphere, a float64 ray/triangle test
for the mesh, segment/sphere tests for the shadows): no lit pixel may be
falsely shadowed, lit pixels carry the Lambert value, and the image equals the
one at the origin. The meshes are placed both ways Blender hands them over:
world coordinates in the vertices ("baked") and an object matrix ("instanced").
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
import scenes
from numerics_support import assert_finite, fraction_within, render_checked
from oracles import inscribed_radius, line_distance, segment_distance, triangle_hits
from scenes import (
    diffuse,
    grid_plane,
    look_at,
    materials,
    moved,
    perspective_camera,
    perspective_pixel_directions,
    point_light,
    rotation,
    settings,
    translation,
    uv_sphere_mesh,
    world_directions,
)

from engine.tracer.renderer import Image
from engine.tracer.scene import Mesh, Scene

OFFSETS = (0.0, 1e3, 1e5, 1e7)
DIRECTION = np.array([1.0, 0.3, -0.7]) / np.linalg.norm([1.0, 0.3, -0.7])
PLACEMENTS = ("baked", "instanced")
SAME_IMAGE_FRACTION = 0.999  # pixels within one 8-bit step (1/255) of the origin render
LAMBERT_RTOL = 1e-4  # lit pixels against the float64 Lambert value Kd/pi * P/(4 pi d^2) * cos,
COS_ATOL = 1e-5  # plus this error of cos: the float32-rounded facets' normals turn by ~3e-6
LIT_COS = 1e-3  # "lit by geometry": the geometric normal faces the light by more than this
MARGIN = 1e-3  # silhouettes, plane edges and shadow edges closer than this (units) are skipped
EDGE_BARY = 1e-5  # mesh hits this close to a facet edge may land on the neighbouring facet

# The set, in its own frame: plane z = 0, both spheres above it, light and camera above.
HALF = 10.0
KD = 0.8
ANALYTIC_CENTRE = np.array([-1.3, 0.5, 1.2])
MESH_CENTRE = np.array([1.3, -0.3, 1.1])
LIGHT = np.array([6.0, -2.0, 4.5])
POWER_W = 1000.0
EYE, TARGET = np.array([0.3, -6.0, 4.0]), np.array([0.0, 0.0, 0.9])
LENS_MM, SENSOR_MM = 50.0, 36.0
WIDTH, HEIGHT = 160, 120
TILT = rotation((1.0, -0.5, 0.2), 0.4)  # the set's frame in world space (before the offset)

PLANE, ANALYTIC, MESH = 0, 1, 2
SURFACES = ("plane", "analytic sphere", "mesh sphere")


def placement_matrix(distance: float) -> np.ndarray:
    """Set frame -> world: tilted, then moved ``distance`` along DIRECTION."""
    return translation(distance * DIRECTION) @ TILT


def local_mesh_sphere() -> Mesh:
    return uv_sphere_mesh(MESH_CENTRE, 1.0, 64, 32, name="mesh sphere")


def set_scene(distance: float, placement: str) -> Scene:
    """The set placed ``distance`` from the world origin, camera and light moving with it."""
    m = placement_matrix(distance)
    meshes = [grid_plane(-HALF, -HALF, HALF, HALF, cells=16), local_mesh_sphere()]
    if placement == "baked":
        meshes = [moved(mesh, m) for mesh in meshes]
    else:
        for mesh in meshes:
            mesh.instances = m[None].copy()
    sph = scenes.spheres([scenes.transform_points(m, ANALYTIC_CENTRE)], [1.0], [0])
    light = point_light(scenes.transform_points(m, LIGHT), POWER_W)
    cam = perspective_camera(m @ look_at(EYE, TARGET), LENS_MM, SENSOR_MM)
    return scenes.scene(cam, materials(diffuse((KD, KD, KD))), meshes, sph, [light])


@functools.cache
def rendered(distance: float, placement: str) -> Image:
    image, _ = render_checked(set_scene(distance, placement), settings(WIDTH, HEIGHT))
    return image


@functools.cache
def expectation() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per pixel, in the set's frame: surface hit (-1: none), expected value, the value the
    point would have facing the light (cos = 1), and a class.

    Class: 1 lit (expects the Lambert value), 0 dark (back-facing or surely shadowed,
    expects exactly 0), -1 skipped (a silhouette, shadow edge or grazing light within
    the margins, where float32 rounding may honestly decide either way).
    """
    mesh = local_mesh_sphere()
    tris = mesh.vertices[mesh.triangles]
    r_in = inscribed_radius(tris, MESH_CENTRE)
    cam = look_at(EYE, TARGET)
    dirs = world_directions(cam, perspective_pixel_directions(WIDTH, HEIGHT, LENS_MM, SENSOR_MM))
    dirs = dirs.reshape(-1, 3)
    n = dirs.shape[0]
    t = np.full((n, 3), np.inf)
    unsure = np.zeros(n, bool)

    t_plane = -EYE[2] / dirs[:, 2]
    p_plane = EYE + t_plane[:, None] * dirs
    inside = (np.abs(p_plane[:, :2]) < HALF).all(1) & (t_plane > 0)
    t[:, PLANE] = np.where(inside, t_plane, np.inf)
    unsure |= np.abs(np.abs(p_plane[:, :2]) - HALF).min(1) < MARGIN

    dist_a = line_distance(EYE, dirs, ANALYTIC_CENTRE)
    along_a = dirs @ (ANALYTIC_CENTRE - EYE)
    t[:, ANALYTIC] = np.where(
        dist_a < 1.0, along_a - np.sqrt(np.maximum(1.0 - dist_a**2, 0.0)), np.inf
    )
    unsure |= np.abs(dist_a - 1.0) < MARGIN

    dist_m = line_distance(EYE, dirs, MESH_CENTRE)
    facet = np.full(n, -1)
    near = np.flatnonzero(dist_m < 1.0 + MARGIN)
    t[near, MESH], facet[near], bary = triangle_hits(EYE, dirs[near], tris)
    unsure[near] |= bary < EDGE_BARY
    unsure |= (dist_m > r_in - MARGIN) & (dist_m < 1.0 + MARGIN)

    surface = np.where(np.isfinite(t).any(1), np.argmin(t, axis=1), -1)
    p = EYE + np.where(surface >= 0, np.min(t, axis=1), 1.0)[:, None] * dirs
    normal = np.tile([0.0, 0.0, 1.0], (n, 1))
    on_a = surface == ANALYTIC
    normal[on_a] = p[on_a] - ANALYTIC_CENTRE
    on_m = surface == MESH
    facets = tris[facet[on_m]]
    fn = np.cross(facets[:, 1] - facets[:, 0], facets[:, 2] - facets[:, 0])
    normal[on_m] = fn / np.linalg.norm(fn, axis=1, keepdims=True)

    to_light = LIGHT - p
    d2 = (to_light**2).sum(1)
    cos = (normal * to_light).sum(1) / np.sqrt(d2)
    shadowed = np.zeros(n, bool)
    for caster, centre, r_lo in ((ANALYTIC, ANALYTIC_CENTRE, 1.0), (MESH, MESH_CENTRE, r_in)):
        gap = segment_distance(p, np.broadcast_to(LIGHT, p.shape), centre)
        other = surface != caster
        shadowed |= other & (gap < r_lo - MARGIN)
        unsure |= other & (gap >= r_lo - MARGIN) & (gap <= 1.0 + MARGIN)
    lit = (cos > LIT_COS) & ~shadowed
    dark = (cos < -LIT_COS) | ((cos > LIT_COS) & shadowed)
    klass = np.where(lit, 1, np.where(dark, 0, -1))
    klass = np.where(unsure | (surface < 0), -1, klass)
    facing = KD / np.pi * POWER_W / (4 * np.pi * d2)
    shape = (HEIGHT, WIDTH)
    return (
        surface.reshape(shape),
        np.where(lit, facing * cos, 0.0).reshape(shape),
        facing.reshape(shape),
        klass.reshape(shape),
    )


@functools.cache
def showcase(distance: float, placement: str) -> Image:
    scene = scenes.showcase_scene(distance * DIRECTION, placement=placement)
    image, _ = render_checked(scene, settings(48, 40, shadow_samples=4))
    return image


@pytest.mark.parametrize("placement", PLACEMENTS)
@pytest.mark.parametrize("distance", OFFSETS, ids=lambda d: f"at_{d:g}")
def test_far_set_has_no_false_shadows_and_matches_the_float64_shading(distance, placement):
    """Zero falsely shadowed lit pixels; lit pixels on the Lambert value (LAMBERT_RTOL, COS_ATOL);
    shadowed and back-facing pixels exactly 0."""
    got = rendered(distance, placement).rgba[..., 0].astype(np.float64)
    assert_finite(got)
    surface, want, facing, klass = expectation()
    for s, name in enumerate(SURFACES):
        lit = (klass == 1) & (surface == s)
        assert lit.sum() > 300, f"only {lit.sum()} lit {name} pixels: the check means little"
        false_shadow = lit & (got == 0.0)
        assert false_shadow.sum() == 0, f"{false_shadow.sum()} of {lit.sum()} lit {name} px black"
        wrong = lit & ~(np.abs(got - want) <= LAMBERT_RTOL * want + COS_ATOL * facing)
        assert wrong.sum() == 0, f"{wrong.sum()} of {lit.sum()} lit {name} px off the Lambert value"
    dark = klass == 0
    assert dark.sum() > 300
    leaks = dark & (got != 0.0)
    assert leaks.sum() == 0, f"{leaks.sum()} of {dark.sum()} shadowed or back-facing px are lit"


@pytest.mark.parametrize("placement", PLACEMENTS)
@pytest.mark.parametrize("distance", OFFSETS[1:], ids=lambda d: f"at_{d:g}")
def test_far_set_renders_the_same_image_as_at_the_origin(distance, placement):
    """>= 99.9 % of pixels within 1/255 of the render at the origin."""
    far = rendered(distance, placement)
    near = rendered(0.0, placement)
    same = fraction_within(far.rgba, near.rgba)
    assert same >= SAME_IMAGE_FRACTION, f"only {same:.4%} of pixels within 1/255"


@pytest.mark.parametrize("placement", PLACEMENTS)
@pytest.mark.parametrize("distance", OFFSETS[1:], ids=lambda d: f"at_{d:g}")
def test_showcase_scene_moved_far_away_renders_the_same_image(distance, placement):
    """Mirror, glass, soft lights too: >= 99.9 % of pixels within 1/255 of the origin render."""
    same = fraction_within(showcase(distance, placement).rgba, showcase(0.0, placement).rgba)
    assert same >= SAME_IMAGE_FRACTION, f"only {same:.4%} of pixels within 1/255"
