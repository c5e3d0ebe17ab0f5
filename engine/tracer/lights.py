"""Light sampling and radiometry in Cycles' units.

For a batch of shading points each light yields ``k`` samples: a unit direction
toward the light, the distance a shadow ray must cover, and the irradiance
``E`` the sample delivers to a surface facing it (already divided by ``k``).
The surface applies ``max(0, N.L)`` and its BRDF. Units follow Cycles
(``intern/cycles/scene/light.cpp``, checked against Cycles in bpy 5.3):

- point, radius 0: intensity ``P/(4 pi)`` W/sr, so ``E = P/(4 pi d^2)``;
- point with radius r: a disk of radiance ``P/(4 pi^2 r^2)`` facing the point,
  giving ``E = P/(4 pi (d^2 + r^2))`` on axis;
- spot: the point light times ``smoothstep((cos a - cos(size/2)) / ((1 - cos(size/2)) blend))``;
- sun: ``E = strength`` W/m^2 at normal incidence, from a disk of angular
  diameter ``angle`` and radiance ``strength / (pi sin^2(angle/2))``;
- area: one-sided radiance ``P/(pi A)`` along the light's -Z, narrowed by a Spread below
  180 degrees into Cycles' soft box (:func:`spread_factor`);
- mesh: each triangle emits radiance ``L_i`` from both sides; samples pick a triangle by
  its power, area times mean radiance ``A_i Lbar_i``, and a uniform point on it:
  ``E = (L_i / Lbar_i) sum_j(A_j Lbar_j) |cos_l| / d^2`` per sample.

``d^2`` is clamped to at least ``MIN_DISTANCE_M^2`` so a light sitting on a
surface gives a large but finite value; directions stay unit length (zero only
where the light point coincides with the shading point).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .sampling import concentric_disk, cos_sin
from .scene import AreaShape, Light, LightType
from .vec import (
    components,
    cross_components,
    dot,
    dot_components,
    length,
    normalize,
    norms,
    orthonormal_basis,
)

MIN_DISTANCE_M = 1e-10
# a light whose axes meet within this cosine of right angles gets the spread window
SQUARE_FRAME_COS = 1e-5
# Sphere-light samples stay this fraction of the sine of the cone inside its rim (losing
# about twice that of the sampled light, none where the exact irradiance is known).
SPHERE_RIM = 1e-3
# Mesh lights with at most this many triangles (an emissive panel, a few cards) get their
# exact unshadowed irradiance, like rectangular area lights: the samples then only estimate
# the visible fraction. Each triangle costs some 40 array passes per point.
MAX_EXACT_TRIANGLES = 8


def _unit(offset: np.ndarray, dist: np.ndarray) -> np.ndarray:
    """``offset / dist`` for component-major offsets (3, ...), zero where ``dist`` is 0."""
    return offset / np.where(dist > 0.0, dist, 1.0)


@dataclass
class LightSamples:
    """``k`` samples for each of ``n`` points, sample-major: (k, n) arrays, and directions
    component-major (3, k, n), so every array operation runs over contiguous rows."""

    direction: np.ndarray  # (3, k, n) unit vectors from the point toward the light
    distance: np.ndarray  # (k, n) distance to the sampled light point; inf for the sun
    # Irradiance at normal incidence per sample (sum over k) per unit of ``color``, (k, n)
    weight: np.ndarray
    color: np.ndarray  # (3,) the light's RGB colour x power: E = weight * color, W/m^2
    # Exact unshadowed irradiance (per unit of colour) of a polygonal light where known, (n,);
    # (n, 3) per channel for a light of several colours (``tint`` set)
    exact_polygon: np.ndarray | None = None
    # (3, k, n) per-sample factor of ``color`` (mesh lights of several colours); None: 1
    tint: np.ndarray | None = None


def sample_count(light: Light, shadow_samples: int) -> int:
    """Shadow samples for ``light``: one for lights without size."""
    return max(1, int(shadow_samples)) if light.is_soft else 1


def intensity(light: Light) -> np.ndarray:
    """RGB colour x power (W, or W/m^2 for the sun)."""
    return np.asarray(light.color, np.float64) * float(light.power_w)


@dataclass(frozen=True)
class SurfacePlane:
    """The geometric planes of shading points: a point x is above the plane of point i
    when ``(x - p_i) . normal_i > tolerance_i``."""

    normal: np.ndarray  # (3, n) unit geometric normals on the viewer's side, component-major
    tolerance: np.ndarray  # (n,) metres: the points' error bound along their normal

    def above(self, offset: np.ndarray) -> np.ndarray:
        """Whether component-major offsets (3, ..., n) from the points rise above the plane."""
        return dot_components(offset, self.normal) > self.tolerance


@dataclass(frozen=True)
class Emitter:
    """A mesh light's triangles prepared for sampling by power (camera-relative)."""

    corners: np.ndarray  # (k, 3, 3)
    normal: np.ndarray  # (3, k) unit, component-major
    power: np.ndarray  # (k,) area (m^2) x mean radiance factor (area alone for one colour)
    cumulative: np.ndarray  # (k,) running sum of ``power``
    tint: np.ndarray | None  # (3, k) radiance over its mean per triangle; None: one colour
    radiance: np.ndarray | None  # (k, 3) per-triangle radiance factor where ``tint`` is set

    @classmethod
    def of(cls, triangles: np.ndarray, radiance: np.ndarray | None = None) -> Emitter:
        c = cross_components(
            components(triangles[:, 1] - triangles[:, 0]),
            components(triangles[:, 2] - triangles[:, 0]),
        )
        twice_area = norms(c)
        power, tint, several = 0.5 * twice_area, None, None
        if radiance is not None and not (radiance == radiance[:1]).all():
            mean = radiance.mean(axis=1)
            power, tint, several = power * mean, (radiance / mean[:, None]).T, radiance
        return cls(triangles, c / twice_area, power, np.cumsum(power), tint, several)

    def color(self, light: Light) -> np.ndarray:
        """What the samples' weights multiply: the light's colour x power, times the
        triangles' radiance factor when they share one (``tint`` carries it otherwise)."""
        radiance = light.triangle_radiance
        if radiance is None or self.tint is not None:
            return intensity(light)
        return intensity(light) * np.asarray(radiance[0], np.float64)


def sample_light(
    light: Light,
    p: np.ndarray,
    u: np.ndarray,
    v: np.ndarray,
    n: np.ndarray | None = None,
    emitter: Emitter | None = None,
    plane: SurfacePlane | None = None,
) -> LightSamples:
    """Samples of ``light`` seen from camera-relative points ``p`` (n, 3).

    ``u, v`` (k, n) are uniform sample values; ``n`` (n, 3) the receiving normals,
    used for the exact irradiance of rectangular area and mesh lights; ``emitter`` a
    mesh light's prepared triangles, ``plane`` the points' geometric planes (a mesh
    light's exact irradiance counts only triangles wholly above them).
    """
    if light.type == LightType.MESH:
        prepared = emitter or Emitter.of(light.triangles, light.triangle_radiance)
        return _mesh(light, prepared, p, u, v, n, plane)
    if light.type == LightType.SPHERE:
        return _sphere(light, p, u, v, n)
    if light.type == LightType.SUN:
        return _sun(light, p, u, v)
    if light.type == LightType.AREA:
        return _area(light, p, u, v, n)
    return _point(light, p, u, v)


def _sphere(
    light: Light, p: np.ndarray, u: np.ndarray, v: np.ndarray, n: np.ndarray | None
) -> LightSamples:
    """An emissive sphere of radiance L seen from outside it: directions uniform over the
    cone it subtends (half angle asin(r/d), less SPHERE_RIM), each worth
    ``L 2 pi (1 - cos) / k``, and aimed at the sphere's near surface. Points on or inside it get nothing. Where the whole sphere
    is above a receiver of normal ``n``, the exact unshadowed irradiance is
    ``pi L (r/d)^2 cos`` (cos of the angle to the centre)."""
    k = u.shape[0]
    to_centre = light.position - p  # (n, 3)
    d = length(to_centre)
    r = light.radius_m
    outside = d > r * (1.0 + 1e-9)
    safe_d = np.where(outside, d, 1.0)
    w = components(to_centre / safe_d[:, None])  # (3, n) unit, toward the centre
    sin_max = np.where(outside, r / safe_d, 0.0)
    # Samples keep SPHERE_RIM inside the silhouette: a ray grazing the sphere would enter it,
    # after float32 rounding, before the shadow ray's end (the sphere would shadow itself).
    sin_cone = sin_max * (1.0 - SPHERE_RIM)
    cos_max = np.sqrt(np.maximum(0.0, 1.0 - sin_cone * sin_cone))
    cos_t = 1.0 - u * (1.0 - cos_max)
    sin_t = np.sqrt(np.maximum(0.0, 1.0 - cos_t * cos_t))
    cos_phi, sin_phi = cos_sin(2.0 * np.pi * v)
    t, s = orthonormal_basis(w.T)
    direction = np.empty((3, *u.shape))
    for c in range(3):
        direction[c] = sin_t * (cos_phi * t[:, c] + sin_phi * s[:, c]) + cos_t * w[c]
    # distance to the sphere's near surface along each direction (the shadow ray's end)
    along = d * cos_t
    dist = along - np.sqrt(np.maximum(0.0, r * r - (d * d) * (1.0 - cos_t * cos_t)))
    weight = np.where(outside, 2.0 * np.pi * (1.0 - cos_max) / k, 0.0) * np.ones_like(u)
    exact = None
    if n is not None:
        cos_n = dot_components(w, components(n))
        above = outside & (cos_n >= sin_max)
        exact = np.where(above, np.pi * sin_max * sin_max * cos_n, np.nan)
        exact = np.where(outside, exact, 0.0)
    return LightSamples(direction, np.maximum(dist, 0.0), weight, intensity(light), exact)


def _point(light: Light, p: np.ndarray, u: np.ndarray, v: np.ndarray) -> LightSamples:
    k = u.shape[0]
    centre = light.position
    to_point = p - centre  # (n, 3)
    w = components(normalize(to_point))
    if light.radius_m > 0.0:
        t, s = orthonormal_basis(w.T)
        dx, dy = concentric_disk(u, v)
        offset = np.empty((3, *u.shape))  # point -> light sample
        for c in range(3):
            disk = light.radius_m * (dx * t[:, c] + dy * s[:, c])
            offset[c] = (centre[c] + disk) - p[:, c]
        dist = norms(offset)
        dist_c = np.maximum(dist, MIN_DISTANCE_M)
        direction = _unit(offset, dist)
        cos_l = np.clip(-dot_components(direction, w), 0.0, 1.0)
        scale = cos_l / (4.0 * np.pi * dist_c * dist_c * k)
    else:
        offset = -components(to_point)[:, None]
        dist = norms(offset)
        dist_c = np.maximum(dist, MIN_DISTANCE_M)
        direction = _unit(offset, dist)
        scale = 1.0 / (4.0 * np.pi * dist_c * dist_c)
    if light.type == LightType.SPOT:
        scale = scale * spot_factor(light, w.T)
    return LightSamples(direction, dist, scale, intensity(light))


def spot_factor(light: Light, w: np.ndarray) -> np.ndarray:
    """Cycles' spot cone attenuation for unit directions ``w`` from the light to the points."""
    cos_half = np.cos(0.5 * light.spot_size_rad)
    cos_a = dot(w, light.direction)
    blend_width = (1.0 - cos_half) * light.spot_blend
    if not blend_width > 0.0:
        return (cos_a > cos_half).astype(np.float64)
    x = np.clip((cos_a - cos_half) / blend_width, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def _sun(light: Light, p: np.ndarray, u: np.ndarray, v: np.ndarray) -> LightSamples:
    k, n = u.shape[0], p.shape[0]
    toward = -light.direction
    per_sample = 1.0 / k
    direction = np.empty((3, k, n))
    if light.angle_rad > 0.0:
        cos_max = np.cos(0.5 * light.angle_rad)
        cos_t = 1.0 - u * (1.0 - cos_max)
        sin_t = np.sqrt(np.maximum(0.0, 1.0 - cos_t * cos_t))
        phi = 2.0 * np.pi * v
        cos_phi, sin_phi = cos_sin(phi)
        along_t, along_s = sin_t * cos_phi, sin_t * sin_phi
        t, s = orthonormal_basis(toward[None])
        for c in range(3):
            direction[c] = along_t * t[0, c] + along_s * s[0, c] + cos_t * toward[c]
        # Cycles gives the disk radiance S / (pi sin^2(angle/2)); over uniform cone
        # samples (pdf 1 / (2 pi (1 - cos))) that is S * 2 / (1 + cos) per sample.
        per_sample = per_sample * 2.0 / (1.0 + cos_max)
    else:
        direction[:] = toward[:, None, None]
    weight = np.full((k, n), per_sample)
    return LightSamples(direction, np.full((k, n), np.inf), weight, intensity(light))


def _mesh(
    light: Light,
    emitter: Emitter,
    p: np.ndarray,
    u: np.ndarray,
    v: np.ndarray,
    n: np.ndarray | None,
    plane: SurfacePlane | None = None,
) -> LightSamples:
    """Samples on a mesh light: ``u`` picks a triangle by power and, rescaled within its
    share, with ``v`` a uniform point of it (barycentrics 1 - sqrt(u'), sqrt(u') (1 - v),
    sqrt(u') v). A light with few triangles also gives its exact unshadowed irradiance at
    points with normals ``n`` (Lambert's formula per triangle, per channel for several
    colours)."""
    k = u.shape[0]
    total = float(emitter.cumulative[-1])
    x = u * total
    last = len(emitter.power) - 1
    tri = np.minimum(np.searchsorted(emitter.cumulative, x, side="right"), last)
    below = np.where(tri > 0, emitter.cumulative[np.maximum(tri - 1, 0)], 0.0)
    within = np.clip((x - below) / emitter.power[tri], 0.0, 1.0)
    root = np.sqrt(within)
    weights = (1.0 - root, root * (1.0 - v), root * v)
    offset = np.empty((3, *u.shape))  # point -> light sample
    for c in range(3):
        corner = emitter.corners[:, :, c]
        offset[c] = (
            weights[0] * corner[tri, 0] + weights[1] * corner[tri, 1] + weights[2] * corner[tri, 2]
        ) - p[:, c]
    dist = norms(offset)
    dist_c = np.maximum(dist, MIN_DISTANCE_M)
    direction = _unit(offset, dist)
    cos_l = np.abs(dot_components(direction, emitter.normal[:, tri]))
    weight = total * cos_l / (dist_c * dist_c * k)
    if plane is not None:
        weight = weight * plane.above(direction * dist)
    tint = None if emitter.tint is None else emitter.tint[:, tri]
    exact = None
    if n is not None and len(emitter.power) <= MAX_EXACT_TRIANGLES:
        exact = np.zeros(p.shape[0] if emitter.radiance is None else (p.shape[0], 3))
        p_c = components(p)
        for t, corners in enumerate(emitter.corners):
            factor = polygon_irradiance(list(corners), p, n)
            if plane is not None:  # a triangle not wholly above the surface: only sampled
                rises = [plane.above(corner[:, None] - p_c) for corner in corners]
                factor = np.where(rises[0] & rises[1] & rises[2], factor, np.nan)
            exact += factor if emitter.radiance is None else factor[:, None] * emitter.radiance[t]
    return LightSamples(direction, dist, weight, emitter.color(light), exact, tint)


def area_axes(light: Light) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """World edge vectors (full size, object scale included), emission normal and area (m^2)."""
    m = np.asarray(light.matrix, np.float64)
    size_y = light.size_x_m if light.shape in (AreaShape.SQUARE, AreaShape.DISK) else light.size_y_m
    ax = m[:3, 0] * light.size_x_m
    ay = m[:3, 1] * size_y
    z = m[:3, 2]
    z_len = math.sqrt(z[0] * z[0] + z[1] * z[1] + z[2] * z[2])
    normal = -z / z_len if z_len > 0.0 else np.array([0.0, 0.0, -1.0])
    c = cross_components(ax, ay)
    area = math.sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2])
    if light.shape in (AreaShape.DISK, AreaShape.ELLIPSE):
        area *= np.pi / 4.0
    return ax, ay, normal, area


def _area(
    light: Light, p: np.ndarray, u: np.ndarray, v: np.ndarray, n: np.ndarray | None
) -> LightSamples:
    k = u.shape[0]
    ax, ay, normal, area = area_axes(light)
    radiance = 1.0 / (np.pi * max(area, 1e-300))  # per unit of colour x power
    spread = light.spread_rad < np.pi
    round_light = light.shape in (AreaShape.DISK, AreaShape.ELLIPSE)
    sampled_area = area
    outside = None  # samples of a round light's window that miss the light
    if spread and _square_frame(ax, ay, normal):
        (x0, x1), (y0, y1) = spread_window(light, ax, ay, normal, p)
        dx, dy = x0 + u * (x1 - x0), y0 + v * (y1 - y0)
        square = area * 4.0 / np.pi if round_light else area  # the light's bounding square
        sampled_area = square * (x1 - x0) * (y1 - y0)
        if round_light:  # uniform over the window, those off the ellipse give nothing
            outside = 4.0 * (dx * dx + dy * dy) > 1.0
    elif round_light:
        dx, dy = concentric_disk(u, v)
        dx, dy = 0.5 * dx, 0.5 * dy
    else:
        dx, dy = u - 0.5, v - 0.5
    to_centre = light.position - p  # (n, 3)
    offset = np.empty((3, *u.shape))  # point -> light sample
    for c in range(3):
        offset[c] = to_centre[:, c] + dx * ax[c] + dy * ay[c]
    dist = norms(offset)
    dist_c = np.maximum(dist, MIN_DISTANCE_M)
    direction = _unit(offset, dist)
    cos_l = np.maximum(0.0, -dot_components(direction, normal))
    scale = sampled_area * cos_l / (dist_c * dist_c * k)
    if spread:
        scale = scale * spread_factor(cos_l, light.spread_rad)
    if outside is not None:
        scale = np.where(outside, 0.0, scale)
    exact = None
    if n is not None and not spread and light.shape in (AreaShape.SQUARE, AreaShape.RECTANGLE):
        exact = rectangle_irradiance(light.position, ax, ay, normal, p, n) * radiance
    return LightSamples(direction, dist, scale * radiance, intensity(light), exact)


def _square_frame(ax: np.ndarray, ay: np.ndarray, normal: np.ndarray) -> bool:
    """Whether a light's edges and emission normal are at right angles to each other (to
    float32 rounding of Blender's matrices), as :func:`spread_window` needs."""
    ux, uy = (
        ax / max(float(np.linalg.norm(ax)), 1e-300),
        ay / max(float(np.linalg.norm(ay)), 1e-300),
    )
    cosines = (np.dot(ux, uy), np.dot(ux, normal), np.dot(uy, normal))
    return max(abs(float(c)) for c in cosines) <= SQUARE_FRAME_COS


def spread_window(
    light: Light, ax: np.ndarray, ay: np.ndarray, normal: np.ndarray, p: np.ndarray
) -> tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:
    """The part of an area light a spread lets reach each point, as Cycles clamps it for
    rectangles: the light's own (for a disk, bounding) [-1/2, 1/2]^2 (in units of its edges, which must be at right
    angles) cut to the square around
    the point's foot on the light plane of half side ``height tan(spread / 2)``, outside
    which the soft box sends the point nothing. Empty (zero width) behind the light.
    Returns ((x0, x1), (y0, y1)), each (n,)."""
    rel = p - light.position
    height = dot(rel, normal)
    reach = np.maximum(height, 0.0) * math.tan(min(0.5 * light.spread_rad, 0.5 * np.pi - 1e-9))
    windows = []
    for edge in (ax, ay):
        length2 = float(np.dot(edge, edge))
        foot = dot(rel, edge) / max(length2, 1e-300)
        half = reach / max(math.sqrt(length2), 1e-300)
        lo = np.clip(foot - half, -0.5, 0.5)
        hi = np.clip(foot + half, -0.5, 0.5)
        windows.append((lo, np.maximum(hi, lo)))
    return windows[0], windows[1]


def spread_factor(cos_l: np.ndarray, spread_rad: float) -> np.ndarray:
    """Cycles' soft-box grid for an area light's Spread s < 180 degrees (h = s/2): light
    leaving at angle a from the light's normal is scaled by ``max(0, (tan h - tan a) /
    (tan h - h))``, which keeps the light's power (the integral of cos x (1 - tan x / tan h)
    sin x over [0, h] against the open hemisphere's), 3 / h^3 for h <= 0.05; a zero spread
    sends everything along the normal."""
    half = 0.5 * spread_rad
    if half <= 0.0:
        return np.where(cos_l > 0.9999997, np.pi, 0.0)
    tan_half = np.tan(half)
    normalize = 1.0 / (tan_half - half) if half > 0.05 else 3.0 / half**3
    sin_l = np.sqrt(np.maximum(0.0, 1.0 - cos_l * cos_l))
    tan_l = sin_l / np.where(cos_l > 0.0, cos_l, 1.0)
    return np.where(cos_l > 0.0, np.maximum((tan_half - tan_l) * normalize, 0.0), 0.0)


def rectangle_irradiance(
    centre: np.ndarray,
    ax: np.ndarray,
    ay: np.ndarray,
    normal: np.ndarray,
    p: np.ndarray,
    n: np.ndarray,
) -> np.ndarray:
    """Exact unshadowed irradiance factor ``E / L`` of a one-sided rectangle emitting along
    ``normal``: :func:`polygon_irradiance` of its corners, zero where ``p`` is behind it."""
    corners = [
        centre + sx * 0.5 * ax + sy * 0.5 * ay for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))
    ]
    front = dot(p - centre, normal) > 0.0
    value = polygon_irradiance(corners, p, n)
    return np.where(front | np.isnan(value), value, 0.0)


def polygon_irradiance(corners: list[np.ndarray], p: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Exact unshadowed irradiance factor ``E / L`` of a planar polygon emitting from both
    sides (Lambert's formula), at points ``p`` (n, 3) with normals ``n`` (n, 3).

    ``E/L = 1/2 |sum_edges theta_j (n . unit(a_j x b_j))|`` over the edges seen from
    ``p``. Valid where the whole polygon lies above the receiver's tangent plane; NaN
    elsewhere (the caller then keeps the sampled estimate).
    """
    p_c, n_c = components(p), components(n)
    rel = [corner[:, None] - p_c for corner in corners]  # (3, n) each
    above = np.ones(p.shape[0], bool)
    for r in rel:
        above &= dot_components(r, n_c) > 0.0
    total = np.zeros(p.shape[0])
    for j in range(len(rel)):
        a, b = rel[j], rel[(j + 1) % len(rel)]
        c = cross_components(a, b)
        c_len = norms(c)
        theta = np.arctan2(c_len, dot_components(a, b))
        total += theta * dot_components(c, n_c) / np.where(c_len > 0.0, c_len, 1.0)
    return np.where(above, 0.5 * np.abs(total), np.nan)
