"""Issue 4, case 13: a closed-form "furnace" image, as pbrt-v4's integrators_test.

The camera sits inside a diffuse sphere (Kd = 0.5, no ambient) with a point
light of power P at the centre. Nothing can shadow the light, so a pixel that
sees the sphere at distance r from the centre, at cosine cos between the
surface normal and the light, is ``Kd/pi * I/r^2 * cos`` with ``I = P/(4 pi)``:
the same value ``Kd/pi * I/R^2`` everywhere on an analytic sphere of radius R,
and the float64 value of each pixel's hit point on the flat facets of a UV mesh
sphere (both windings: the tracer shades back faces from the viewer's side).
Repeated 1e5 units from the origin (camera and sphere moved together) and at
scales 1e-4 and 1e4 with P scaled by s^2 (so the image does not change); a
blocked shadow ray (acne on the inside) would make a pixel 0. Every test also
checks that no output value is NaN or Inf.
"""

from __future__ import annotations

import numpy as np
import pytest
import scenes
from numerics_support import assert_finite, render_checked
from oracles import triangle_hits
from scenes import (
    diffuse,
    look_at,
    materials,
    perspective_camera,
    perspective_pixel_directions,
    point_light,
    settings,
    uv_sphere_mesh,
    world_directions,
)

from engine.tracer.scene import Mesh

FURNACE_RTOL = 1e-5  # the bound, per pixel
KD = 0.5
RADIUS = 1.0
POWER = 100.0  # watts at scale 1
SIZE = 20
LENS_MM, SENSOR_MM = 16.0, 36.0  # about 97 degrees across: rays meet the sphere at many angles
DIRECTION = np.array([1.0, 0.3, -0.7]) / np.linalg.norm([1.0, 0.3, -0.7])
# (distance of the set from the world origin, scale); ids name what is extreme.
PLACEMENTS = [
    pytest.param(0.0, 1.0, id="origin"),
    pytest.param(1e5, 1.0, id="1e5_away"),
    pytest.param(0.0, 1e-4, id="scale_1e-4"),
    pytest.param(0.0, 1e4, id="scale_1e4"),
]


def furnace(distance: float, scale: float, mesh: Mesh | None = None):
    """Scene of the sphere (analytic unless ``mesh``, which is in units of the scale-1 set)
    centred ``distance`` along DIRECTION, the light at its centre and the camera inside."""
    centre = distance * DIRECTION
    eye = centre + scale * np.array([0.2, -0.3, 0.1])
    target = centre + scale * np.array([-0.5, 0.4, 0.2])
    cam = perspective_camera(
        look_at(eye, target), LENS_MM, SENSOR_MM, clip_start=1e-3 * scale, clip_end=10.0 * scale
    )
    light = point_light(centre, POWER * scale**2)
    mats = materials(diffuse((KD, KD, KD)))
    if mesh is None:
        sph = scenes.spheres([centre], [RADIUS * scale], [0])
        return scenes.scene(cam, mats, sph=sph, lights=[light]), centre
    placed = Mesh(mesh.vertices * scale + centre, mesh.triangles, mesh.material_ids)
    return scenes.scene(cam, mats, [placed], lights=[light]), centre


def pixel_rays(camera_matrix: np.ndarray) -> np.ndarray:
    """Unit world directions (SIZE*SIZE, 3) through the pixel centres, rows from the bottom."""
    cam_dirs = perspective_pixel_directions(SIZE, SIZE, LENS_MM, SENSOR_MM)
    return world_directions(camera_matrix, cam_dirs).reshape(-1, 3)


def facet_expectation(
    triangles: np.ndarray, directions: np.ndarray, centre: np.ndarray, power: float
) -> np.ndarray:
    """Float64 ``Kd/pi * P/(4 pi r^2) * cos`` at the nearest facet hit of each ray from the
    camera (origin); ``triangles`` (m, 3, 3) and ``centre`` are camera-relative."""
    normal = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    best_t, best, _ = triangle_hits(np.zeros(3), directions, triangles)
    assert (best >= 0).all(), "a pixel ray leaves the closed mesh in float64"
    to_centre = centre - best_t[:, None] * directions
    r2 = (to_centre**2).sum(axis=1)
    cos = np.abs((normal[best] * to_centre).sum(axis=1)) / np.sqrt(r2)
    return KD / np.pi * power / (4.0 * np.pi * r2) * cos


def check_furnace(image, renderer, want: np.ndarray) -> None:
    """Every pixel is lit (its shadow ray was cast and not blocked) and equals ``want``."""
    got = image.rgba[..., :3].astype(np.float64).reshape(-1, 3)
    assert renderer.stats.rays["shadow"] == SIZE * SIZE  # one shadow ray per pixel, none skipped
    acne = int((got < 0.5 * want[:, None]).any(axis=1).sum())
    assert acne == 0, f"{acne} of {SIZE * SIZE} pixels see the light blocked from inside"
    np.testing.assert_allclose(got, np.repeat(want[:, None], 3, axis=1), rtol=FURNACE_RTOL, atol=0)


@pytest.mark.parametrize(("distance", "scale"), PLACEMENTS)
def test_inside_an_analytic_sphere_every_pixel_is_kd_over_pi_times_i_over_r2(distance, scale):
    """Analytic sphere: r = R and cos = 1 everywhere, so the whole image is Kd/pi * I/R^2."""
    sc, _ = furnace(distance, scale)
    image, renderer = render_checked(sc, settings(SIZE, SIZE))
    want = KD / np.pi * (POWER * scale**2) / (4.0 * np.pi) / (RADIUS * scale) ** 2
    check_furnace(image, renderer, np.full(SIZE * SIZE, want))


@pytest.mark.parametrize("winding", ["outward", "inward"])
@pytest.mark.parametrize(("distance", "scale"), PLACEMENTS)
def test_inside_a_mesh_sphere_every_pixel_is_the_facets_closed_form(distance, scale, winding):
    """UV mesh sphere (32 x 16) seen from inside, faces wound outward (back faces seen) or
    inward: each pixel equals the float64 closed form at its facet hit, computed on the
    float32 camera-relative vertices Embree traces."""
    mesh = uv_sphere_mesh((0.0, 0.0, 0.0), RADIUS, n_lon=32, n_lat=16)
    if winding == "inward":
        mesh.triangles = mesh.triangles[:, [0, 2, 1]].copy()
    sc, centre = furnace(distance, scale, mesh)
    image, renderer = render_checked(sc, settings(SIZE, SIZE))
    eye = sc.camera.matrix[:3, 3]
    placed = sc.meshes[0]
    tris = (placed.vertices[placed.triangles] - eye).astype(np.float32).astype(np.float64)
    want = facet_expectation(tris, pixel_rays(sc.camera.matrix), centre - eye, POWER * scale**2)
    assert_finite(want)
    check_furnace(image, renderer, want)
