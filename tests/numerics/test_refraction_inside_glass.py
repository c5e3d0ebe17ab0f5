"""Issue 4, case 4: refraction inside glass.

A glass sphere (ior 1.5) seen from outside, as an analytic sphere and as a closed 64 x 32
UV mesh, at several scales and far from the world origin. Every camera ray that enters is
followed the way ``Integrator._spawn`` spawns its refraction ray, with the tracer's own
functions: the hit decoded by ``surface.decode``, the direction from
``optics.refraction_cosine`` / ``optics.refract``, the origin from ``spawn.offset_origin``
with the decoded error bound, traced through the baked scene (``Accelerator.intersect``
for triangles, ``SphereSet.intersect`` with the entry sphere as ``origin_sphere``).

Expected exits are computed here, not by the tracer: for the analytic sphere in extended
precision from the camera ray (entry point, Snell, chord ``2 r cos(theta_t)``), for the
mesh by a float64 ray/triangle test against every triangle. A render through the Renderer
checks the same at image level: exactly two refraction rays per entering camera ray.
"""

from __future__ import annotations

import numpy as np
import pytest
import scenes
from numerics_support import assert_finite, render_checked
from oracles import triangle_hits

from engine.tracer.accel import NO_HIT
from engine.tracer.camera import camera_rays
from engine.tracer.film import BACKGROUND_DEPTH
from engine.tracer.integrator import MIN_GRAZING_COS
from engine.tracer.optics import refract, refraction_cosine
from engine.tracer.renderer import Renderer
from engine.tracer.scene import FresnelMode, Scene, World
from engine.tracer.spawn import offset_origin
from engine.tracer.surface import decode
from engine.tracer.vec import dot

IOR = 1.5
# A first hit closer than this (in radii) is the entry point again: the shortest real chord
# is 2 r cos(asin(1 / 1.5)) = 1.49 r, and a self-hit lands within the origin offset (~1e-5 r).
SELF_HIT_T = 1e-3
EXIT_POINT_TOLERANCE = 1e-6  # analytic exit point vs the closed form, in radii (issue 4)
# Analytic exit distance vs the long-double far root of the same spawned ray, in radii.
SPHERE_T_TOLERANCE = 1e-12
# Mesh exit distance vs a float64 test of every triangle, in radii: 8 float32 steps of the
# camera-relative coordinates (about 4 r here), Embree's precision.
MESH_T_TOLERANCE = 4e-6
IMAGE_SIZE = {"analytic": 128, "mesh": 48}
FAR = (1e5, 3e4, -7e4)
PLACEMENTS = [
    pytest.param(1.0, (0.0, 0.0, 0.0), id="unit"),
    pytest.param(1e-3, (0.0, 0.0, 0.0), id="scale1e-3"),
    pytest.param(1e3, (0.0, 0.0, 0.0), id="scale1e3"),
    pytest.param(1.0, FAR, id="at1e5"),
]


VIEWS = {  # camera position relative to the ball (in radii) and its up vector
    "oblique": ((1.0, -3.5, 2.0), (0.0, 0.0, 1.0)),
    # Down the mesh's axis: with an odd image size the central ray hits the pole vertex
    # exactly, where 64 triangles meet (vertices are where Embree's robust test can leak).
    "pole": ((0.0, 0.0, 4.0), (0.0, 1.0, 0.0)),
}


def glass_sphere_scene(
    kind: str, scale: float, offset: tuple[float, float, float], view: str = "oblique"
) -> tuple[Scene, np.ndarray, float]:
    """One glass ball of radius ``scale`` near ``offset``, camera ~4 radii away: (scene, c, r)."""
    center = np.asarray(offset, np.float64) + np.array([0.3, -0.2, 0.1]) * scale
    eye_direction, up = VIEWS[view]
    eye = center + np.asarray(eye_direction, np.float64) * scale
    cam = scenes.perspective_camera(
        scenes.look_at(eye, center, up=up), 50.0, clip_start=0.01 * scale, clip_end=100.0 * scale
    )
    mats = scenes.materials(scenes.glass(IOR, FresnelMode.EXACT))
    if kind == "analytic":
        sc = scenes.scene(cam, mats, sph=scenes.spheres([center], [scale], [0]))
    else:
        sc = scenes.scene(cam, mats, [scenes.uv_sphere_mesh(center, scale, 64, 32, material=0)])
    return sc, center, scale


def trace(
    renderer: Renderer,
    kind: str,
    origins: np.ndarray,
    directions: np.ndarray,
    tfar: float | np.ndarray,
    origin_sphere: int | np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Closest hits ``(t, prim, u, v, sphere)`` as ``Integrator._intersect`` finds them,
    but without its re-cast of missed rays: here no ray may need one."""
    n = origins.shape[0]
    tfar = np.broadcast_to(np.asarray(tfar, np.float64), (n,))
    hits = renderer.accel.intersect(kind, origins, directions, tfar)
    t, prim, u, v = hits.t, hits.prim, hits.u, hits.v
    spheres = renderer.geometry.spheres
    sphere = np.full(n, -1, np.int64)
    ids = spheres.ids(kind) if len(spheres) else np.zeros(0, np.int64)
    if ids.size:
        ts, sphere = spheres.subset(ids).intersect(
            origins, directions, np.minimum(t, tfar), np.broadcast_to(origin_sphere, (n,))
        )
        closer = sphere >= 0
        t = np.where(closer, ts, t)
        prim = np.where(closer, NO_HIT, prim)
    return t, prim, u, v, sphere


def follow_refraction(sc: Scene, size: int) -> dict:
    """Camera rays entering the glass and their refraction rays, spawned as the integrator does."""
    st = scenes.settings(size, size)
    renderer = Renderer(sc, st)
    geo = renderer.geometry
    xs, ys = np.meshgrid(np.arange(size) + 0.5, np.arange(size) + 0.5)
    o, d, far = camera_rays(sc.camera, st, xs.ravel(), ys.ravel())
    t, prim, u, v, sphere = trace(renderer, "camera", o, d, far, -1)
    hit = np.flatnonzero((prim != NO_HIT) | (sphere >= 0))
    o, d = o[hit], d[hit]
    entry = decode(geo, o, d, t[hit], prim[hit], u[hit], v[hit], sphere[hit])
    entering = dot(d, entry.ng) < 0.0
    assert entering.all(), f"{np.count_nonzero(~entering)} camera rays hit the ball from inside"
    view = -d  # Integrator._spawn from here on, for rays entering from air (n_v = 1)
    eta = np.full(hit.size, 1.0 / IOR)
    cos_i = np.clip(dot(entry.ns, view), 0.0, 1.0)
    cos_t, tir = refraction_cosine(cos_i, eta)
    assert not tir.any(), "total internal reflection on entry from air"
    direction = refract(view, entry.ns, eta, cos_t)
    # _lift_above only bends rays closer than MIN_GRAZING_COS to the surface: none here.
    assert (dot(-direction, entry.ng) >= MIN_GRAZING_COS).all()
    origin = offset_origin(entry.p, entry.ng, direction, entry.p_error)
    t2, prim2, u2, v2, sphere2 = trace(
        renderer, "refraction", origin, direction, np.inf, entry.sphere
    )
    found = (prim2 != NO_HIT) | (sphere2 >= 0)
    rows = np.flatnonzero(found)
    exit_ = decode(
        geo, origin[rows], direction[rows], t2[rows], prim2[rows], u2[rows], v2[rows], sphere2[rows]
    )
    assert_finite(entry.p, entry.ng, direction, origin, t2[rows], exit_.p, exit_.ng)
    return {
        "renderer": renderer,
        "camera_origin": o,
        "camera_direction": d,
        "entry": entry,
        "entry_prim": prim[hit],
        "origin": origin,
        "direction": direction,
        "found": found,
        "t": t2,
        "prim": prim2,
        "exit": exit_,
    }


def closed_form_exit(o: np.ndarray, d: np.ndarray, center: np.ndarray, radius: float) -> np.ndarray:
    """Exit points of camera rays (o, d) refracted into the ball, long double.

    Entry p on the sphere, Snell's cos(theta_t), refracted w = d/n + (cos_i/n - cos_t) N, and
    the exit p + 2 r cos(theta_t) w.
    """
    ld = np.longdouble
    o, d, c, r = o.astype(ld), d.astype(ld), np.asarray(center, ld), ld(radius)
    f = o - c
    b = np.sum(f * d, axis=1)
    perp = f - b[:, None] * d
    dist2 = np.sum(perp * perp, axis=1)
    assert (dist2 < r * r).all(), "the tracer entered a ball the ray misses"
    p = o + (-b - np.sqrt(r * r - dist2))[:, None] * d
    n = (p - c) / r
    cos_i = -np.sum(d * n, axis=1)
    cos_t = np.sqrt(1 - (1 - cos_i * cos_i) / ld(IOR) ** 2)
    w = d / ld(IOR) + (cos_i / ld(IOR) - cos_t)[:, None] * n
    return p + (2 * r * cos_t)[:, None] * w


def far_root(o: np.ndarray, d: np.ndarray, center: np.ndarray, radius: float) -> np.ndarray:
    """Distance from o (inside the ball) along unit d to the sphere, long double."""
    ld = np.longdouble
    f = o.astype(ld) - np.asarray(center, ld)
    d = d.astype(ld)
    b = np.sum(f * d, axis=1) / np.sum(d * d, axis=1)
    c = (np.sum(f * f, axis=1) - ld(radius) ** 2) / np.sum(d * d, axis=1)
    return (-b + np.sqrt(b * b - c)).astype(np.float64)


def camera_relative_center(sc: Scene, center: np.ndarray) -> np.ndarray:
    """The ball's centre relative to the camera, long double (the tracer's frame)."""
    eye = np.asarray(sc.camera.matrix, np.float64)[:3, 3]
    return center.astype(np.longdouble) - eye.astype(np.longdouble)


CASES = [
    pytest.param(kind, *p.values, "oblique", IMAGE_SIZE[kind], id=f"{kind}-{p.id}")
    for kind in IMAGE_SIZE
    for p in PLACEMENTS
]
CASES.append(pytest.param("mesh", 1.0, (0.0, 0.0, 0.0), "pole", 49, id="mesh-entering-at-pole"))


@pytest.mark.parametrize("kind,scale,offset,view,size", CASES)
def test_refracted_ray_never_rehits_its_entry_point_and_always_exits(
    kind, scale, offset, view, size
):
    """0 refraction rays without an exit; each first hit is the far side, never the entry."""
    sc, center, r = glass_sphere_scene(kind, scale, offset, view)
    run = follow_refraction(sc, size)
    n = run["found"].size
    assert n > 0.3 * size * size, f"only {n} camera rays enter the ball"
    misses = int(np.count_nonzero(~run["found"]))
    assert misses == 0, f"{misses} of {n} refraction rays found no exit"
    t = run["t"]
    assert t.min() > SELF_HIT_T * r, f"closest exit at t = {t.min() / r:.3g} r: a self-hit"
    exit_ = run["exit"]
    leaving = dot(run["direction"], exit_.ng)
    assert (leaving > 0.0).all(), f"{np.count_nonzero(leaving <= 0)} first hits face the ray"
    if kind == "mesh":
        same = int(np.count_nonzero(run["prim"] == run["entry_prim"]))
        assert same == 0, f"{same} refraction rays hit their own entry triangle"
        tri = run["renderer"].geometry.triangles.vertices32.astype(np.float64)
        want, _, _ = triangle_hits(run["origin"], run["direction"], tri)
        assert np.isfinite(want).all()
        err = np.abs(t - want).max() / r
        assert err <= MESH_T_TOLERANCE, f"exit distance off the float64 nearest hit by {err:.3g} r"
    else:
        want = far_root(run["origin"], run["direction"], camera_relative_center(sc, center), r)
        err = np.abs(t - want).max() / r
        assert err <= SPHERE_T_TOLERANCE, f"exit distance off the far root by {err:.3g} r"


@pytest.mark.parametrize(
    "scale,offset", [p.values for p in PLACEMENTS], ids=[p.id for p in PLACEMENTS]
)
def test_analytic_exit_point_is_the_closed_form_chord_end(scale, offset):
    """|exit - (p + 2 r cos(theta_t) w)| <= 1e-6 r for every entering camera ray."""
    sc, center, r = glass_sphere_scene("analytic", scale, offset)
    run = follow_refraction(sc, IMAGE_SIZE["analytic"])
    assert run["found"].all()
    want = closed_form_exit(
        run["camera_origin"], run["camera_direction"], camera_relative_center(sc, center), r
    )
    err = np.linalg.norm(run["exit"].p.astype(np.longdouble) - want, axis=1).astype(np.float64) / r
    assert_finite(err)
    assert err.max() <= EXIT_POINT_TOLERANCE, (
        f"exit point off the closed form by up to {err.max():.3g} r "
        f"(median {np.median(err):.3g} r) over {err.size} rays"
    )


def test_glass_ball_render_spawns_two_refraction_rays_per_entering_camera_ray():
    """Constant-Fresnel glass (no reflection rays): the Renderer's Stats count exactly 2
    refraction rays per camera ray that enters, none reflected, and every pixel shows the
    background (each entering ray leaves again with weight 1), within 1e-6."""
    size = 64
    sc, center, r = glass_sphere_scene("analytic", 1.0, (0.0, 0.0, 0.0))
    sc.materials = scenes.materials(scenes.glass(IOR, FresnelMode.CONSTANT))
    background = (0.2, 0.4, 0.6)
    sc.world = World(background=background, ambient=(0.0, 0.0, 0.0))
    image, renderer = render_checked(sc, scenes.settings(size, size))
    entering = int(np.count_nonzero(image.depth < BACKGROUND_DEPTH))
    st = scenes.settings(size, size)
    xs, ys = np.meshgrid(np.arange(size) + 0.5, np.arange(size) + 0.5)
    o, d, _ = camera_rays(sc.camera, st, xs.ravel(), ys.ravel())
    c = camera_relative_center(sc, center)
    f = o.astype(np.longdouble) - c
    b = np.sum(f * d, axis=1)
    dist2 = np.sum((f - b[:, None] * d) ** 2, axis=1)
    assert entering == int(np.count_nonzero(dist2 < r * r)) > 0.3 * size * size
    rays = renderer.stats.rays
    assert rays["camera"] == size * size
    assert rays["refraction"] == 2 * entering, f"{rays['refraction']} for {entering} entering"
    assert rays["reflection"] == 0
    np.testing.assert_allclose(
        image.rgba[..., :3], np.broadcast_to(background, (size, size, 3)), atol=1e-6
    )
