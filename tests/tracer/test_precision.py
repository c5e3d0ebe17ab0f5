"""Floating-point robustness: distant geometry, translated and scaled scenes (numerics_notes §1, §2, §7).

The tracer works in float32 (Embree) on camera-relative coordinates; these
tests place scenes where float32 is tight and compare with float64 closed
forms computed here.
"""

from __future__ import annotations

import numpy as np
import pytest
import scenes
from scenes import (
    BACKGROUND_DEPTH,
    box_mesh,
    diffuse,
    grid_plane,
    look_at,
    materials,
    moved,
    perspective_camera,
    perspective_pixel_directions,
    point_light,
    render,
    settings,
    translation,
    world_directions,
)

from engine.tracer.scene import Camera, Projection

FAR = 1e5 * np.array([1.0, 0.3, -0.7])


# --- a unit sphere 1e4 away --------------------------------------------------------------------


@pytest.mark.parametrize("camera_at", [np.zeros(3), FAR], ids=["camera_at_origin", "camera_far"])
@pytest.mark.parametrize("kind", ["analytic", "mesh"])
def test_unit_sphere_1e4_away_is_hit_exactly_where_it_should_be(kind, camera_at):
    """Silhouette pixels agree with the analytic sphere outside a 0.5 px band; depth is right.

    The mesh (a UV sphere with its vertices on the sphere) lies between the
    sphere and its inscribed sphere of radius r_in, so for the mesh the band is
    widened to [r_in, 1].
    """
    w = h = 48
    dist = 1e4
    centre = camera_at + dist * np.array([0.6, -0.48, 0.64])
    pixel_angle = 1.0 / dist / 18.0  # the silhouette is about 18 px in radius
    lens, sensor = 36.0 / (w * pixel_angle), 36.0
    cam_m = look_at(camera_at, centre)
    cam = perspective_camera(cam_m, lens, sensor, clip_start=0.1, clip_end=3e4)
    mats = materials(diffuse((0.5, 0.5, 0.5)))
    if kind == "analytic":
        sc = scenes.scene(cam, mats, sph=scenes.spheres([centre], [1.0], [0]))
        r_in = 1.0
    else:
        mesh = scenes.uv_sphere_mesh(centre, 1.0, 64, 32)
        tri = mesh.vertices[mesh.triangles] - centre
        n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        r_in = float(np.min(np.abs((n * tri[:, 0]).sum(1)) / np.linalg.norm(n, axis=1)))
        assert 0.99 < r_in < 1.0
        sc = scenes.scene(cam, mats, [mesh])
    img, _ = render(sc, settings(w, h))
    assert np.isfinite(img.rgba).all()
    hit = img.depth < 0.5 * BACKGROUND_DEPTH

    d = world_directions(cam_m, perspective_pixel_directions(w, h, lens, sensor))
    f = centre - camera_at
    along = d @ f
    line_dist = np.linalg.norm(f - along[..., None] * d, axis=-1)
    band = 0.5 * pixel_angle * dist
    surely_hit = line_dist < r_in - band
    surely_miss = line_dist > 1.0 + band
    assert surely_hit.sum() > 500 and surely_miss.sum() > 500
    assert hit[surely_hit].all(), f"{(~hit[surely_hit]).sum()} pixels missed the sphere"
    assert not hit[surely_miss].any(), f"{hit[surely_miss].sum()} pixels hit empty space"

    # z-depth of the hits: between the entry points of the outer and the inscribed sphere.
    forward = -cam_m[:3, 2]
    z_scale = d @ forward

    def entry(radius):
        return (along - np.sqrt(np.maximum(radius**2 - line_dist**2, 0.0))) * z_scale

    got = img.depth[surely_hit].astype(np.float64)
    slack = 4 * np.spacing(np.float32(dist))  # float32 depth buffer and hit distances
    assert (got >= entry(1.0)[surely_hit] - slack).all()
    assert (got <= entry(r_in)[surely_hit] + slack).all()


# --- the same scene far away, and scaled -------------------------------------------------------


@pytest.mark.parametrize(
    "distance,placement",
    [
        (1e5, "baked"),
        (1e5, "instanced"),
        (1e7, "instanced"),
        (1e7, "baked"),
    ],
)
def test_scene_moved_far_away_renders_the_same_image(distance, placement):
    """Camera, lights and geometry all moved: >= 99.9 % of pixels within 1/255 (notes §7.4)."""
    st = settings(48, 40, shadow_samples=4)
    near, _ = render(scenes.showcase_scene(np.zeros(3), placement=placement), st)
    offset = distance * FAR / np.linalg.norm(FAR)
    far, _ = render(scenes.showcase_scene(offset, placement=placement), st)
    assert np.isfinite(far.rgba).all()
    diff = np.abs(far.rgba - near.rgba).max(axis=2)
    assert (diff <= 1 / 255).mean() >= 0.999, f"{(diff > 1 / 255).sum()} pixels differ"


LIGHT_LOCAL = np.array([-3.0, -1.2, 3.5])  # about 48 degrees above the plane at the box
BOX = (np.array([-0.5, -0.5, 0.0]), np.array([0.5, 0.5, 1.0]))  # resting on the plane
POWER_LOCAL = 100.0
SIZE, ORTHO = 48, 3.6
# Pixel column 30 has x = (30.5 - 24) * ORTHO / SIZE + 0.0145 = 0.502: 0.002 from the box's
# +x side, in its contact shadow.
CAM_XY = (0.0145, 0.45)


def segment_hits_box(p, q, lo, hi):
    """Whether segments p -> q (..., 3) pass through the open box (slab test, float64)."""
    d = q - p
    with np.errstate(divide="ignore", invalid="ignore"):
        t0 = (lo - p) / d
        t1 = (hi - p) / d
    t_near = np.nanmax(np.minimum(t0, t1), axis=-1)
    t_far = np.nanmin(np.maximum(t0, t1), axis=-1)
    return (t_near < t_far) & (t_far > 0) & (t_near < 1)


def contact_scene(scale: float, offset: np.ndarray, rot: np.ndarray, placement="instanced"):
    """The local scene mapped by x -> rot (scale x) + offset; light power scaled by scale^2.

    ``placement``: "instanced" keeps the meshes in local units with the mapping as
    their object matrix (as Blender objects are); "baked" stores world coordinates
    in the vertices (an applied transform).
    """
    m = translation(offset) @ rot @ np.diag([scale, scale, scale, 1.0])
    mats = materials(diffuse((0.5, 0.5, 0.5)))
    meshes = [grid_plane(-4, -4, 4, 4, cells=16), box_mesh(*BOX)]
    if placement == "baked":
        meshes = [moved(mesh, m) for mesh in meshes]
    else:
        for mesh in meshes:
            mesh.instances = m[None].copy()
    light = point_light(scenes.transform_points(m, LIGHT_LOCAL), POWER_LOCAL * scale**2)
    cam_m = translation(offset) @ rot @ translation(np.array([*CAM_XY, 10.0]) * scale)
    cam = Camera(
        cam_m,
        projection=Projection.ORTHOGRAPHIC,
        ortho_scale=ORTHO * scale,
        clip_start=0.1 * scale,
        clip_end=100.0 * scale,
    )
    return scenes.scene(cam, mats, meshes, lights=[light])


def contact_expectation():
    """Per pixel (local units): expected radiance, whether it is shadowed, and a clear mask."""
    x, y = scenes.ortho_pixel_offsets(SIZE, SIZE, ORTHO)
    x, y = x + CAM_XY[0], y + CAM_XY[1]
    lo, hi = BOX
    on_top = (np.abs(x) < 0.5) & (np.abs(y) < 0.5)
    z = np.where(on_top, 1.0, 0.0)
    p = np.stack([x, y, z], -1)
    d = LIGHT_LOCAL - p
    d2 = (d * d).sum(-1)
    lit_value = 0.5 / np.pi * POWER_LOCAL / (4 * np.pi * d2) * d[..., 2] / np.sqrt(d2)
    shadowed = ~on_top & segment_hits_box(p, np.broadcast_to(LIGHT_LOCAL, p.shape), lo, hi)
    clear = np.ones_like(on_top)
    delta = 1e-3  # 1/75 px: the answer must not change within this distance of the pixel centre
    for dx, dy in ((delta, 0), (-delta, 0), (0, delta), (0, -delta)):
        xs, ys = x + dx, y + dy
        top_s = (np.abs(xs) < 0.5) & (np.abs(ys) < 0.5)
        ps = np.stack([xs, ys, np.where(top_s, 1.0, 0.0)], -1)
        sh_s = ~top_s & segment_hits_box(ps, np.broadcast_to(LIGHT_LOCAL, ps.shape), lo, hi)
        clear &= (top_s == on_top) & (sh_s == shadowed)
    return np.where(shadowed, 0.0, lit_value), shadowed, clear, np.abs(x - 0.5) < 0.01


ROT = scenes.rotation((1.0, 2.0, 3.0), 0.7)


def contact_cases():
    for placement in ("instanced", "baked"):
        for offset_name, offset in (("at_origin", np.zeros(3)), ("moved_1e5", FAR)):
            for scale in (1e-4, 1.0, 1e3):
                yield pytest.param(
                    scale, offset, placement, id=f"{placement}-{offset_name}-x{scale:g}"
                )


@pytest.mark.parametrize("scale,offset,placement", list(contact_cases()))
def test_scaled_scene_has_no_acne_and_no_contact_shadow_leaks(scale, offset, placement):
    """A tilted plane with a box resting on it, every pixel against the float64 closed form.

    Lit pixels must equal Kd/pi * P/(4 pi d^2) * cos (a false shadow is acne); pixels
    whose segment to the light passes through the box must be exactly 0 (light there
    is a leak), down to a pixel column 0.002 units from the box's base.
    """
    img, _ = render(contact_scene(scale, offset, ROT, placement), settings(SIZE, SIZE))
    got = img.rgba[..., 0].astype(np.float64)
    want, shadowed, clear, next_to_box = contact_expectation()
    assert np.isfinite(got).all()
    lit = clear & ~shadowed
    acne = lit & ~np.isclose(got, want, rtol=1e-4, atol=0)
    leaks = clear & shadowed & (got != 0.0)
    assert (clear & shadowed).sum() > 100 and (clear & shadowed & next_to_box).sum() >= 5
    assert acne.sum() == 0, f"{acne.sum()} of {lit.sum()} lit pixels wrong (acne)"
    assert leaks.sum() == 0, f"{leaks.sum()} of {(clear & shadowed).sum()} shadow pixels leak"
