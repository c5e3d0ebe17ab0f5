"""Local illumination: ambient + Lambert + normalised Blinn-Phong, with shadow rays.

For a hit with shading normal N, view vector V and a light sample of
irradiance E (at normal incidence) from direction L, visibility S in {0, 1}:

    L_o = alpha * (Ka * Ia + Le)
        + sum_lights sum_samples [alpha * Kd/pi + Ks * (e + 8)/(8 pi) * max(0, N.H)^e]
                                 * E * max(0, N.L) * S,        H = unit(L + V)

``(e + 8)/(8 pi)`` is the Blinn-Phong normalisation that keeps the energy of the
highlight constant as the exponent e changes (Akenine-Moller et al., Real-Time
Rendering, "normalized Blinn-Phong"): raising e makes it narrower and brighter,
not darker. ``N.H`` is clamped to [0, 1] before the power so even e = 1e9 stays
finite. The highlight is a surface coat, not scaled by ``alpha``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .lights import sample_count, sample_light
from .sampling import stratified_2d
from .scene import Light, Materials
from .shadows import ShadowTester
from .spawn import SHADOW_EPSILON, offset_origin
from .stats import Stats
from .vec import dot, normalize, rows

# Sample dimensions: 0-1 pixel filter; lights use pairs from here on.
LIGHT_DIMENSION_BASE = 8
SHADOW_BATCH = 1 << 18  # shadow rays per Embree call, bounds memory per tile


@dataclass
class ShadingPoints:
    """Hits to shade, camera-relative, float64."""

    p: np.ndarray  # (n, 3) hit points
    shadow_base: np.ndarray  # (n, 3) where shadow rays start (terminator-lifted p)
    p_error: np.ndarray  # (n, 3) error bound used for ray offsets
    ng: np.ndarray  # (n, 3) unit geometric normal on the viewer's side
    ns: np.ndarray  # (n, 3) unit shading normal on the viewer's side
    view: np.ndarray  # (n, 3) unit vector toward the viewer
    material: np.ndarray  # (n,) material rows
    sphere: np.ndarray  # (n,) analytic sphere the point lies on, -1 for triangles
    pixel: np.ndarray  # (n,) global pixel index (sample keys)
    sample: np.ndarray  # (n,) sample index within the pixel
    depth: int  # bounce depth of the rays that made these hits


def shade(
    points: ShadingPoints,
    materials: Materials,
    lights: list[Light],
    ambient: np.ndarray,
    shadows: ShadowTester | None,
    shadow_samples: int,
    seed: int,
    stats: Stats,
) -> np.ndarray:
    """Outgoing radiance (n, 3) toward the viewer from local illumination.

    ``shadows`` answers shadow queries (``None``: nothing can cast a shadow, so
    no shadow rays); ``stats`` counts the shadow rays cast.
    """
    m = points.material
    alpha = materials.alpha[m][:, None]
    kd = rows(materials.kd, m) * alpha / np.pi
    ks = rows(materials.ks, m)
    has_highlight = ks.max(axis=1) > 0.0
    spec_rows = np.flatnonzero(has_highlight)
    # Only hits that reflect light directly sample lights and cast shadow rays.
    responds = has_highlight | (kd.max(axis=1) > 0.0)
    e = materials.shininess[m]
    norm = (e + 8.0) / (8.0 * np.pi)
    out = alpha * (rows(materials.ka, m) * ambient + rows(materials.emission, m))
    n_lights = len(lights)
    for index, light in enumerate(lights):
        k = sample_count(light, shadow_samples)
        dim = LIGHT_DIMENSION_BASE + 2 * (points.depth * n_lights + index)
        if light.is_soft:
            key = points.sample.astype(np.uint64) * np.uint64(4096) + np.uint64(points.depth)
            u, v = stratified_2d(points.pixel, key, k, dim, seed)
        else:  # a light without size has one exact sample: no random numbers needed
            u = v = np.full((len(m), 1), 0.5)
        ls = sample_light(light, points.p, u, v, points.ns)
        cos = np.maximum(0.0, dot(ls.direction, points.ns[:, None]))  # (n, k)
        # Irradiance per unit of the light's colour, receiver cosine applied, (n, k).
        irr = ls.weight * cos
        lit = (irr > 0.0) & responds[:, None]
        if light.casts_shadows and shadows is not None:
            visible_irr = irr * _visibility(points, ls.direction, ls.distance, lit, shadows, stats)
        else:
            visible_irr = np.where(lit, irr, 0.0)
        diffuse_e = visible_irr.sum(axis=1)
        if ls.exact_polygon is not None:
            exact = np.isfinite(ls.exact_polygon)
            total = irr.sum(axis=1)
            ratio = diffuse_e / np.where(total > 0.0, total, 1.0)
            diffuse_e = np.where(exact, np.where(exact, ls.exact_polygon, 0.0) * ratio, diffuse_e)
        out += kd * (diffuse_e[:, None] * ls.color)
        if spec_rows.size:
            h = normalize(rows(ls.direction, spec_rows) + rows(points.view, spec_rows)[:, None])
            nh = np.clip(dot(h, points.ns[spec_rows, None]), 0.0, 1.0)
            lobe = np.power(nh, e[spec_rows, None]) * norm[spec_rows, None]  # (n_spec, k)
            highlight = (visible_irr[spec_rows] * lobe).sum(axis=1)[:, None] * ls.color
            out[spec_rows] += ks[spec_rows] * highlight
    return out


def _visibility(
    points: ShadingPoints,
    direction: np.ndarray,
    distance: np.ndarray,
    lit: np.ndarray,
    shadows: ShadowTester,
    stats: Stats,
) -> np.ndarray:
    """(n, k) fraction of each light sample reaching the point; only ``lit`` samples cast rays."""
    n, k = lit.shape
    visible = np.zeros((n, k))
    flat = np.flatnonzero(lit)  # 1-D indices into the (n, k) samples: cheaper than 2-D
    if flat.size == 0:
        return visible
    hit_index = flat // k
    d = rows(direction.reshape(-1, 3), flat)
    # Offset origins depend on the ray only through the side it leaves: compute them per hit.
    ng, base, error = points.ng, points.shadow_base, points.p_error
    leaves_above = dot(d, rows(ng, hit_index)) >= 0.0
    origin = rows(offset_origin(base, ng, ng, error), hit_index)
    if not leaves_above.all():
        below = rows(offset_origin(base, ng, -ng, error), hit_index)
        origin = np.where(leaves_above[:, None], origin, below)
    # End just short of the light: distance from the offset origin, shortened.
    target_dist = distance.reshape(-1)[flat]
    finite = np.isfinite(target_dist)
    if finite.any():
        to_target = (
            rows(points.p, hit_index) - origin + d * np.where(finite, target_dist, 0.0)[:, None]
        )
        reach = np.sqrt(dot(to_target, to_target))
        d = np.where(finite[:, None], normalize(to_target, fallback=d), d)
        tfar = np.where(finite, reach * (1.0 - SHADOW_EPSILON), np.inf)
    else:  # a sun: the light is at infinity, the direction needs no correction
        tfar = target_dist
    sphere = points.sphere[hit_index]
    result = np.zeros(hit_index.size)
    for start in range(0, hit_index.size, SHADOW_BATCH):
        part = slice(start, start + SHADOW_BATCH)
        result[part] = shadows.transmittance(origin[part], d[part], tfar[part], sphere[part], stats)
    visible.reshape(-1)[flat] = result
    return visible
