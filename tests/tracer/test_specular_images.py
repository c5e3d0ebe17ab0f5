"""Mirror and refraction images against ray geometry computed in the test (float64).

Each scene uses emissive markers on a black world, so a pixel is either the
marker's radiance times the path's reflectance or exactly zero, and every
pixel can be predicted by tracing its centre ray analytically. Pixels whose
predicted ray passes within 1e-3 of a marker's edge are left out: that margin
covers float32 hit points (1e-6 here) and nothing larger.
"""

from __future__ import annotations

import numpy as np
import pytest
import scenes
from scenes import (
    box_mesh,
    emissive,
    glass,
    grid_plane,
    look_at,
    materials,
    perspective_camera,
    perspective_pixel_directions,
    render,
    settings,
    world_directions,
)

from engine.tracer.scene import FresnelMode

EDGE_MARGIN = 1e-3


def ray_sphere_distance(o, d, c, r):
    """(distance from c to the ray's line minus r, t of the near root or inf), float64."""
    f = c - o
    t_mid = (f * d).sum(-1)
    perp = f - t_mid[..., None] * d
    dist = np.linalg.norm(perp, axis=-1)
    half = np.sqrt(np.maximum(r * r - dist * dist, 0.0))
    t = np.where((dist <= r) & (t_mid - half > 0), t_mid - half, np.inf)
    return dist - r, t


# --- mirror ------------------------------------------------------------------------------------


def test_perfect_mirror_shows_marker_at_geometrically_predicted_pixels():
    w, h, lens, sensor = 48, 32, 35.0, 36.0
    eye = np.array([0.0, -4.0, 2.0])
    cam_m = look_at(eye, (0.0, 0.0, 0.3))
    marker_c, marker_r = np.array([0.4, 0.9, 0.9]), 0.35
    refl = np.array([0.9, 0.5, 0.2])
    mats = materials(scenes.mirror(tuple(refl)), emissive((1.0, 1.0, 1.0)))
    sc = scenes.scene(
        perspective_camera(cam_m, lens, sensor),
        mats,
        [grid_plane(-20, -20, 20, 20, material=0)],
        scenes.spheres([marker_c], [marker_r], [1]),
    )
    img, _ = render(sc, settings(w, h))
    rgb = img.rgba[..., :3].astype(np.float64)

    d = world_directions(cam_m, perspective_pixel_directions(w, h, lens, sensor))
    o = np.broadcast_to(eye, d.shape)
    edge_direct, t_direct = ray_sphere_distance(o, d, marker_c, marker_r)
    t_plane = np.where(d[..., 2] < 0, -o[..., 2] / np.where(d[..., 2] < 0, d[..., 2], -1), np.inf)
    sees_plane_first = t_plane < t_direct
    p = o + np.where(np.isfinite(t_plane), t_plane, 0)[..., None] * d
    d_ref = d * [1.0, 1.0, -1.0]  # r = -v + 2 (n.v) n with n = +Z
    edge_ref, t_ref = ray_sphere_distance(p, d_ref, marker_c, marker_r)
    direct = np.isfinite(t_direct) & ~sees_plane_first
    reflected = sees_plane_first & np.isfinite(t_ref)
    clear = (np.abs(edge_direct) > EDGE_MARGIN) & (
        ~sees_plane_first | (np.abs(edge_ref) > EDGE_MARGIN)
    )
    want = np.zeros_like(rgb)
    want[direct] = 1.0
    want[reflected] = refl
    assert reflected.sum() >= 20 and direct.sum() >= 20
    np.testing.assert_allclose(rgb[clear], want[clear], rtol=0, atol=1e-6)

    # The marker's mirror image (mx, my, -mz) projects onto a pixel that shows the reflection.
    image_point = marker_c * [1.0, 1.0, -1.0]
    rot = cam_m[:3, :3]
    q = rot.T @ (image_point - eye)  # camera space
    scale = lens / sensor * w
    px = q[0] / -q[2] * scale + 0.5 * w
    py = q[1] / -q[2] * scale + 0.5 * h
    np.testing.assert_allclose(rgb[int(py), int(px)], refl, atol=1e-6)


# --- glass slab --------------------------------------------------------------------------------


SLAB_T, SLAB_IOR, FLOOR_Z = 1.0, 1.5, -0.5
STRIPE = (-0.25, 0.35)  # x-range of the emissive stripe on the floor


def slab_scene(with_slab: bool, incidence: float, fresnel=FresnelMode.CONSTANT):
    """Floor with an emissive stripe under a 1 m glass slab, ortho camera at ``incidence``."""
    d = np.array([np.sin(incidence), 0.0, -np.cos(incidence)])
    eye = np.array([0.0, 0.0, FLOOR_Z]) - 10.0 * d
    cam_m = look_at(eye, eye + d)
    a, b = STRIPE
    meshes = [
        grid_plane(-30, -30, a, 30, FLOOR_Z, material=0),
        grid_plane(a, -30, b, 30, FLOOR_Z, material=1),
        grid_plane(b, -30, 30, 30, FLOOR_Z, material=0),
    ]
    if with_slab:
        meshes.append(box_mesh((-20, -20, 0.0), (20, 20, SLAB_T), material=2))
    mats = materials(emissive((0, 0, 0)), emissive((0.0, 1.0, 0.0)), glass(SLAB_IOR, fresnel))
    return scenes.scene(scenes.ortho_camera(cam_m, 3.2, clip_end=100.0), mats, meshes), cam_m, d


def floor_x_without_slab(cam_m, d, y_cam):
    """Floor x where the ray of camera-plane height y (camera X = 0) lands, no slab."""
    o = cam_m[:3, 3] + y_cam[..., None] * cam_m[:3, 1]
    t = (o[..., 2] - FLOOR_Z) / -d[2]
    return o[..., 0] + t * d[0]


@pytest.mark.parametrize("incidence_deg", [30.0, 45.0, 60.0])
def test_glass_slab_shifts_line_by_snell_lateral_displacement(incidence_deg):
    size = 64
    i = np.radians(incidence_deg)
    r = np.arcsin(np.sin(i) / SLAB_IOR)
    shift = SLAB_T * np.sin(i - r) / np.cos(r)  # lateral displacement of the emerging ray
    _, cam_m, d = slab_scene(True, i)
    y = (np.arange(size) + 0.5 - 0.5 * size) * (3.2 / size)  # camera-plane y of each row
    a, b = STRIPE

    def predicted(y_rows):
        x = floor_x_without_slab(cam_m, d, y_rows)
        inside = (x > a) & (x < b)
        clear = (np.abs(x - a) > EDGE_MARGIN) & (np.abs(x - b) > EDGE_MARGIN)
        return inside, clear

    # Through the slab, row y sees what row y - shift sees without it (camera Y lies in the
    # plane of incidence, pointing up the slope, and the ray emerges displaced downhill).
    for with_slab, offset in ((False, 0.0), (True, shift)):
        sc, _, _ = slab_scene(with_slab, i)
        img, _ = render(sc, settings(size, size))
        green = img.rgba[..., 1].astype(np.float64)
        assert (np.abs(green - green[:, :1]) == 0).all()  # the line is straight across
        inside, clear = predicted(y - offset)
        np.testing.assert_allclose(green[clear, 0], inside[clear].astype(float), atol=1e-6)
        assert (img.rgba[..., [0, 2]] == 0).all()
    # The shift is several pixels, so a render without the slab (or with the wrong law) fails.
    assert shift / (3.2 / size) > 2.5
    assert (predicted(y - shift)[0] != predicted(y)[0]).sum() >= 4
