"""Lamps that rays see: sized point and spot lights, area lights and suns with an angle.

In Cycles a lamp with a size is a surface to the rays its Ray Visibility lets see it
(camera, glossy, transmission): a point or spot light of radius r is a sphere of radiance
P/(4 pi^2 r^2) (a spot's times its cone attenuation toward the viewer), an area light a
one-sided rectangle, square, disk or ellipse of radiance P/(pi A) (times its Spread's
soft-box factor), a sun of angular diameter 2h a disk in the sky of radiance
S/(pi sin^2 h). Lamps do not block the rays that see them: what lies behind adds on
(measured in Cycles 5.3: a mirror seen through a visible sized point light shows both).
A lamp without size has no surface to see, as in Cycles. A point or spot light is the
sphere Cycles intersects with Soft Falloff off; with it on (Blender's default) Cycles sees
a disk facing the viewer instead (measured in review: 14 % less light seen from three radii
away, 5 % in tests/blender/test_lamps_seen_parity.py's set-up). Positions are camera-relative
metres, as every light the tracer shades with.
"""

from __future__ import annotations

import numpy as np

from .lights import area_axes, intensity, spot_factor, spread_factor
from .scene import SURFACE_LIGHTS, AreaShape, Light, LightType
from .vec import dot

# Which Ray Visibility a ray needs to see a lamp, by the kind of ray
CAMERA, GLOSSY, TRANSMISSION = "camera", "glossy", "transmission"


def has_surface(light: Light) -> bool:
    """Whether rays can meet the lamp: a sized point or spot, an area light, a sun with an
    angle (mesh and sphere lights are surfaces of the scene already)."""
    if light.type in (LightType.POINT, LightType.SPOT):
        return light.radius_m > 0.0
    if light.type == LightType.SUN:
        return light.angle_rad > 0.0
    return light.type == LightType.AREA


def seen_by(light: Light, visibility: str) -> bool:
    """Whether rays that need ``visibility`` (CAMERA, GLOSSY, TRANSMISSION) see the lamp."""
    return has_surface(light) and bool(getattr(light, f"visible_to_{visibility}"))


def mirrors_see(light: Light) -> bool:
    """Whether mirror rays meet the light: a surface of the scene (mesh and sphere lights) or
    a lamp with a size visible to glossy rays. A smooth lobe's glint of it is what its mirror
    ray sees, so shading leaves that share out of the highlight."""
    return light.type in SURFACE_LIGHTS or seen_by(light, GLOSSY)


def angular_radius(light: Light, p: np.ndarray) -> np.ndarray:
    """(n,) the angle (radians) the lamp spans seen from points ``p`` (n, 3): a sphere's
    half-angle, an area light's as a disk of its area, a sun's half angle; 0 for lights
    that are surfaces of the scene (mesh, sphere lights)."""
    if light.type == LightType.SUN:
        return np.full(p.shape[0], 0.5 * light.angle_rad)
    if light.type == LightType.AREA:
        size = np.sqrt(area_axes(light)[3] / np.pi)
    elif light.type in (LightType.POINT, LightType.SPOT):
        size = light.radius_m
    else:
        return np.zeros(p.shape[0])
    distance = np.linalg.norm(p - light.position, axis=1)
    return np.arctan2(size, np.maximum(distance, 1e-300))


def glint_weight(light: Light, p: np.ndarray, width: np.ndarray) -> np.ndarray:
    """(n,) the share of a lamp a smooth lobe of angular width ``width`` (radians: its GGX
    alpha, 0 for a perfect mirror) at points ``p`` reflects as its highlight's glint rather
    than by its mirror ray meeting the lamp: w^4 / (w^4 + a^4) for the lamp's angular
    radius a: Veach's power heuristic between sampling the lamp (density 1 / (pi a^2) over
    its solid angle) and sampling the lobe (about 1 / (pi w^2)), the mirror ray standing in
    for the lobe's own samples (0.5 where a = w, below 1e-3 from a = 6 w). A lamp without a
    size is all glint; a perfect mirror draws every lamp with a size by its mirror ray (a
    sun of 0.5 degrees is a sharp disc in chrome, as in Cycles, not a glint as wide as the
    highlight's capped exponent).
    A lamp small against the lobe (a 1 cm bulb in a chrome ball 2 m away) is drawn by the
    glint, which light sampling reaches at every point; a large one (a softbox) by the
    mirror rays, which show its shape without the glint's sampling noise. The two add up
    to the lamp's reflection whatever the split. 0 for mesh and sphere lights, which the
    mirror rays alone draw."""
    if light.type in SURFACE_LIGHTS:
        return np.zeros(p.shape[0])
    w4 = np.asarray(width, np.float64) ** 4
    a4 = angular_radius(light, p) ** 4
    sized = a4 > 0.0
    return np.where(sized, w4 / np.where(sized, w4 + a4, 1.0), 1.0)


def seen_radiance(
    light: Light, origins: np.ndarray, directions: np.ndarray, t_max: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(rows, radiance): the rays among ``origins`` and unit ``directions`` (n, 3) that meet
    the lamp before ``t_max`` (n,) (inf: rays that escape), and the radiance (k, 3) each
    sees on it, W/(m^2 sr)."""
    if light.type == LightType.SUN:
        return _sun(light, directions, t_max)
    if light.type == LightType.AREA:
        return _area(light, origins, directions, t_max)
    return _sphere(light, origins, directions, t_max)


def _sphere(light, origins, directions, t_max):
    centre, radius = light.position, light.radius_m
    to_centre = centre - origins
    along = dot(to_centre, directions)
    # the squared distance of the line from the centre, from the component across the ray
    # (stable for distant lamps, where |to_centre|^2 - along^2 would cancel)
    across = to_centre - directions * along[:, None]
    miss2 = dot(across, across)
    half = np.sqrt(np.maximum(radius * radius - miss2, 0.0))
    t = along - half
    inside = dot(to_centre, to_centre) < radius * radius  # a ray from within sees no face
    hit = np.flatnonzero((miss2 < radius * radius) & (t > 0.0) & (t < t_max) & ~inside)
    radiance = intensity(light) / (4.0 * np.pi * np.pi * radius * radius)
    value = np.broadcast_to(radiance, (hit.size, 3))
    if light.type == LightType.SPOT:  # the cone toward the ray's own direction, as Cycles
        value = value * spot_factor(light, -directions[hit])[:, None]
    return hit, np.array(value)


def _area(light, origins, directions, t_max):
    ax, ay, normal, area = area_axes(light)
    m = np.asarray(light.matrix, np.float64)[:3, :3]
    if not area > 0.0 or not np.linalg.norm(m[:, 2]) > 0.0:  # flat to nothing: unseen
        return np.zeros(0, np.int64), np.zeros((0, 3))
    facing = -(directions @ normal)  # > 0: the ray meets the emitting side
    offset = light.position - origins
    with np.errstate(divide="ignore", invalid="ignore"):
        t = -(offset @ normal) / np.where(facing > 0.0, facing, 1.0)
    candidates = np.flatnonzero((facing > 0.0) & (t > 0.0) & (t < t_max))
    local = origins[candidates] + directions[candidates] * t[candidates, None] - light.position
    u = (local @ ax) / (ax @ ax)
    v = (local @ ay) / (ay @ ay)
    if light.shape in (AreaShape.DISK, AreaShape.ELLIPSE):
        inside = u * u + v * v <= 0.25
    else:
        inside = (np.abs(u) <= 0.5) & (np.abs(v) <= 0.5)
    hit = candidates[inside]
    radiance = intensity(light) / (np.pi * max(area, 1e-300))
    value = np.broadcast_to(radiance, (hit.size, 3))
    if light.spread_rad < np.pi:
        value = value * spread_factor(facing[hit], light.spread_rad)[:, None]
    return hit, np.array(value)


def _sun(light, directions, t_max):
    half = 0.5 * light.angle_rad
    toward = -light.direction
    hit = np.flatnonzero(np.isinf(t_max) & (directions @ toward >= np.cos(half)))
    radiance = intensity(light) / (np.pi * np.sin(half) ** 2)
    return hit, np.array(np.broadcast_to(radiance, (hit.size, 3)))
