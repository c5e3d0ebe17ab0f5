"""Issue 4, case 2: scale invariance.

One scene - a tilted 16x16-quad plane, a unit box resting on it, an analytic
sphere and a 64x32 UV-sphere mesh hovering above it, a point light - is scaled
x1e-5, x1e-3, x1 and x1e3 (point light power x s^2, so every pixel keeps its
radiance), at the world origin and moved 1e5 away, with the meshes baked into
world coordinates or placed by an object matrix. An orthographic camera looks
down the plane's normal, so every pixel's surface point, normal and shadow are
known in float64 (segment/box and segment/sphere tests, done here): lit pixels
must carry the Lambert value (a false shadow is acne) and the box's contact
shadow, down to a pixel column 0.002 units from its base, must stay dark.
"""

from __future__ import annotations

import functools
from collections.abc import Iterator

import numpy as np
import pytest
import scenes
from numerics_support import assert_finite, render_checked
from oracles import inscribed_radius, segment_distance, segment_hits_box
from scenes import (
    box_mesh,
    diffuse,
    grid_plane,
    materials,
    moved,
    ortho_camera,
    point_light,
    settings,
    translation,
    uv_sphere_mesh,
)

from engine.tracer.scene import Mesh, Scene

SCALES = (1e-5, 1e-3, 1.0, 1e3)
FAR = 1e5 * np.array([1.0, 0.3, -0.7])
MAX_LEAK_FRACTION = 0.005  # shadowed pixels that may show light, of all shadowed pixels
LAMBERT_RTOL = 1e-4  # lit pixels against Kd/pi * P/(4 pi d^2) * cos in float64,
COS_ATOL = 1e-6  # plus this error of cos (hit points rounded to float32 near the terminator),
# plus slope x the resolution of the float64 world coordinates (1.5e-11 at 1e5, which is
# 1.5e-6 local units at x1e-5: there the inputs themselves move a sphere's normals)
LIT_COS = 1e-3  # "lit by geometry": the geometric normal faces the light by more than this
MESH_LIT_COS = 0.15  # a facet's normal is within 0.07 rad of the sphere's: surely lit above this
EDGE = 1e-3  # pixel centres this close (local units) to a shadow or silhouette edge are skipped

# The scene in local units: plane z = 0, light about 48 degrees above it at the box.
KD = 0.5
BOX = (np.array([-0.5, -0.5, 0.0]), np.array([0.5, 0.5, 1.0]))
ANALYTIC_CENTRE, ANALYTIC_R = np.array([-1.0, 1.45, 0.6]), 0.5
MESH_CENTRE, MESH_R = np.array([-1.05, -0.95, 0.55]), 0.5
LIGHT = np.array([-3.0, -1.2, 3.5])
POWER_W = 100.0
SIZE, ORTHO = 96, 3.6
# Pixel column 61 has x = (61.5 - 48) * ORTHO / SIZE - 0.00425 = 0.502: 0.002 from the box's
# +x side, in its contact shadow.
CAM_XY = (-0.00425, 0.45)
TILT = scenes.rotation((1.0, 2.0, 3.0), 0.7)
PLANE, BOX_TOP, ANALYTIC, MESH = 0, 1, 2, 3
SURFACES = ("plane", "box top", "analytic sphere", "mesh sphere")


def local_meshes() -> list[Mesh]:
    return [
        grid_plane(-4, -4, 4, 4, cells=16),
        box_mesh(*BOX),
        uv_sphere_mesh(MESH_CENTRE, MESH_R, 64, 32, name="mesh sphere"),
    ]


def scaled_scene(scale: float, offset: np.ndarray, placement: str) -> Scene:
    """The local scene mapped by x -> TILT (scale x) + offset; light power x scale^2."""
    m = translation(offset) @ TILT @ np.diag([scale, scale, scale, 1.0])
    meshes = local_meshes()
    if placement == "baked":
        meshes = [moved(mesh, m) for mesh in meshes]
    else:
        for mesh in meshes:
            mesh.instances = m[None].copy()
    centre = scenes.transform_points(m, ANALYTIC_CENTRE)
    sph = scenes.spheres([centre], [ANALYTIC_R * scale], [0])
    light = point_light(scenes.transform_points(m, LIGHT), POWER_W * scale**2)
    cam_m = translation(offset) @ TILT @ translation(np.array([*CAM_XY, 10.0]) * scale)
    cam = ortho_camera(cam_m, ORTHO * scale, clip_start=0.1 * scale, clip_end=100.0 * scale)
    return scenes.scene(cam, materials(diffuse((KD, KD, KD))), meshes, sph, [light])


def surface_at(
    x: np.ndarray, y: np.ndarray, r_in: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """What the downward ray through (x, y) sees.

    Returns the surface, point, outward normal, how fast the normal turns as the
    point moves (per local unit) and where the answer is unsure.
    """
    surface = np.full(x.shape, PLANE)
    z = np.zeros(x.shape)
    slope = np.zeros(x.shape)
    normal = np.zeros((*x.shape, 3))
    normal[..., 2] = 1.0
    unsure = np.zeros(x.shape, bool)
    spheres = (
        (ANALYTIC, ANALYTIC_CENTRE, ANALYTIC_R, ANALYTIC_R),
        (MESH, MESH_CENTRE, MESH_R, r_in),
    )
    for kind, centre, r, r_lo in spheres:
        rho = np.hypot(x - centre[0], y - centre[1])
        on = rho < r
        height = np.sqrt(np.maximum(r * r - rho * rho, 0.0))
        surface = np.where(on, kind, surface)
        z = np.where(on, centre[2] + height, z)
        n = np.stack([x - centre[0], y - centre[1], height], -1) / r
        normal = np.where(on[..., None], n, normal)
        slope = np.where(on, (1.0 + rho / np.maximum(height, 1e-300)) / r, slope)
        unsure |= (rho > r_lo - EDGE) & (rho < r + EDGE)
    top = (np.abs(x) < 0.5) & (np.abs(y) < 0.5)
    surface = np.where(top, BOX_TOP, surface)
    z = np.where(top, 1.0, z)
    slope = np.where(top, 0.0, slope)
    unsure |= np.abs(np.maximum(np.abs(x), np.abs(y)) - 0.5) < EDGE
    return surface, np.stack([x, y, z], -1), normal, slope, unsure


def shadowed_at(
    p: np.ndarray, surface: np.ndarray, r_in: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Whether the segment to the light is blocked by the box, by a sphere, and where a
    sphere's shadow is unsure."""
    light = np.broadcast_to(LIGHT, p.shape)
    by_box = (surface != BOX_TOP) & segment_hits_box(p, light, *BOX)
    blocked = np.zeros(surface.shape, bool)
    unsure = np.zeros(surface.shape, bool)
    for kind, centre, r, r_lo in (
        (ANALYTIC, ANALYTIC_CENTRE, ANALYTIC_R, ANALYTIC_R),
        (MESH, MESH_CENTRE, MESH_R, r_in),
    ):
        gap = segment_distance(p, light, centre)
        other = surface != kind
        blocked |= other & (gap < r_lo - EDGE)
        unsure |= other & (gap >= r_lo - EDGE) & (gap <= r + EDGE)
    return by_box, blocked, unsure


@functools.cache
def expectation() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per pixel (local units): surface, expected value, value facing the light, slope of
    cos per unit of position, class.

    Class 1: lit (the Lambert value), 2: in the box's contact shadow and 0: in a
    sphere's shadow (exactly 0), -1: skipped (a silhouette, shadow edge or grazing light
    within EDGE of the pixel centre, where float32 rounding may honestly decide either way).
    """
    mesh = local_meshes()[2]
    r_in = inscribed_radius(mesh.vertices[mesh.triangles], MESH_CENTRE)
    x, y = scenes.ortho_pixel_offsets(SIZE, SIZE, ORTHO)
    x, y = x + CAM_XY[0], y + CAM_XY[1]
    surface, p, normal, slope, unsure = surface_at(x, y, r_in)
    by_box, by_sphere, shadow_unsure = shadowed_at(p, surface, r_in)
    unsure |= shadow_unsure
    for dx, dy in ((EDGE, 0), (-EDGE, 0), (0, EDGE), (0, -EDGE)):
        s2, p2, _, _, _ = surface_at(x + dx, y + dy, r_in)
        box2, sphere2, _ = shadowed_at(p2, s2, r_in)
        unsure |= (s2 != surface) | (box2 != by_box) | (sphere2 != by_sphere)
    to_light = LIGHT - p
    d2 = (to_light**2).sum(-1)
    cos = (normal * to_light).sum(-1) / np.sqrt(d2)
    lit_cos = np.where(surface == MESH, MESH_LIT_COS, LIT_COS)
    facing = KD / np.pi * POWER_W / (4 * np.pi * d2)
    klass = np.where(cos > lit_cos, np.where(by_box, 2, np.where(by_sphere, 0, 1)), -1)
    klass = np.where(unsure, -1, klass)
    slope += 1.0 / np.sqrt(d2)  # the direction to the light turns too
    return surface, np.where(klass == 1, facing * cos, 0.0), facing, slope, klass


def cases() -> Iterator:
    for placement in ("instanced", "baked"):
        for where, offset in (("at_origin", np.zeros(3)), ("moved_1e5", FAR)):
            for scale in SCALES:
                yield pytest.param(scale, offset, placement, id=f"{placement}-{where}-x{scale:g}")


@pytest.mark.parametrize("scale,offset,placement", list(cases()))
def test_scaled_scene_has_no_acne_and_keeps_its_contact_shadow(scale, offset, placement):
    """Zero acne: lit plane, box-top and analytic-sphere pixels on the float64 Lambert value
    (LAMBERT_RTOL, COS_ATOL), no lit mesh-sphere pixel black; the box's contact shadow and
    the spheres' shadows each leak light in <= 0.5 % of their pixels.
    """
    image, _ = render_checked(scaled_scene(scale, offset, placement), settings(SIZE, SIZE))
    got = image.rgba[..., 0].astype(np.float64)
    assert_finite(got)
    surface, want, facing, slope, klass = expectation()
    resolution = float(np.spacing(np.abs(offset).max() + 10.0 * scale)) / scale
    cos_tol = COS_ATOL + slope * resolution
    for kind, name in enumerate(SURFACES):
        lit = (klass == 1) & (surface == kind)
        assert lit.sum() > 100, f"only {lit.sum()} lit {name} pixels: the check means little"
        if kind == MESH:  # flat facets: only "not black" is known in closed form
            acne = lit & (got == 0.0)
        else:
            acne = lit & ~(np.abs(got - want) <= LAMBERT_RTOL * want + cos_tol * facing)
        assert acne.sum() == 0, f"{acne.sum()} of {lit.sum()} lit {name} pixels wrong (acne)"
    x, _ = scenes.ortho_pixel_offsets(SIZE, SIZE, ORTHO)
    contact = klass == 2
    next_to_box = contact & (np.abs(x + CAM_XY[0] - 0.5) < 0.01)
    assert contact.sum() > 500 and next_to_box.sum() >= 10
    for name, shadow in (("contact", contact), ("sphere", klass == 0)):
        leaks = shadow & (got != 0.0)
        allowed = int(MAX_LEAK_FRACTION * shadow.sum())
        assert leaks.sum() <= allowed, f"{leaks.sum()} of {shadow.sum()} {name} shadow px leak"
