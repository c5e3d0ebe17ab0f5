"""Issue 4, case 5: a unit sphere 10 to 1e5 units away.

Ray level: rays toward a disc of 1.25 r around the sphere, through
``spheres.intersect_one`` and through the renderer's sphere path (the baked,
camera-relative sphere table, with the spheres tested one by one and through
Embree proxy boxes), against a long-double oracle computed here: no ray outside
a 1e-3 r band of the silhouette is misclassified, at every distance (the engine
intersects spheres in float64, so 1e5 is held to the same standard), and the
entry distance is within 1e-13 of the distance. Image level: the sphere fills a ~60 px radius
of a perspective render; every pixel whose centre lies farther than 0.5 px from
the analytic silhouette shows the right hit or miss in both the depth buffer and
alpha. Both with the camera at the world origin and 1e5 away from it.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest
import scenes
from numerics_support import assert_finite, render_checked
from scenes import BACKGROUND_DEPTH, diffuse, look_at, materials, perspective_camera, settings

from engine.tracer.geometry import bake
from engine.tracer.scene import Camera, Scene, World
from engine.tracer.spheres import PROXY_MIN_SPHERES, intersect_one

DISTANCES = (10.0, 1e2, 1e3, 1e4, 1e5)
CAMERAS = {"camera_at_origin": np.zeros(3), "camera_far": 1e5 * np.array([1.0, 0.3, -0.7])}
AXIS = np.array([0.6, -0.48, 0.64])  # unit: from the camera toward the sphere
SILHOUETTE_BAND = 1e-3  # rays whose line passes this close (x r) to the silhouette: either way
MAX_T_ERROR = 1e-13  # |t - t_exact| of hits / distance (~450 float64 steps; float32: ~1e-7)
RAYS = 100_000
IMAGE_BAND_PX = 0.5  # pixel centres this close to the silhouette (image plane) may go either way
SIZE, SILHOUETTE_PX = 144, 60.0
MESH_FLOAT32_STEPS = 8  # the mesh's silhouette band, in units of distance x 2^-24 (float32)
# The mesh too (not required by the case: it is not exact). At 1e5 its 0.1-unit facets are 1e6
# times smaller than their distance: Embree's float32 test let 3 in 10 000 rays through until
# rays from far away started at the mesh's bounding box (Accelerator.approach).
MESH_DISTANCES = DISTANCES


def rays_toward_disc(origin: np.ndarray, centre: np.ndarray, n: int, seed: int) -> np.ndarray:
    """Unit float64 directions from ``origin`` to points uniform on a 1.25 r disc at ``centre``."""
    rng = np.random.default_rng(seed)
    axis = (centre - origin) / np.linalg.norm(centre - origin)
    u = np.cross(axis, [0.0, 0.0, 1.0])
    u /= np.linalg.norm(u)
    v = np.cross(axis, u)
    radius = 1.25 * np.sqrt(rng.random(n))
    phi = 2 * np.pi * rng.random(n)
    target = centre + (radius * np.cos(phi))[:, None] * u + (radius * np.sin(phi))[:, None] * v
    d = target - origin
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def exact_line(
    origin: np.ndarray, dirs: np.ndarray, centre: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Long-double distance of each ray's line from ``centre`` and its entry distance (r = 1)."""
    f = centre.astype(np.longdouble) - origin.astype(np.longdouble)
    d = dirs.astype(np.longdouble)
    d /= np.sqrt((d * d).sum(1))[:, None]
    along = d @ f
    perp = f - along[:, None] * d
    dist = np.sqrt((perp * perp).sum(1))
    entry = along - np.sqrt(np.maximum(1 - dist * dist, 0))
    return dist.astype(np.float64), entry.astype(np.float64)


def renderer_sphere_hits(
    camera_at: np.ndarray, centre: np.ndarray, dirs: np.ndarray, proxied: bool
) -> tuple[np.ndarray, np.ndarray]:
    """(hit, t) from the renderer's sphere path for rays starting at the camera.

    ``proxied`` adds more spheres, far to the side, so the set is traced through
    Embree proxy boxes as in a scene with many spheres.
    """
    centres = [centre]
    if proxied:
        side = np.cross(AXIS, [0.0, 0.0, 1.0])
        side /= np.linalg.norm(side)
        centres += [centre + 10.0 * k * side for k in range(1, PROXY_MIN_SPHERES)]
    sph = scenes.spheres(centres, np.ones(len(centres)), np.zeros(len(centres)))
    cam = Camera(look_at(camera_at, centre))
    geo = bake(scenes.scene(cam, materials(diffuse()), sph=sph))
    spheres = geo.spheres.subset(geo.spheres.ids("camera"))
    assert (spheres.proxies is not None) == proxied
    n = dirs.shape[0]
    t, index = spheres.intersect(np.zeros((n, 3)), dirs, np.full(n, np.inf), np.full(n, -1))
    assert not (index > 0).any(), "a ray hit one of the side spheres"
    return index == 0, t


@pytest.mark.parametrize("path", ["intersect_one", "renderer_direct", "renderer_proxied"])
@pytest.mark.parametrize("camera", CAMERAS)
@pytest.mark.parametrize("distance", DISTANCES, ids=lambda d: f"D{d:g}")
def test_distant_sphere_classifies_every_ray_outside_the_silhouette_band(distance, camera, path):
    """0 misclassified rays with |line distance - r| > 1e-3 r; hits' t within 1e-13 D."""
    origin = CAMERAS[camera]
    centre = origin + distance * AXIS
    dirs = rays_toward_disc(origin, centre, RAYS, seed=int(np.log10(distance)))
    dist, t_exact = exact_line(origin, dirs, centre)
    if path == "intersect_one":
        t, _, hit = intersect_one(np.broadcast_to(origin, dirs.shape), dirs, centre, 1.0)
    else:
        hit, t = renderer_sphere_hits(origin, centre, dirs, path == "renderer_proxied")
    assert_finite(t[hit])
    clear = np.abs(dist - 1.0) > SILHOUETTE_BAND
    truth = dist < 1.0
    assert (clear & truth).sum() > RAYS // 2 and (clear & ~truth).sum() > RAYS // 4
    wrong = clear & (hit != truth)
    assert wrong.sum() == 0, (
        f"{wrong.sum()} of {clear.sum()} rays misclassified "
        f"({(wrong & ~truth).sum()} false hits, {(wrong & truth).sum()} false misses)"
    )
    err = np.abs(t - t_exact)[clear & truth] / distance
    assert err.max() <= MAX_T_ERROR, f"entry distance off by up to {err.max():.3g} x distance"


def sphere_scene(camera_at: np.ndarray, distance: float, kind: str) -> tuple[Scene, float]:
    """A unit sphere ``distance`` along AXIS from the camera, framed ~SILHOUETTE_PX in radius."""
    centre = camera_at + distance * AXIS
    tan_half = 1.0 / np.sqrt(distance**2 - 1.0)
    lens = SILHOUETTE_PX / tan_half * 36.0 / SIZE
    cam = perspective_camera(look_at(camera_at, centre), lens, 36.0, clip_end=3.0 * distance)
    world = World(background=(0.0, 0.0, 0.0), ambient=(0.0, 0.0, 0.0), camera_sees_background=False)
    mats = materials(diffuse())
    if kind == "analytic":
        return scenes.scene(cam, mats, sph=scenes.spheres([centre], [1.0], [0]), world=world), lens
    mesh = scenes.uv_sphere_mesh(centre, 1.0, 64, 32)
    return scenes.scene(cam, mats, [mesh], world=world), lens


def mesh_radii(distance: float) -> tuple[float, float]:
    """Radii between which the UV-sphere mesh's silhouette lies as traced, distance away.

    The exact mesh lies between its inscribed sphere and the unit sphere. Embree then
    works in float32 on camera-relative data: rounded vertices, rounded ray directions
    and float32 edge tests each move the traced silhouette by about distance x 2^-24;
    MESH_FLOAT32_STEPS of those bound them together (measured: up to 4.8 at 1e4).
    """
    mesh = scenes.uv_sphere_mesh(np.zeros(3), 1.0, 64, 32)
    tri = mesh.vertices[mesh.triangles]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    r_in = float(np.min(np.abs((n * tri[:, 0]).sum(1)) / np.linalg.norm(n, axis=1)))
    rounding = MESH_FLOAT32_STEPS * distance * 2.0**-24
    return r_in - rounding, 1.0 + rounding


def silhouette_cases() -> Iterator:
    for kind in ("analytic", "mesh"):
        for distance in DISTANCES if kind == "analytic" else MESH_DISTANCES:
            yield pytest.param(distance, kind, id=f"{kind}-D{distance:g}")


@pytest.mark.parametrize("camera", CAMERAS)
@pytest.mark.parametrize("distance,kind", list(silhouette_cases()))
def test_distant_sphere_silhouette_is_exact_outside_half_a_pixel(distance, kind, camera):
    """Pixels > 0.5 px (image plane) from the silhouette: right hit/miss in depth and alpha;
    hit depths between the entry points of the bounding spheres (float32 depth slack).

    The mesh is not exact: its silhouette lies between those of ``mesh_radii``.
    """
    camera_at = CAMERAS[camera]
    sc, lens = sphere_scene(camera_at, distance, kind)
    image, _ = render_checked(sc, settings(SIZE, SIZE))
    hit_depth = image.depth < 0.5 * BACKGROUND_DEPTH
    hit_alpha = image.rgba[..., 3] > 0.5
    assert (hit_depth == hit_alpha).all(), "depth and alpha disagree on coverage"
    assert ((image.rgba[..., 3] == 0.0) | (image.rgba[..., 3] == 1.0)).all()

    r_lo, r_hi = (1.0, 1.0) if kind == "analytic" else mesh_radii(distance)
    focal_px = lens / 36.0 * SIZE
    centre_px = np.arange(SIZE) + 0.5 - 0.5 * SIZE
    x, y = np.meshgrid(centre_px, centre_px)
    rho = np.hypot(x, y)  # the camera looks at the centre: the silhouette is a circle

    def silhouette_px(r: float) -> float:
        return focal_px * r / np.sqrt(distance**2 - r**2)

    surely_hit = rho < silhouette_px(r_lo) - IMAGE_BAND_PX
    surely_miss = rho > silhouette_px(r_hi) + IMAGE_BAND_PX
    assert surely_hit.sum() > 9000 and surely_miss.sum() > 5000
    missed = surely_hit & ~hit_depth
    assert missed.sum() == 0, f"{missed.sum()} of {surely_hit.sum()} pixels missed the sphere"
    false_hits = surely_miss & hit_depth
    assert false_hits.sum() == 0, f"{false_hits.sum()} of {surely_miss.sum()} px hit empty space"

    cam_m = look_at(camera_at, camera_at + distance * AXIS)
    d = scenes.world_directions(cam_m, scenes.perspective_pixel_directions(SIZE, SIZE, lens, 36.0))
    along = d @ (distance * AXIS)
    line = np.linalg.norm(distance * AXIS - along[..., None] * d, axis=-1)
    z_scale = d @ (-cam_m[:3, 2])

    def entry_depth(r: float) -> np.ndarray:
        return (along - np.sqrt(np.maximum(r * r - line**2, 0.0))) * z_scale

    got = image.depth[surely_hit].astype(np.float64)
    slack = 4 * float(np.spacing(np.float32(distance)))  # float32 depth buffer and hit distances
    assert (got >= entry_depth(r_hi)[surely_hit] - slack).all(), "hits in front of the sphere"
    assert (got <= entry_depth(r_lo)[surely_hit] + slack).all(), "hits behind the sphere's front"
