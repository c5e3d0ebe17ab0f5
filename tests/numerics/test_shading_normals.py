"""Issue 4, case 9: shading normals on a coarse smooth-shaded sphere.

An 8x16 UV sphere whose corner normals point radially (smooth shading) is
rendered through the normal pipeline. Near the shadow terminator a flat facet can
face away from the light while its interpolated shading normal still faces it:
without Hanika's terminator lift those pixels self-shadow and turn black. And a
mirror or Snell direction computed about the shading normal can point below the
flat facet (or, refracted, stay on the incident side), unless the integrator
tilts it back.

The secondary rays checked are the ones the renderer itself cast, captured with
the accelerator's ``recorder`` hook. Their parent hits are found again by casting
the recorded parent rays into the same Embree scene; the oracle (facet planes,
interpolated shading normals, Lambert values, the uncorrected mirror and Snell
directions) is computed here in float64 from the float32 vertices Embree sees.
"""

from __future__ import annotations

import functools
import itertools
from dataclasses import dataclass

import numpy as np
import pytest
import scenes
from numerics_support import assert_finite, assert_finite_image
from scenes import diffuse, glass, look_at, materials, point_light, settings, uv_sphere_mesh

from engine.tracer.renderer import Image, Renderer
from engine.tracer.scene import FresnelMode, Mesh, Scene
from engine.tracer.settings import RenderSettings

N_LAT, N_LON = 8, 16  # the coarse sphere of the issue
CENTRE = np.array([0.0, 0.0, 0.0])
RADIUS = 1.0
KD = 0.5
POWER_W = 1000.0
WIDTH = 128
NS_FACES_LIGHT = 0.02  # "the shading normal faces the light": Ns.L above this
BLACK_FRACTION = 0.5  # a pixel below half its unshadowed Lambert value counts as black
LAMBERT_RTOL = 1e-5  # lit pixels against the float64 unshadowed Lambert value
MIN_TERMINATOR_PIXELS = 20  # the view must show pixels whose facet faces away from the light
IOR = 1.5
MATCH_DISTANCE = 1e-4  # a child ray starts this close to its parent's hit (offsets are ~1e-5)
EYE = np.array([0.0, -5.0, 0.3])

# Lights beside the sphere (the camera looks along +Y): the terminator crosses the view.
SIDE_LIGHTS = {
    "side": (8.0, -2.0, 3.0),
    "side_behind": (6.0, 5.0, -2.0),
    "side_below": (-7.0, -1.0, -4.0),
}


def smooth_sphere() -> Mesh:
    """The coarse UV sphere with radial corner normals (uv_sphere_mesh alone is flat shaded)."""
    mesh = uv_sphere_mesh(CENTRE, RADIUS, n_lon=N_LON, n_lat=N_LAT)
    corners = mesh.vertices[mesh.triangles] - CENTRE
    mesh.corner_normals = corners / np.linalg.norm(corners, axis=2, keepdims=True)
    return mesh


def unit(a: np.ndarray) -> np.ndarray:
    """Rows of ``a`` scaled to unit length."""
    return a / np.linalg.norm(a, axis=-1, keepdims=True)


@dataclass
class Hits:
    """Closest hits of recorded rays, with the oracle's float64 surface attributes."""

    hit: np.ndarray  # (n,) bool
    p: np.ndarray  # (n, 3) hit point from the barycentrics, camera-relative
    v0: np.ndarray  # (n, 3) first vertex of the facet hit
    ng: np.ndarray  # (n, 3) unit outward facet normal, from the float32 vertices
    ns: np.ndarray  # (n, 3) unit interpolated shading normal


def hits_of(renderer: Renderer, mesh: Mesh, rays: tuple[np.ndarray, ...]) -> Hits:
    """Cast recorded rays into the renderer's Embree scene; facets and normals come from ``mesh``."""
    origins, directions, tfar = rays
    found = renderer.accel.intersect("camera", origins, directions, tfar)
    hit = found.prim >= 0
    prim = np.where(hit, found.prim, 0)
    tri = mesh.triangles[prim]
    camera_at = np.asarray(renderer.scene.camera.matrix, np.float64)[:3, 3]
    verts = (mesh.vertices[tri] - camera_at).astype(np.float32).astype(np.float64)
    bary = np.stack([1.0 - found.u - found.v, found.u, found.v], axis=1)[:, :, None]
    p = (bary * verts).sum(axis=1)
    ng = unit(np.cross(verts[:, 1] - verts[:, 0], verts[:, 2] - verts[:, 0]))
    ns = unit((bary * mesh.corner_normals[prim]).sum(axis=1))
    return Hits(hit, p, verts[:, 0], ng, ns)


def render_recording(sc: Scene, st: RenderSettings) -> tuple[Image, Renderer, list]:
    """Render ``st`` (one tile) and return the (origins, directions, tfar) of each INTERSECT."""
    renderer = Renderer(sc, st)
    assert len(renderer.tiles()) == 1, "the recorded calls would interleave tiles"
    calls: list[tuple[np.ndarray, ...]] = []

    def record(query, _scene, origins, directions, tfar) -> None:
        if query == "INTERSECT":
            calls.append((origins.copy(), directions.copy(), np.array(tfar, np.float64)))

    renderer.accel.recorder = record
    image = renderer.render_image()
    renderer.accel.recorder = None  # the oracle's own casts are not the renderer's
    assert_finite_image(image)
    for origins, directions, _ in calls:  # tfar is inf for secondary rays
        assert_finite(origins, directions)
    return image, renderer, calls


@pytest.mark.parametrize("light", SIDE_LIGHTS.values(), ids=SIDE_LIGHTS.keys())
def test_coarse_smooth_sphere_shows_no_black_terminator_where_its_shading_normal_sees_the_light(
    light,
):
    mesh = smooth_sphere()
    cam = scenes.ortho_camera(look_at(EYE, CENTRE), 2.4 * RADIUS)
    sc = scenes.scene(
        cam, materials(diffuse((KD,) * 3)), [mesh], lights=[point_light(light, POWER_W)]
    )
    st = settings(WIDTH, WIDTH, tile_size=WIDTH)
    image, renderer, calls = render_recording(sc, st)
    assert renderer.validation.counts == {}
    h = hits_of(renderer, mesh, calls[0])  # camera rays, one per pixel, rows from the bottom
    to_light = np.asarray(light, np.float64) - EYE - h.p  # camera-relative, as the hits
    d2 = (to_light * to_light).sum(axis=1)
    ldir = to_light / np.sqrt(d2)[:, None]
    ns_l = (h.ns * ldir).sum(axis=1)
    ng_l = (h.ng * ldir).sum(axis=1)
    lit = h.hit & (ns_l > NS_FACES_LIGHT)
    expected = KD / np.pi * POWER_W / (4.0 * np.pi * d2) * ns_l
    got = image.rgba[..., :3].reshape(-1, 3).astype(np.float64)
    terminator = lit & (ng_l < 0.0)  # the flat facet faces away: the shadow ray starts below it
    assert terminator.sum() >= MIN_TERMINATOR_PIXELS, "the view misses the terminator"
    black = lit & (got.min(axis=1) < BLACK_FRACTION * expected)
    assert black.sum() == 0, (
        f"{black.sum()} of {lit.sum()} pixels with Ns.L > {NS_FACES_LIGHT} are black "
        f"({(black & terminator).sum()} of {terminator.sum()} on facets facing away)"
    )
    rel = np.abs(got[lit] - expected[lit, None]).max(axis=1) / expected[lit]
    assert rel.max() <= LAMBERT_RTOL, f"lit pixel off its Lambert value by {rel.max():.2e}"


def children_of(parents: Hits, origins: np.ndarray) -> np.ndarray:
    """Index of the parent hit each child ray starts from (children keep their parents' order)."""
    points = parents.p[parents.hit]
    rows = np.flatnonzero(parents.hit)
    found, j = [], 0
    for o in origins:
        while j < points.shape[0] and np.abs(points[j] - o).max() > MATCH_DISTANCE:
            j += 1
        assert j < points.shape[0], f"child ray at {o} starts at no parent hit"
        found.append(rows[j])
        j += 1
    return np.array(found, np.int64)


@dataclass
class Bounce:
    """The hits of one ray generation and the children the renderer spawned from them."""

    parents: Hits
    incident: np.ndarray  # (n, 3) unit directions of the parent rays
    ng: np.ndarray  # (n, 3) facet normals turned to the incident ray's side
    ns: np.ndarray  # (n, 3) shading normals turned the same way
    eta: np.ndarray  # (n,) n_incident / n_transmitted at each hit (glass sphere in air)
    reflected: tuple[np.ndarray, np.ndarray, np.ndarray]  # parent row, origin, direction
    refracted: tuple[np.ndarray, np.ndarray, np.ndarray]


@functools.cache
def glass_sphere_bounces() -> tuple[Image, tuple[Bounce, ...]]:
    """Two bounces of a glass 8x16 sphere seen in perspective (grazing views near its rim).

    ``min_contribution = 0`` makes every hit spawn its mirror ray and every hit
    without total internal reflection its refracted ray, so the generation after
    a bounce is all mirror rays (one per hit, in hit order) then all refracted ones.
    """
    mesh = smooth_sphere()
    cam = scenes.perspective_camera(look_at(EYE, CENTRE), 50.0)
    sc = scenes.scene(cam, materials(glass(IOR, FresnelMode.EXACT)), [mesh])
    st = settings(WIDTH, WIDTH, tile_size=WIDTH, max_depth=2, min_contribution=0.0)
    image, renderer, calls = render_recording(sc, st)
    assert len(calls) == 3, "expected one Embree call per depth (0, 1, 2)"
    bounces = []
    for parent_rays, child_rays in itertools.pairwise(calls):
        parents = hits_of(renderer, mesh, parent_rays)
        incident = unit(parent_rays[1])
        entering = (incident * parents.ng).sum(axis=1) < 0.0
        side = np.where(entering, 1.0, -1.0)[:, None]
        n_hits = int(parents.hit.sum())
        origins, directions = child_rays[0], unit(child_rays[1])
        assert origins.shape[0] >= n_hits
        bounces.append(
            Bounce(
                parents,
                incident,
                parents.ng * side,
                parents.ns * side,
                np.where(entering, 1.0 / IOR, IOR),
                (children_of(parents, origins[:n_hits]), origins[:n_hits], directions[:n_hits]),
                (children_of(parents, origins[n_hits:]), origins[n_hits:], directions[n_hits:]),
            )
        )
    return image, tuple(bounces)


DEPTHS = {"camera_rays_entering": 0, "rays_inside_the_glass": 1}


@pytest.mark.parametrize("depth", DEPTHS.values(), ids=DEPTHS.keys())
def test_every_mirror_ray_the_renderer_casts_leaves_above_the_facet_it_starts_on(depth):
    image, bounces = glass_sphere_bounces()
    assert_finite_image(image)
    b = bounces[depth]
    parent, origin, direction = b.reflected
    assert_finite(origin, direction)
    assert np.array_equal(parent, np.flatnonzero(b.parents.hit)), "one mirror ray per hit"
    up = (direction * b.ng[parent]).sum(axis=1)
    height = ((origin - b.parents.v0[parent]) * b.ng[parent]).sum(axis=1)
    assert (up <= 0.0).sum() == 0, f"{(up <= 0).sum()} of {up.size} mirror rays point below"
    assert (height <= 0.0).sum() == 0, f"{(height <= 0).sum()} mirror rays start below"
    if depth == 0:  # the shading normal alone would send some of them into the facet
        v = -b.incident[parent]
        n = b.ns[parent]
        raw = -v + 2.0 * (n * v).sum(axis=1)[:, None] * n
        assert ((raw * b.ng[parent]).sum(axis=1) < 0.0).sum() > 0


@pytest.mark.parametrize("depth", DEPTHS.values(), ids=DEPTHS.keys())
def test_every_refracted_ray_the_renderer_casts_crosses_the_facet_it_starts_on(depth):
    image, bounces = glass_sphere_bounces()
    assert_finite_image(image)
    b = bounces[depth]
    parent, origin, direction = b.refracted
    assert_finite(origin, direction)
    if depth == 0:  # from air into glass: no total internal reflection, every hit refracts
        assert np.array_equal(parent, np.flatnonzero(b.parents.hit))
    assert parent.size > 0
    across = (direction * b.ng[parent]).sum(axis=1)
    height = ((origin - b.parents.v0[parent]) * b.ng[parent]).sum(axis=1)
    assert (across >= 0.0).sum() == 0, (
        f"{(across >= 0).sum()} of {across.size} stay on the incident side"
    )
    assert (height >= 0.0).sum() == 0, f"{(height >= 0).sum()} refracted rays start above it"
    if depth == 1:  # leaving the glass, Snell about the shading normal can stay inside
        v = -b.incident[parent]
        n = b.ns[parent]
        eta = b.eta[parent]
        cos_i = (n * v).sum(axis=1)
        sin2_t = eta * eta * (1.0 - cos_i * cos_i)
        cos_t = np.sqrt(np.maximum(1.0 - sin2_t, 0.0))
        raw = -eta[:, None] * v + (eta * cos_i - cos_t)[:, None] * n
        stays = ((raw * b.ng[parent]).sum(axis=1) >= 0.0) & (sin2_t < 1.0)
        assert stays.sum() > 0


@pytest.mark.parametrize("light", SIDE_LIGHTS.values(), ids=SIDE_LIGHTS.keys())
def test_a_smooth_sphere_seen_from_the_back_of_its_faces_shades_as_from_their_front(light):
    """The coarse sphere with its winding and normals turned inward (a mirrored instance's
    faces, a plane seen from below): the camera and the light meet the back of every face,
    and the shadow rays' terminator lift must take that side, not leave below it."""
    front = smooth_sphere()
    back = Mesh(
        front.vertices,
        front.triangles[:, ::-1].copy(),
        front.material_ids,
        corner_normals=-front.corner_normals[:, ::-1],
    )
    cam = scenes.ortho_camera(look_at(EYE, CENTRE), 2.4 * RADIUS)
    images = []
    for mesh in (front, back):
        sc = scenes.scene(
            cam, materials(diffuse((KD,) * 3)), [mesh], lights=[point_light(light, POWER_W)]
        )
        images.append(render_recording(sc, settings(WIDTH, WIDTH, tile_size=WIDTH))[0])
    want, got = (image.rgba[..., :3].astype(np.float64) for image in images)
    lit = want > 1e-3 * want.max()
    assert lit.sum() > 100
    np.testing.assert_allclose(got[lit], want[lit], rtol=1e-4)
