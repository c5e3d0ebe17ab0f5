"""Primary rays in Blender's camera conventions (looks down -Z, +Y up).

The view plane follows Blender's ``BKE_camera_params_compute_viewplane``: sensor
fit, shift, pixel aspect and orthographic scale frame the image exactly as in
Cycles. Rays are generated in camera-relative world space (the camera sits at
the origin; see :mod:`engine.tracer.geometry`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .panorama import Panorama, panorama_directions
from .sampling import concentric_disk, regular_polygon
from .scene import Camera, DepthOfField, Projection, SensorFit
from .settings import RenderSettings
from .vec import apply_linear, cross, dot, normalize, scale


@dataclass(frozen=True)
class ViewPlane:
    """Image rectangle at ``distance`` in front of the camera, camera space, metres."""

    left: float
    right: float
    bottom: float
    top: float
    distance: float  # clip_start for perspective; 1 for orthographic (unused)


def view_plane(camera: Camera, settings: RenderSettings) -> ViewPlane:
    """Blender's view plane for the full image (before any border/tile crop)."""
    winx, winy = float(settings.width), float(settings.height)
    aspx, aspy = float(settings.pixel_aspect_x), float(settings.pixel_aspect_y)
    ycor = aspy / aspx
    fit = camera.sensor_fit
    if fit == SensorFit.AUTO:
        fit = SensorFit.HORIZONTAL if aspx * winx >= aspy * winy else SensorFit.VERTICAL
        sensor = camera.sensor_width_mm
    elif fit == SensorFit.HORIZONTAL:
        sensor = camera.sensor_width_mm
    else:
        sensor = camera.sensor_height_mm
    if camera.projection == Projection.ORTHOGRAPHIC:
        pixsize, distance = camera.ortho_scale, 1.0
    else:
        pixsize, distance = sensor * camera.clip_start / camera.lens_mm, camera.clip_start
    viewfac = winx if fit == SensorFit.HORIZONTAL else ycor * winy
    pixsize /= viewfac
    dx, dy = camera.shift_x * viewfac, camera.shift_y * viewfac
    return ViewPlane(
        left=(-0.5 * winx + dx) * pixsize,
        right=(0.5 * winx + dx) * pixsize,
        bottom=(-0.5 * ycor * winy + dy) * pixsize,
        top=(0.5 * ycor * winy + dy) * pixsize,
        distance=distance,
    )


def camera_from_projection(view_to_world: np.ndarray, projection: np.ndarray) -> Camera:
    """The camera of a view given as OpenGL matrices, as Blender's viewport keeps them
    (``RegionView3D.view_matrix`` inverted, ``window_matrix``): the same frustum as a
    horizontally fitted 36 mm sensor with lens, shift and clipping, square pixels.

    A perspective ``projection`` maps camera-space (x, y, z) to x_ndc = (p00 x + p02 z)
    / -z: the image is 2 / p00 wide at distance 1, centred on (p02 / p00, p12 / p11);
    its near and far planes are p23 / (p22 -+ 1). An orthographic one is 2 / p00 wide,
    centred on (-p03 / p00, -p13 / p11), clipped at (p23 +- 1) / p22.
    """
    p = np.asarray(projection, np.float64)
    sensor = 36.0
    width = 2.0 / p[0, 0]  # at distance 1 (perspective), or in metres (orthographic)
    if p[3, 3] == 0.0:
        centre_x, centre_y = p[0, 2] / p[0, 0], p[1, 2] / p[1, 1]
        near, far = p[2, 3] / (p[2, 2] - 1.0), p[2, 3] / (p[2, 2] + 1.0)
        framing = {"projection": Projection.PERSPECTIVE, "lens_mm": sensor / width}
    else:
        centre_x, centre_y = -p[0, 3] / p[0, 0], -p[1, 3] / p[1, 1]
        near, far = (p[2, 3] + 1.0) / p[2, 2], (p[2, 3] - 1.0) / p[2, 2]
        framing = {"projection": Projection.ORTHOGRAPHIC, "ortho_scale": width}
    return Camera(
        matrix=np.asarray(view_to_world, np.float64),
        sensor_width_mm=sensor,
        sensor_fit=SensorFit.HORIZONTAL,
        shift_x=centre_x / width,
        shift_y=centre_y / width,
        clip_start=float(near),
        clip_end=float(far),
        **framing,
    )


def camera_rotation(camera: Camera) -> np.ndarray:
    """The camera's 3x3 rotation (columns = camera X, Y, Z in world), scale removed."""
    m = np.asarray(camera.matrix, np.float64)[:3, :3]
    return m / np.maximum(np.linalg.norm(m, axis=0, keepdims=True), 1e-300)


def camera_rays(
    camera: Camera,
    settings: RenderSettings,
    x: np.ndarray,
    y: np.ndarray,
    lens: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rays through image positions ``(x, y)`` in pixels (pixel i's centre is i + 0.5).

    ``lens`` holds uniform samples in [0, 1)^2 that pick each ray's point on the
    aperture when the camera has depth of field (see :class:`DepthOfField`); a
    pinhole camera ignores them. Returns camera-relative origins (n, 3) rounded to
    float32 values, unit directions (n, 3) and the distance to the far clip along
    each ray (n,), all float64. Origins start on the near clip plane, as in Blender
    (with depth of field: where the pinhole ray would, measured along the lens ray,
    as in Cycles). A panoramic camera's rays start at clip start along their direction;
    a far distance of 0 marks a ray that sees nothing (outside a fisheye's circle: black).
    """
    if camera.projection == Projection.PANORAMIC:
        return _panorama_rays(camera, settings, x, y, lens)
    plane = view_plane(camera, settings)
    u = plane.left + (plane.right - plane.left) / settings.width * np.asarray(x, np.float64)
    v = plane.bottom + (plane.top - plane.bottom) / settings.height * np.asarray(y, np.float64)
    rot = camera_rotation(camera)
    n = u.shape[0]
    dof = camera.aperture
    aperture = None
    if dof is not None and lens is not None:
        aperture = aperture_points(dof, *lens)
    if camera.projection == Projection.ORTHOGRAPHIC:
        far = np.full(n, camera.clip_end - camera.clip_start)
        if aperture is None:
            origins = _rotated(rot, u, v, -camera.clip_start)
            directions = np.broadcast_to(-rot[:, 2], (n, 3)).copy()
        else:
            # From the aperture point beside the pixel's ray to its point on the plane of
            # focus; the origin moves along that ray to the near clip plane.
            ax, ay = aperture
            along = camera.clip_start / dof.focus_distance
            origins = _rotated(
                rot, u + ax * (1.0 - along), v + ay * (1.0 - along), -camera.clip_start
            )
            directions = normalize(_rotated(rot, -ax, -ay, -dof.focus_distance))
    else:
        # Camera-space direction (a, b, -1): t along it is the z-depth, clip planes are
        # z-planes and the near-plane origin is the direction times clip_start.
        a, b = u / plane.distance, v / plane.distance
        stretch = np.sqrt(a * a + b * b + 1.0)  # length of (a, b, -1)
        far = (camera.clip_end - camera.clip_start) * stretch
        if aperture is None:
            directions = _rotated(rot, a, b, -1.0)
            origins = directions * camera.clip_start
            directions = normalize(directions)
        else:
            # From the aperture point to where the pinhole ray meets the plane of focus
            # (z = -focus_distance); the origin then moves as far along the new ray as the
            # pinhole ray travels to the near clip plane.
            ax, ay = aperture
            focus = dof.focus_distance
            directions = normalize(_rotated(rot, a * focus - ax, b * focus - ay, -focus))
            origins = _rotated(rot, ax, ay, 0.0) + scale(directions, camera.clip_start * stretch)
    return origins.astype(np.float32).astype(np.float64), directions, far


def _panorama_rays(
    camera: Camera,
    settings: RenderSettings,
    x: np.ndarray,
    y: np.ndarray,
    lens: tuple[np.ndarray, np.ndarray] | None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A panoramic camera's rays (see :func:`camera_rays`): the image spans [0, 1]^2 offset
    by the shift, as in Cycles. With depth of field each ray leaves a point of the
    aperture held across its pinhole direction D, in Cycles' frame U = the view axis
    made perpendicular to D, V = D x U, and meets the pinhole ray at the focus distance
    along it: a sphere of focus."""
    u = camera.shift_x + np.asarray(x, np.float64) / settings.width
    v = camera.shift_y + np.asarray(y, np.float64) / settings.height
    local = panorama_directions(camera.panorama or Panorama(), u, v)
    seen = local.any(axis=1)
    local[~seen] = (0.0, 0.0, -1.0)
    offsets = np.zeros_like(local)
    dof = camera.aperture
    if dof is not None and lens is not None:
        ax, ay = aperture_points(dof, *lens)
        forward = np.array([0.0, 0.0, -1.0])
        across = forward - dot(local, forward)[:, None] * local  # the axis, less D's part
        side = np.linalg.norm(across, axis=1, keepdims=True)
        across = np.where(side > 1e-12, across / np.maximum(side, 1e-300), [1.0, 0.0, 0.0])
        offsets = across * ax[:, None] + normalize(cross(local, across)) * ay[:, None]
        local = normalize(local * dof.focus_distance - offsets)
    rot = camera_rotation(camera)
    directions = normalize(apply_linear(rot, local))
    origins = apply_linear(rot, offsets) + directions * camera.clip_start
    far = np.where(seen, camera.clip_end - camera.clip_start, 0.0)
    return origins.astype(np.float32).astype(np.float64), directions, far


def aperture_points(
    dof: DepthOfField, u: np.ndarray, v: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Points (x, y) of the aperture in camera space, metres, for uniform (u, v) in [0, 1)^2:
    uniform over the disk or blade polygon, X divided by the anamorphic ratio."""
    if dof.blades >= 3:
        x, y = regular_polygon(u, v, dof.blades, dof.rotation)
    else:
        x, y = concentric_disk(u, v)
    return x * (dof.radius / dof.ratio), y * dof.radius


def _rotated(rot: np.ndarray, a: np.ndarray, b: np.ndarray, c: float) -> np.ndarray:
    """``rot @ (a, b, c)`` for per-ray a, b (n,) and a constant c, as (n, 3)."""
    out = np.empty((a.shape[0], 3))
    for row in range(3):
        out[:, row] = rot[row, 0] * a + rot[row, 1] * b + rot[row, 2] * c
    return out
