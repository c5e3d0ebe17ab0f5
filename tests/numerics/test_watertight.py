"""Issue 4, case 6: watertight meshes.

Closed meshes (a 32 x 64 UV sphere and the same sphere with every vertex pushed to a
random radius in [1, 3]) at the world origin and at Embree's own test position
(148376, 1234, -223423), seen from a camera at the world origin so the far mesh keeps
its far float32 coordinates. Rays start inside and are aimed exactly at shared edges
(midpoints, random points) and shared vertices, through the renderer's accelerator.

- edge-aimed rays: 0 misses, cast once (robust mode; non-robust Embree leaks thousands);
- vertex-aimed rays: at most 1e-4 misses after the accelerator's retry of must-hit rays
  (raw robust Embree misses 0.01-0.5 %: numerics notes section 3);
- an orthographic camera whose pixel centres lie on every interior vertex and edge
  midpoint of a 64 x 64-cell grid plane (axis-aligned and rotated by 0.7 rad about
  (1, 2, 3)) shows no background pixel (the renderer seals pixel-centre camera rays: a miss with
  surface on both sides is re-cast); rays aimed exactly at the rotated grid's float32
  vertices and edge midpoints all hit. Jittered samples (16 per pixel, filter at least
  0.5 px wide) need no such re-casts: the same grid shows no background sample without
  them, also from 50 above; narrower filters keep the re-casts.
"""

from __future__ import annotations

import numpy as np
import pytest
import scenes
from embreex import mesh_construction, rtcore_scene
from numerics_support import assert_finite, render_checked

from engine.tracer.accel import NO_HIT, Hits
from engine.tracer.camera import camera_rays
from engine.tracer.integrator import KIND_REFRACTION
from engine.tracer.plan import MIN_JITTER_PX
from engine.tracer.renderer import Renderer
from engine.tracer.scene import Mesh, Scene
from engine.tracer.settings import PixelFilter, RenderSettings
from engine.tracer.stats import Stats

EMBREE_VERIFY_POSITION = (148376.0, 1234.0, -223423.0)
POSITIONS = {"origin": (0.0, 0.0, 0.0), "embree_verify": EMBREE_VERIFY_POSITION}
MESHES = ("uv_sphere", "jittered_sphere")
RAYS = 100_000  # per mesh, position and target kind
ORIGIN_BALL = 0.5  # ray origins lie within this distance of the centre: inside every mesh
VERTEX_MISS_RATE = 1e-4  # at most this fraction of vertex-aimed rays may miss (after retry)
GRID_CELLS = 64
GRID_ROTATION = ((1.0, 2.0, 3.0), 0.7)  # axis, radians
GRID_EMISSION = (1.0, 0.5, 0.25)


def closed_mesh(kind: str, center: tuple[float, float, float]) -> Mesh:
    """The closed 32 x 64 UV sphere of radius 1, or its vertex-jittered variant (radii 1..3)."""
    mesh = scenes.uv_sphere_mesh(center, 1.0, n_lon=64, n_lat=32)
    if kind == "jittered_sphere":
        radii = np.random.default_rng(6).uniform(1.0, 3.0, mesh.vertices.shape[0])
        c = np.asarray(center, np.float64)
        mesh.vertices = c + (mesh.vertices - c) * radii[:, None]
    return mesh


def renderer_for(mesh: Mesh) -> Renderer:
    """The renderer's baked scene and accelerator for ``mesh`` seen from the world origin."""
    camera = scenes.perspective_camera(np.eye(4))
    return Renderer(
        scenes.scene(camera, scenes.materials(scenes.diffuse()), [mesh]), scenes.settings()
    )


def rays_from_inside(
    renderer: Renderer, targets: np.ndarray, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Float32 origins in the ball around the mesh centre, unit directions at ``targets``."""
    center = renderer.geometry.triangles.vertices32.astype(np.float64).reshape(-1, 3).mean(axis=0)
    n = targets.shape[0]
    g = rng.normal(size=(n, 3))
    g *= (ORIGIN_BALL * rng.uniform(0.0, 1.0, n) ** (1 / 3) / np.linalg.norm(g, axis=1))[:, None]
    origins = (center + g).astype(np.float32).astype(np.float64)
    d = targets - origins
    return origins, d / np.linalg.norm(d, axis=1, keepdims=True)


def assert_finite_hits(hits: Hits) -> None:
    """Hit distances (where hit) and barycentrics hold no NaN or Inf."""
    assert_finite(hits.t[hits.prim != NO_HIT], hits.u, hits.v)


def half_edges(vertices32: np.ndarray) -> np.ndarray:
    """(3m, 2, 3) float64 end points of every triangle edge (each shared edge twice)."""
    v = vertices32.astype(np.float64)
    return np.concatenate([v[:, [0, 1]], v[:, [1, 2]], v[:, [2, 0]]])


@pytest.mark.parametrize("position", POSITIONS)
@pytest.mark.parametrize("kind", MESHES)
@pytest.mark.parametrize("target", ["midpoint", "random_point"])
def test_rays_aimed_exactly_at_shared_edges_never_miss(kind, position, target):
    renderer = renderer_for(closed_mesh(kind, POSITIONS[position]))
    scenes_built = [s for s in renderer.accel.by_kind.values() if s is not None]
    assert scenes_built and all(s.robust for s in scenes_built), "Embree scenes must be robust"
    rng = np.random.default_rng(61)
    edges = half_edges(renderer.geometry.triangles.vertices32)
    pick = edges[rng.integers(0, edges.shape[0], RAYS)]
    s = 0.5 if target == "midpoint" else rng.uniform(0.0, 1.0, (RAYS, 1))
    o, d = rays_from_inside(renderer, pick[:, 0] + s * (pick[:, 1] - pick[:, 0]), rng)
    hits = renderer.accel.intersect("refraction", o, d, np.full(RAYS, np.inf))
    assert_finite_hits(hits)
    misses = int(np.count_nonzero(hits.prim == NO_HIT))
    assert misses == 0, f"{misses}/{RAYS} edge-aimed rays from inside a closed mesh missed"


@pytest.mark.parametrize("position", POSITIONS)
@pytest.mark.parametrize("kind", MESHES)
def test_vertex_aimed_must_hit_rays_rarely_miss_after_one_retry(kind, position):
    renderer = renderer_for(closed_mesh(kind, POSITIONS[position]))
    tri = renderer.geometry.triangles.vertices32
    rng = np.random.default_rng(62)
    vertices = np.unique(tri.reshape(-1, 3), axis=0).astype(np.float64)
    aimed = vertices[rng.integers(0, vertices.shape[0], RAYS)]
    o, d = rays_from_inside(renderer, aimed, rng)
    far = np.full(RAYS, np.inf)
    raw = renderer.accel.intersect("refraction", o, d, far)
    hits = renderer.accel.intersect("refraction", o, d, far, must_hit=np.ones(RAYS, bool))
    assert_finite_hits(hits)
    raw_miss = raw.prim == NO_HIT
    assert hits.retried == np.count_nonzero(raw_miss)
    assert np.array_equal(hits.prim[~raw_miss], raw.prim[~raw_miss]), "a hit was re-cast"
    misses = int(np.count_nonzero(hits.prim == NO_HIT))
    assert misses <= VERTEX_MISS_RATE * RAYS, (
        f"{misses}/{RAYS} vertex-aimed rays missed after the retry ({raw_miss.sum()} before)"
    )
    # A re-cast ray passes within ~1e-5 of the vertex it was aimed at: it must find a
    # triangle that has that vertex as a corner (the first surface on its way).
    found = np.flatnonzero(raw_miss & (hits.prim != NO_HIT))
    corners = tri[hits.prim[found]].astype(np.float64)
    at_vertex = (corners == aimed[found][:, None, :]).all(axis=2).any(axis=1)
    assert at_vertex.all(), f"{np.count_nonzero(~at_vertex)} retried rays hit a far triangle"


def test_raw_robust_embree_lets_vertex_aimed_rays_through_so_the_retry_is_needed():
    """Documents why must-hit rays are retried: one cast misses more than the 1e-4 budget."""
    renderer = renderer_for(closed_mesh("jittered_sphere", POSITIONS["origin"]))
    rng = np.random.default_rng(63)
    vertices = np.unique(renderer.geometry.triangles.vertices32.reshape(-1, 3), axis=0)
    o, d = rays_from_inside(renderer, vertices[rng.integers(0, len(vertices), RAYS)], rng)
    hits = renderer.accel.intersect("refraction", o, d, np.full(RAYS, np.inf))
    assert_finite_hits(hits)
    misses = int(np.count_nonzero(hits.prim == NO_HIT))
    assert misses > VERTEX_MISS_RATE * RAYS, f"only {misses}/{RAYS} raw misses"


def grid_scene(rotated: bool, height: float = 2.0) -> tuple[Scene, RenderSettings, np.ndarray]:
    """Emissive 64 x 64-cell grid over [-1, 1]^2 and an orthographic camera ``height`` above it.

    127 x 127 pixels of 1/64: pixel centres fall on every interior vertex, interior edge
    midpoint and quad centre (the midpoint of its diagonal) of the grid.
    """
    frame = scenes.rotation(*GRID_ROTATION) if rotated else np.eye(4)
    grid = scenes.moved(scenes.grid_plane(-1, -1, 1, 1, cells=GRID_CELLS), frame)
    camera = scenes.ortho_camera(frame @ scenes.translation((0.0, 0.0, height)), 127 / GRID_CELLS)
    mats = scenes.materials(scenes.emissive(GRID_EMISSION))
    return scenes.scene(camera, mats, [grid]), scenes.settings(127, 127), frame


@pytest.mark.parametrize("rotated", [False, True], ids=["axis_aligned", "rotated"])
def test_orthographic_pixels_through_every_grid_vertex_and_edge_midpoint_show_no_background(
    rotated,
):
    scene, settings, frame = grid_scene(rotated)
    image, renderer = render_checked(scene, settings)
    # The premise: every pixel-centre ray starts on a grid point (in half cells).
    px, py = np.meshgrid(np.arange(127) + 0.5, np.arange(127) + 0.5)
    o, _, _ = camera_rays(scene.camera, settings, px.ravel(), py.ravel())
    half_cells = ((o + renderer.geometry.origin) @ frame[:3, :3])[:, :2] * GRID_CELLS
    off_lattice = np.abs(half_cells - np.round(half_cells)).max()
    assert off_lattice <= (1e-5 if rotated else 0.0), f"pixel centres {off_lattice} cells off"
    background = ~(image.rgba[..., :3] == np.float32(GRID_EMISSION)).all(axis=-1)
    assert np.count_nonzero(background) == 0, f"{np.count_nonzero(background)} background pixels"
    assert (image.rgba[..., 3] == 1.0).all()
    np.testing.assert_allclose(image.depth, 2.0, rtol=1e-6)  # every pixel saw the grid


def _background_samples_inside(image, settings) -> tuple[int, int]:
    """Pixels of the interior (2 px in, where every sample of a 1.5 px filter lands on the
    grid) that saw background, and the interior's sample count."""
    interior = image.rgba[2:-2, 2:-2, :3]
    background = ~(interior == np.float32(GRID_EMISSION)).all(axis=-1)
    return int(np.count_nonzero(background)), interior.shape[0] * interior.shape[
        1
    ] * settings.samples


@pytest.mark.parametrize("height", [2.0, 50.0])
@pytest.mark.parametrize("width", [0.5, 1.5])
def test_jittered_samples_show_no_background_on_the_grid_with_checks_only_at_centres(width, height):
    """16 Blackman-Harris samples per pixel spread at least MIN_JITTER_PX: only each pixel's
    sample 0, through its centre, is checked for cracks (at most two more casts each), and
    no sample of the vertex-aligned grid leaks, also from 50 above (coarser float32
    origins)."""
    scene, settings, _ = grid_scene(rotated=True, height=height)
    settings.samples, settings.filter_width_px = 16, width
    settings.pixel_filter = PixelFilter.BLACKMAN_HARRIS
    assert width >= MIN_JITTER_PX
    image, renderer = render_checked(scene, settings)
    assert not renderer.plan.seal_camera_misses
    assert renderer.stats.retried <= 2 * settings.width * settings.height
    leaked, samples = _background_samples_inside(image, settings)
    assert leaked == 0, f"{leaked} pixels of {samples} samples saw background"


@pytest.mark.parametrize("width", [0.01, 1e-5])
def test_narrow_filters_keep_the_crack_checks_and_show_no_background(width):
    """Below MIN_JITTER_PX many samples share a few float32 rays: without the checks this grid
    50 above the camera leaks through vertices (measured: 40 samples at 1e-3 px), with them
    it does not."""
    scene, settings, _ = grid_scene(rotated=True, height=50.0)
    settings.samples, settings.filter_width_px = 16, width
    settings.pixel_filter = PixelFilter.BLACKMAN_HARRIS
    image, renderer = render_checked(scene, settings)
    assert renderer.plan.seal_camera_misses
    leaked, samples = _background_samples_inside(image, settings)
    assert leaked == 0, f"{leaked} pixels of {samples} samples saw background"


@pytest.mark.parametrize("target", ["edge_midpoint", "vertex"])
def test_orthographic_rays_aimed_exactly_at_rotated_grid_points_all_hit(target):
    """Edge midpoints: cast once. Vertices: sealed as the renderer seals pixel-centre camera rays (robust
    Embree alone misses a few)."""
    scene, settings, frame = grid_scene(rotated=True)
    renderer = Renderer(scene, settings)
    tri = renderer.geometry.triangles.vertices32
    points = half_edges(tri).mean(axis=1) if target == "edge_midpoint" else tri.reshape(-1, 3)
    points = np.unique(points, axis=0)
    local = (points + renderer.geometry.origin) @ frame[:3, :3]  # back in grid coordinates
    points = points[(np.abs(local[:, :2]) < 1.0 - 0.25 / GRID_CELLS).all(axis=1)]  # interior
    normal = frame[:3, 2]
    o = (points + 3.0 * normal).astype(np.float32).astype(np.float64)
    d = np.broadcast_to(-normal, o.shape)
    seal = None if target == "edge_midpoint" else np.ones(len(o), bool)
    hits = renderer.accel.intersect("camera", o, d, np.full(len(o), np.inf), seal=seal)
    assert_finite_hits(hits)
    misses = int(np.count_nonzero(hits.prim == NO_HIT))
    assert misses == 0, f"{misses}/{len(o)} grid rays missed ({hits.retried} re-cast)"
    loose = rtcore_scene.EmbreeScene(robust=False)
    mesh_construction.TriangleMesh(loose, tri)
    leaked = loose.run(o.astype(np.float32), d.astype(np.float32), output=1)["primID"] < 0
    assert np.count_nonzero(leaked) >= 10, "non-robust Embree leaks here: the test can tell"


def test_the_renderer_retries_vertex_aimed_rays_inside_closed_glass_even_with_a_sphere_behind():
    """Rays inside a closed glass mesh that slip through a vertex and would go on to a sphere
    around it are cast again by the integrator itself: at most 1e-4 end on the sphere."""
    mesh = closed_mesh("jittered_sphere", POSITIONS["origin"])
    glass = scenes.glass(1.5, 1)
    camera = scenes.perspective_camera(np.eye(4))
    scene = scenes.scene(
        camera, scenes.materials(glass), [mesh], scenes.spheres([(0, 0, 0)], [10.0], [0])
    )
    renderer = Renderer(scene, scenes.settings())
    tri = renderer.geometry.triangles.vertices32
    assert renderer.geometry.triangles.closed.all()
    rng = np.random.default_rng(64)
    vertices = np.unique(tri.reshape(-1, 3), axis=0).astype(np.float64)
    o, d = rays_from_inside(renderer, vertices[rng.integers(0, vertices.shape[0], RAYS)], rng)
    rays = renderer.moments[0]._camera_batch(o, d, np.full(RAYS, np.inf))
    rays.kinds[:] = KIND_REFRACTION
    rays.must_hit[:] = True  # as _spawn sets it for rays entering a closed glass mesh
    stats = Stats()
    t, _, u, v, sphere = renderer.integrator._intersect(rays, stats)
    assert_finite(t, u, v)
    on_sphere = int(np.count_nonzero(sphere >= 0))
    assert stats.retried > 0
    assert on_sphere <= VERTEX_MISS_RATE * RAYS, f"{on_sphere}/{RAYS} rays slipped to the sphere"
