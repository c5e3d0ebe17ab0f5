"""Panoramic cameras' ray directions, as Cycles makes them (kernel/camera/projection.h).

A panoramic camera maps the image to directions without a view plane. The image spans
[0, 1] x [0, 1] (u rightwards, v upwards), offset by the camera's shift. Each projection
gives a direction in its own frame, where +X is the view direction, +Y its left and +Z up
(the mirror ball looks down -Y instead). Cycles' camera matrix turns that frame into
Blender's camera space (-Z forward, +Y up). Where a projection has no direction (outside
a fisheye's circle), the ray sees nothing: Cycles writes nothing there, so those pixels are
black and opaque, film transparent or not.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np


class PanoramaType(enum.IntEnum):
    EQUIRECTANGULAR = 0
    EQUIANGULAR_CUBEMAP_FACE = 1
    MIRRORBALL = 2
    FISHEYE_EQUIDISTANT = 3
    FISHEYE_EQUISOLID = 4
    FISHEYE_LENS_POLYNOMIAL = 5
    CENTRAL_CYLINDRICAL = 6


@dataclass(frozen=True)
class Panorama:
    """A panoramic camera's projection and its settings (angles in radians, lengths in
    millimetres as Blender's camera data gives them)."""

    kind: PanoramaType = PanoramaType.EQUIRECTANGULAR
    latitude_min: float = -0.5 * np.pi
    latitude_max: float = 0.5 * np.pi
    longitude_min: float = -np.pi
    longitude_max: float = np.pi
    fisheye_fov: float = np.pi
    fisheye_lens_mm: float = 10.5
    sensor_width_mm: float = 36.0  # the sensor fitted to the image, for the lens fisheyes
    sensor_height_mm: float = 24.0
    polynomial: tuple[float, ...] = (0.0, -0.0197, 0.0, 0.0, 0.0)  # k0..k4, radians per mm^i
    cylinder_u: tuple[float, float] = (-np.pi, np.pi)  # central cylindrical: angles
    cylinder_v: tuple[float, float] = (-1.0, 1.0)  # its heights over its radius


def fitted_sensor(
    width_mm: float, height_mm: float, fit: str, width_px: float, height_px: float
) -> tuple[float, float]:
    """The sensor's width and height (mm) fitted to the image's aspect, as Cycles fits it
    for the lens fisheyes: the fitted side keeps its size (AUTO: the longer side, at the
    sensor width), the other follows the image."""
    horizontal = width_px > height_px if fit == "AUTO" else fit == "HORIZONTAL"
    size = height_mm if fit == "VERTICAL" else width_mm
    if horizontal:
        return size, size * height_px / width_px
    return size * width_px / height_px, size


def _polar(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Radius and the angle phi of (x, y) from +x, as Cycles takes it: acos(x / r), negated
    below the axis (0 at the centre)."""
    r = np.hypot(x, y)
    phi = np.arccos(np.clip(np.divide(x, r, out=np.zeros_like(x), where=r > 0.0), -1.0, 1.0))
    return r, np.where(y < 0.0, -phi, phi)


def _fisheye_direction(theta: np.ndarray, phi: np.ndarray) -> np.ndarray:
    sin_theta = np.sin(theta)
    return np.stack([np.cos(theta), -np.cos(phi) * sin_theta, np.sin(phi) * sin_theta], axis=1)


def panorama_directions(panorama: Panorama, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Unit directions (n, 3) in Blender's camera space for image positions u, v in [0, 1]
    (plus shift); zero rows where the projection has none."""
    kind = panorama.kind
    seen = np.ones(u.shape[0], bool)
    if kind == PanoramaType.EQUIRECTANGULAR:
        phi = -panorama.longitude_min - u * (panorama.longitude_max - panorama.longitude_min)
        theta = (
            0.5 * np.pi
            - panorama.latitude_min
            - v * (panorama.latitude_max - panorama.latitude_min)
        )
        d = np.stack(
            [np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], axis=1
        )
    elif kind == PanoramaType.MIRRORBALL:
        x, z = 2.0 * u - 1.0, 2.0 * v - 1.0
        seen = x * x + z * z <= 1.0
        y = -np.sqrt(np.maximum(1.0 - x * x - z * z, 0.0))
        ball = np.stack([x, y, z], axis=1)  # the ball's normal; the view comes along +Y
        d = 2.0 * -y[:, None] * ball - np.array([0.0, -1.0, 0.0])
        return _from_mirrorball(d) * seen[:, None]
    elif kind == PanoramaType.FISHEYE_EQUIDISTANT:
        r, phi = _polar(2.0 * (u - 0.5), 2.0 * (v - 0.5))
        seen = r <= 1.0
        d = _fisheye_direction(r * 0.5 * panorama.fisheye_fov, phi)
    elif kind == PanoramaType.FISHEYE_EQUISOLID:
        r, phi = _polar((u - 0.5) * panorama.sensor_width_mm, (v - 0.5) * panorama.sensor_height_mm)
        lens = panorama.fisheye_lens_mm
        seen = r <= 2.0 * lens * np.sin(0.25 * panorama.fisheye_fov)
        d = _fisheye_direction(2.0 * np.arcsin(np.minimum(r / (2.0 * lens), 1.0)), phi)
    elif kind == PanoramaType.FISHEYE_LENS_POLYNOMIAL:
        r, phi = _polar((u - 0.5) * panorama.sensor_width_mm, (v - 0.5) * panorama.sensor_height_mm)
        k = panorama.polynomial
        theta = -(k[0] + r * (k[1] + r * (k[2] + r * (k[3] + r * k[4]))))
        seen = np.abs(theta) <= 0.5 * panorama.fisheye_fov
        d = _fisheye_direction(theta, phi)
    elif kind == PanoramaType.CENTRAL_CYLINDRICAL:
        (u_min, u_max), (v_min, v_max) = panorama.cylinder_u, panorama.cylinder_v
        phi = u_min + u * (u_max - u_min)
        height = v_min + v * (v_max - v_min)
        d = np.stack([np.cos(phi), -np.sin(phi), height], axis=1)
        d /= np.linalg.norm(d, axis=1, keepdims=True)
    else:  # EQUIANGULAR_CUBEMAP_FACE: a cube face seen at equal angles
        a, b = 0.5 * np.pi * (u - 0.5), 0.5 * np.pi * (v - 0.5)
        d = np.stack([np.ones_like(u), -np.tan(a), np.tan(b)], axis=1)
        d /= np.linalg.norm(d, axis=1, keepdims=True)
    return _from_panorama(d) * seen[:, None]


def _from_panorama(d: np.ndarray) -> np.ndarray:
    """Panorama frame (+X forward, +Y left, +Z up) to Blender's camera space."""
    return np.stack([-d[:, 1], d[:, 2], -d[:, 0]], axis=1)


def _from_mirrorball(d: np.ndarray) -> np.ndarray:
    """The mirror ball's frame (-Y forward, +Z up) to Blender's camera space."""
    return np.stack([d[:, 0], d[:, 2], d[:, 1]], axis=1)
