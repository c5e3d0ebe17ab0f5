"""Small scene builders and camera geometry shared by the tracer tests.

Everything here is written from Blender's and the textbooks' definitions, not
from the tracer's code: pixel-centre positions follow Blender's view plane
(``BKE_camera_params_compute_viewplane``) and classic ray tracing's
``u = l + (r - l)(i + 0.5)/nx``, so tests can predict what each pixel sees.

Conventions: cameras look down their local -Z with +Y up; image rows go
bottom-up, so ``image.rgba[j, i]`` is pixel column ``i`` of row ``j`` from the
bottom.
"""

from __future__ import annotations

import numpy as np

from engine.tracer.irradiance import ambient_by_normal
from engine.tracer.renderer import Image, Renderer
from engine.tracer.scene import (
    AreaShape,
    Camera,
    FresnelMode,
    Light,
    LightType,
    Materials,
    Mesh,
    Projection,
    Scene,
    Spheres,
    World,
)
from engine.tracer.settings import PixelFilter, RenderSettings
from engine.tracer.textures import Extension, ImageTexture, TextureCoordinates

BLACK = (0.0, 0.0, 0.0)
BACKGROUND_DEPTH = 1e10  # Blender's depth where nothing was hit


# --- transforms -------------------------------------------------------------------------------


def translation(p) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = p
    return m


def rotation(axis, angle_rad: float) -> np.ndarray:
    """4x4 rotation about ``axis`` (Rodrigues)."""
    a = np.asarray(axis, np.float64)
    a = a / np.linalg.norm(a)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    m = np.eye(4)
    m[:3, :3] = np.eye(3) + np.sin(angle_rad) * k + (1 - np.cos(angle_rad)) * (k @ k)
    return m


def look_at(eye, target, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """Object-to-world matrix of a camera (or light) at ``eye`` whose -Z points at ``target``."""
    eye = np.asarray(eye, np.float64)
    f = np.asarray(target, np.float64) - eye
    f /= np.linalg.norm(f)
    r = np.cross(f, up)
    if np.linalg.norm(r) < 1e-9:  # looking along ``up``: any perpendicular will do
        r = np.cross(f, (0.0, 1.0, 0.0) if abs(f[1]) < 0.9 else (1.0, 0.0, 0.0))
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = r, u, -f, eye
    return m


def pointing(position, direction) -> np.ndarray:
    """Matrix of a light at ``position`` whose local -Z is ``direction``."""
    p = np.asarray(position, np.float64)
    return look_at(p, p + np.asarray(direction, np.float64), up=_any_up(direction))


def _any_up(direction) -> tuple[float, float, float]:
    d = np.asarray(direction, np.float64)
    d = d / np.linalg.norm(d)
    return (0.0, 1.0, 0.0) if abs(d[2]) > 0.9 else (0.0, 0.0, 1.0)


def transform_points(m: np.ndarray, p: np.ndarray) -> np.ndarray:
    p = np.asarray(p, np.float64)
    return p @ m[:3, :3].T + m[:3, 3]


# --- materials ---------------------------------------------------------------------------------


def diffuse(kd=(0.5, 0.5, 0.5), **extra) -> dict:
    """A pure Lambert material: no ambient response, no highlight, opaque."""
    return {"kd": kd, "ka": BLACK, "ks": BLACK, "mirror": BLACK, **extra}


def emissive(emission) -> dict:
    """A black surface that only emits ``emission`` (radiance): a marker."""
    return {"kd": BLACK, "ka": BLACK, "ks": BLACK, "mirror": BLACK, "emission": emission}


def mirror(reflectance=(1.0, 1.0, 1.0)) -> dict:
    return {"kd": BLACK, "ka": BLACK, "ks": BLACK, "mirror": reflectance}


def glass(ior: float, fresnel: int, alpha: float = 0.0) -> dict:
    return {
        "kd": BLACK,
        "ka": BLACK,
        "ks": BLACK,
        "mirror": BLACK,
        "alpha": alpha,
        "ior": ior,
        "fresnel": int(fresnel),
    }


def materials(*rows: dict) -> Materials:
    return Materials.from_rows(list(rows))


# --- meshes ------------------------------------------------------------------------------------


def grid_plane(x0, y0, x1, y1, z=0.0, cells=1, material=0, name="plane") -> Mesh:
    """The rectangle [x0, x1] x [y0, y1] at height z, split into cells x cells quads, normal +Z."""
    xs = np.linspace(x0, x1, cells + 1)
    ys = np.linspace(y0, y1, cells + 1)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    verts = np.stack([gx.ravel(), gy.ravel(), np.full(gx.size, float(z))], axis=1)
    idx = np.arange(gx.size).reshape(cells + 1, cells + 1)
    a, b = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel()
    c, d = idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    tris = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)]).astype(np.int32)
    mats = np.broadcast_to(np.asarray(material, np.int32), (tris.shape[0],)).copy()
    return Mesh(verts, tris, mats, name=name)


def box_mesh(lo, hi, material=0, name="box") -> Mesh:
    """Axis-aligned box with outward-facing triangles (12 of them)."""
    lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
    corners = np.array(
        [[(hi if (k >> a) & 1 else lo)[a] for a in range(3)] for k in range(8)], np.float64
    )
    # Corner k has x from bit 0, y from bit 1, z from bit 2.
    quads = [
        (0, 2, 3, 1),  # z = lo, normal -Z
        (4, 5, 7, 6),  # z = hi, normal +Z
        (0, 1, 5, 4),  # y = lo, normal -Y
        (2, 6, 7, 3),  # y = hi, normal +Y
        (0, 4, 6, 2),  # x = lo, normal -X
        (1, 3, 7, 5),  # x = hi, normal +X
    ]
    tris = []
    for a, b, c, d in quads:
        tris += [(a, b, c), (a, c, d)]
    return Mesh(corners, np.array(tris, np.int32), np.full(12, material, np.int32), name=name)


def uv_sphere_mesh(center, radius, n_lon=64, n_lat=32, material=0, name="uvsphere") -> Mesh:
    """A closed UV sphere whose vertices lie on the sphere, outward winding, flat shaded."""
    theta = np.linspace(0.0, np.pi, n_lat + 1)[1:-1]
    phi = np.linspace(0.0, 2 * np.pi, n_lon, endpoint=False)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    ring = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], -1).reshape(-1, 3)
    verts = np.concatenate([[[0, 0, 1.0]], ring, [[0, 0, -1.0]]]) * radius + np.asarray(center)
    top, bottom = 0, verts.shape[0] - 1

    def at(i, j):
        return 1 + i * n_lon + (j % n_lon)

    tris = []
    for j in range(n_lon):
        tris.append((top, at(0, j), at(0, j + 1)))
        tris.append((bottom, at(n_lat - 2, j + 1), at(n_lat - 2, j)))
    for i in range(n_lat - 2):
        for j in range(n_lon):
            a, b, c, d = at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)
            tris += [(a, b, c), (a, c, d)]
    tris = np.array(tris, np.int32)
    return Mesh(verts, tris, np.full(tris.shape[0], material, np.int32), name=name)


def moved(mesh: Mesh, m: np.ndarray) -> Mesh:
    """The mesh with its vertices transformed by ``m`` (baked, not an instance)."""
    return Mesh(
        transform_points(m, mesh.vertices),
        mesh.triangles.copy(),
        mesh.material_ids.copy(),
        None if mesh.corner_normals is None else mesh.corner_normals @ np.linalg.inv(m[:3, :3]),
        name=mesh.name,
    )


def spheres(centers, radii, material_ids) -> Spheres:
    return Spheres(
        np.asarray(centers, np.float64).reshape(-1, 3),
        np.asarray(radii, np.float64).reshape(-1),
        np.asarray(material_ids, np.int32).reshape(-1),
    )


# --- lights ------------------------------------------------------------------------------------


def point_light(position, power_w, color=(1.0, 1.0, 1.0), **kw) -> Light:
    return Light(LightType.POINT, color, float(power_w), translation(position), **kw)


def spot_light(position, direction, power_w, size_rad, blend, **kw) -> Light:
    return Light(
        LightType.SPOT,
        (1.0, 1.0, 1.0),
        float(power_w),
        pointing(position, direction),
        spot_size_rad=size_rad,
        spot_blend=blend,
        **kw,
    )


def sun_light(direction, strength, **kw) -> Light:
    return Light(
        LightType.SUN, (1.0, 1.0, 1.0), float(strength), pointing((0, 0, 0), direction), **kw
    )


def area_light(position, direction, power_w, shape, size_x, size_y=None, **kw) -> Light:
    return Light(
        LightType.AREA,
        (1.0, 1.0, 1.0),
        float(power_w),
        pointing(position, direction),
        shape=shape,
        size_x_m=size_x,
        size_y_m=size_x if size_y is None else size_y,
        **kw,
    )


# --- cameras and pixel geometry ----------------------------------------------------------------


def ortho_camera(matrix, ortho_scale, clip_start=0.1, clip_end=1000.0) -> Camera:
    return Camera(
        np.asarray(matrix, np.float64),
        projection=Projection.ORTHOGRAPHIC,
        ortho_scale=ortho_scale,
        clip_start=clip_start,
        clip_end=clip_end,
    )


def ortho_down(center_xy, height, ortho_scale, clip_start=0.1, clip_end=1000.0) -> Camera:
    """Orthographic camera above ``center_xy`` looking straight down (camera X = world X)."""
    cx, cy = center_xy
    return ortho_camera(translation((cx, cy, height)), ortho_scale, clip_start, clip_end)


def perspective_camera(matrix, lens_mm=50.0, sensor_mm=36.0, clip_start=0.1, clip_end=1000.0):
    return Camera(
        np.asarray(matrix, np.float64),
        projection=Projection.PERSPECTIVE,
        lens_mm=lens_mm,
        sensor_width_mm=sensor_mm,
        clip_start=clip_start,
        clip_end=clip_end,
    )


def ortho_pixel_offsets(width: int, height: int, ortho_scale: float):
    """Camera-plane (x, y) of every pixel centre of an orthographic camera, each (height, width).

    Blender, horizontal fit (width >= height, square pixels): one pixel spans
    ``ortho_scale / width`` and the image is centred on the camera axis.
    """
    assert width >= height
    size = ortho_scale / width
    i = np.arange(width)
    j = np.arange(height)
    x = (i + 0.5 - 0.5 * width) * size
    y = (j + 0.5 - 0.5 * height) * size
    return np.meshgrid(x, y)  # (height, width) each


def perspective_pixel_directions(width: int, height: int, lens_mm: float, sensor_mm: float):
    """Unit camera-space directions (height, width, 3) through pixel centres (horizontal fit).

    The image plane at distance 1 spans ``sensor/lens`` horizontally.
    """
    assert width >= height
    size = sensor_mm / lens_mm / width
    x = (np.arange(width) + 0.5 - 0.5 * width) * size
    y = (np.arange(height) + 0.5 - 0.5 * height) * size
    gx, gy = np.meshgrid(x, y)
    d = np.stack([gx, gy, -np.ones_like(gx)], axis=-1)
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def world_directions(camera_matrix: np.ndarray, directions_cam: np.ndarray) -> np.ndarray:
    rot = np.asarray(camera_matrix, np.float64)[:3, :3]
    rot = rot / np.linalg.norm(rot, axis=0, keepdims=True)
    return directions_cam @ rot.T


# --- reference formulas ------------------------------------------------------------------------


def highlight_lobe(n: float, n_dot_h, n_dot_l, n_dot_v):
    """The highlight per unit Ks and irradiance E N.L, written from its definition: the
    Blinn-Phong distribution (n + 2)/(2 pi) (N.H)^n over 4, with Smith's G1 of the Beckmann
    surface alpha = sqrt(2/(n + 2)) by Walter et al.'s (2007) rational fit, G1(L) G1(V) /
    (N.L N.V)."""

    def g1_over_cos(c):
        c = np.asarray(c, np.float64)
        a = c / (np.sqrt(2.0 / (n + 2.0)) * np.sqrt(np.maximum(1.0 - c * c, 1e-300)))
        g = np.where(a < 1.6, (3.535 * a + 2.181 * a**2) / (1 + 2.276 * a + 2.577 * a**2), 1.0)
        return np.where(c > 0.0, g / np.maximum(c, 1e-300), 0.0)

    return (
        (n + 2.0)
        / (8.0 * np.pi)
        * np.power(n_dot_h, n)
        * g1_over_cos(n_dot_l)
        * g1_over_cos(n_dot_v)
    )


# --- rendering ---------------------------------------------------------------------------------


def settings(width=32, height=32, **kw) -> RenderSettings:
    """Render settings for tests: pixel centres (1 sample, box filter) unless told otherwise."""
    base = {
        "width": width,
        "height": height,
        "samples": 1,
        "pixel_filter": PixelFilter.BOX,
        "threads": 1,
    }
    base.update(kw)
    return RenderSettings(**base)


def rising_world_map(height: int = 256, mapping: np.ndarray | None = None) -> ImageTexture:
    """An equirectangular map of radiance 1 + z (rows by latitude, row 0 at the bottom):
    its irradiance is pi (1 + 2/3 n_z) exactly (bands 0 and 1 hold a linear function)."""
    latitude = ((np.arange(height) + 0.5) / height - 0.5) * np.pi
    rows = (1.0 + np.sin(latitude))[:, None, None]
    pixels = np.broadcast_to(rows, (height, 2 * height, 3)).astype(np.float32)
    return ImageTexture(
        np.ascontiguousarray(pixels),
        extension=Extension.REPEAT,
        coordinates=TextureCoordinates.GENERATED,
        mapping=np.eye(4) if mapping is None else mapping,
        projection="EQUIRECTANGULAR",
    )


def rising_world() -> World:
    """A world whose background and ambient light are :func:`rising_world_map` (mean 1),
    the film clear where it is seen."""
    texture = rising_world_map()
    return World(
        background=(1.0, 1.0, 1.0),
        ambient=(1.0, 1.0, 1.0),
        camera_sees_background=False,
        background_texture=texture,
        ambient_by_normal=ambient_by_normal(texture),
    )


def black_world(**kw) -> World:
    return World(background=BLACK, ambient=BLACK, **kw)


def scene(camera, mats, meshes=(), sph=None, lights=(), world=None) -> Scene:
    return Scene(
        camera,
        mats,
        list(meshes),
        Spheres.empty() if sph is None else sph,
        list(lights),
        black_world() if world is None else world,
    )


def render(sc: Scene, st: RenderSettings) -> tuple[Image, Renderer]:
    r = Renderer(sc, st)
    return r.render_image(), r


def two_boxes_and_a_sphere():
    """Boxes with object pass indices 3 and 7 (materials 2 and 4), a sphere of index 5,
    on a floor of index 0, seen from 10 m above (8 m across)."""
    left = box_mesh((-3.0, -1.0, 0.0), (-1.0, 1.0, 2.0), material=1)
    left.instance_pass_index = np.array([3])
    right = box_mesh((1.0, -1.0, 0.0), (3.0, 1.0, 2.0), material=2)
    right.instance_pass_index = np.array([7])
    sph = spheres([(0.0, 2.5, 1.0)], [1.0], [2])
    sph.pass_index = np.array([5])
    return scene(
        ortho_down((0.0, 0.0), 10.0, 8.0),
        materials(diffuse(), diffuse(pass_index=2), diffuse(pass_index=4)),
        [grid_plane(-9, -9, 9, 9, material=0), left, right],
        sph,
        lights=[sun_light((0.0, 0.0, -1.0), 1.0)],
    )


def showcase_scene(offset=(0.0, 0.0, 0.0), soft=True, placement="baked") -> Scene:
    """Plane, box, analytic and mesh spheres, a mirror and a glass ball; hard and soft lights.

    Everything is placed at ``offset``: with ``placement="baked"`` the vertices hold
    world coordinates, with ``"instanced"`` the offset is the meshes' object matrix.
    ``soft`` adds lights with size: a square area light, a point light with a
    radius and a sun with an angle (each takes several shadow samples).
    """
    offset = np.asarray(offset, np.float64)
    m = translation(offset)
    mats = materials(
        diffuse((0.7, 0.7, 0.7)),
        diffuse((0.2, 0.5, 0.8), ks=(0.3, 0.3, 0.3), shininess=80.0),
        mirror((0.8, 0.8, 0.8)),
        glass(1.5, FresnelMode.EXACT),
    )
    meshes = [
        grid_plane(-4, -4, 4, 4, cells=8, material=0),
        box_mesh((-1.6, -0.4, 0.0), (-0.6, 0.6, 1.0), material=1),
        uv_sphere_mesh((1.3, 0.9, 0.6), 0.6, 24, 12, material=2),
    ]
    for i, mesh in enumerate(meshes):
        if placement == "baked":
            meshes[i] = moved(mesh, m)
        else:
            mesh.instances = m[None].copy()
    sph = spheres(np.array([[0.2, -0.6, 0.5], [1.2, -1.2, 0.4]]) + offset, [0.5, 0.4], [3, 1])
    lights = [point_light(offset + (2.0, -3.0, 4.0), 300.0)]
    if soft:
        lights += [
            area_light(offset + (-2.0, 1.0, 3.0), (0.3, 0.0, -1.0), 150.0, AreaShape.SQUARE, 0.5),
            point_light(offset + (-1.0, -3.0, 2.5), 80.0, color=(0.4, 0.6, 1.0), radius_m=0.3),
            sun_light((0.5, 0.6, -1.0), 0.5, angle_rad=0.1),
        ]
    cam = perspective_camera(look_at(offset + (0.5, -6.0, 3.5), offset + (0.0, 0.0, 0.4)), 35.0)
    world = World(background=(0.05, 0.05, 0.1), ambient=(0.02, 0.02, 0.02))
    return scene(cam, mats, meshes, sph, lights, world)
