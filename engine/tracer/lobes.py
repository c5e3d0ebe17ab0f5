"""The Blinn-Phong highlight lobe in terms of a GGX roughness, for arrays or scalars.

The tracer's highlight is ``Ks`` times the microfacet lobe of the Blinn-Phong distribution
D = (n + 2)/(2 pi) (N.H)^n with Smith's shadowing of the Beckmann surface of the matching
roughness (alpha = sqrt(2/(n + 2)), Walter et al., "Microfacet Models for Refraction
through Rough Surfaces", 2007):

    f cos = D G1(L) G1(V) / (4 N.L N.V) * N.L,

see :func:`lobe` and engine.tracer.shading. A Principled roughness r picks the exponent
whose lobe matches a GGX lobe of that roughness, and Ks is the lobe's albedo over the
lobe's own directional albedo seen along the normal, so the lobe reflects what it should
whatever n is. Seen from elsewhere the lobe reflects a different share: less for sharp
lobes, which shadowing and masking darken toward grazing views, more for rough ones (below
n of about 15: a Blinn-Phong distribution with the Beckmann surface's shadowing is not
exactly normalised, its bare albedo reaches 1.25 at grazing views for n = 1). Shading
divides that out (:func:`view_albedo_ratio`), as Cycles' multiple-scattering GGX gives
shadowed light back, so a highlight's albedo is Ks rho(n) from every view. Seen at grazing
angles a sharp lobe's peak grows about as the square root of n (106x the head-on peak at
n = 1e4, 89.7 degrees): the light it reflects is right, concentrated, as a near-mirror's is.
"""

from __future__ import annotations

import functools

import numpy as np

from .vec import of_rows

MAX_SHININESS = 10000.0
MIN_SHININESS = 1.0
# The table of albedos: exponents 0..MAX_SHININESS evenly in log(1 + n), view cosines 0..1
# evenly, and the most a highlight is raised for a view that reflects little of it.
TABLE_EXPONENTS, TABLE_COSINES = 40, 33
MAX_VIEW_RATIO = 4.0
MAX_LOBE = 1e150  # the lobe's largest value, so absurd exponents (1e300) stay finite
QUADRATURE_STEPS = (32, 64)  # azimuth and polar steps of the table's quadrature


def shininess_from_roughness(roughness):
    """Blinn-Phong exponent matching a GGX lobe of roughness r: n = 2/alpha^2 - 2,
    alpha = r^2, clamped to [1, 10000] (scalars or arrays)."""
    alpha2 = np.maximum(np.asarray(roughness, np.float64), 0.0) ** 4
    sharp = alpha2 <= 2.0 / (MAX_SHININESS + 2.0)
    n = np.clip(2.0 / np.where(sharp, 1.0, alpha2) - 2.0, MIN_SHININESS, MAX_SHININESS)
    return np.where(sharp, MAX_SHININESS, n)


def lobe_width(shininess):
    """The angular width (radians) of a Blinn-Phong lobe of exponent n, sqrt(2 / (n + 2)):
    the GGX alpha whose lobe it matches (the inverse of :func:`shininess_from_roughness`)."""
    return np.sqrt(2.0 / (np.asarray(shininess, np.float64) + 2.0))


def shadowing_over_cosine(cosine, n):
    """G1(c) / c for directions at cosine c from the normal (0 where c <= 0): Smith's
    shadowing of the Beckmann surface matching exponent n, by Walter et al.'s rational fit:
    with a = c / (alpha sqrt(1 - c^2)), G1 = (3.535 a + 2.181 a^2) / (1 + 2.276 a + 2.577 a^2)
    below a = 1.6, else 1. Finite at grazing directions: G1 / c tends to 3.535 / alpha."""
    cosine = np.asarray(cosine, np.float64)
    alpha = np.sqrt(2.0 / (np.asarray(n, np.float64) + 2.0))
    c = np.clip(cosine, 1e-6, 1.0)
    with np.errstate(divide="ignore", invalid="ignore"):  # c = 1: a = inf, G1 = 1
        a = c / (alpha * np.sqrt(np.maximum(1.0 - c * c, 0.0)))
        rational = (3.535 * a + 2.181 * a * a) / (1.0 + 2.276 * a + 2.577 * a * a)
    g = np.where(a < 1.6, np.nan_to_num(rational), 1.0)
    return np.where(cosine > 0.0, g / c, 0.0)


def lobe(n, n_dot_h, n_dot_l, n_dot_v=None, view_shadowing=None):
    """The highlight per unit of Ks and of irradiance E N.L: (n + 2)/(8 pi) (N.H)^n
    G1(L)/N.L G1(V)/N.V (arrays broadcasting together); ``view_shadowing`` is G1(V)/N.V
    when the caller has it already (it depends on the point only, not on the light)."""
    n = np.asarray(n, np.float64)
    if view_shadowing is None:
        view_shadowing = shadowing_over_cosine(n_dot_v, n)
    with np.errstate(over="ignore"):  # an absurd exponent's peak: inf, then MAX_LOBE
        value = (
            (n + 2.0)
            / (8.0 * np.pi)
            * np.power(np.clip(n_dot_h, 0.0, 1.0), n)
            * shadowing_over_cosine(n_dot_l, n)
            * view_shadowing
        )
    return np.minimum(value, MAX_LOBE)


@functools.cache
def _albedo_table() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(log(1 + n) grid, view cosine grid, albedo (exponents, cosines) of :func:`lobe`, the
    same weighted by Schlick's (1 - V.H)^5), by midpoint quadrature over half vectors H
    (polar angle up to where (N.H)^n is below e^-32, azimuth over half a turn by symmetry):
    light L = 2 (V.H) H - V, dL = 4 (V.H) dH."""
    log_n = np.linspace(0.0, np.log1p(MAX_SHININESS), TABLE_EXPONENTS)
    cosines = np.linspace(0.0, 1.0, TABLE_COSINES)
    sin_v = np.sqrt(1.0 - cosines**2)[:, None, None]
    cos_v = np.maximum(cosines, 1e-4)[:, None, None]  # the grazing column: just above
    albedo = np.empty((TABLE_EXPONENTS, TABLE_COSINES))
    schlick = np.empty((TABLE_EXPONENTS, TABLE_COSINES))
    phi_steps, theta_steps = QUADRATURE_STEPS
    phi = (np.arange(phi_steps) + 0.5) * np.pi / phi_steps
    for i, n in enumerate(np.expm1(log_n)):
        top = min(0.5 * np.pi, 8.0 / np.sqrt(n + 1.0))
        theta = ((np.arange(theta_steps) + 0.5) * top / theta_steps)[None, :, None]
        sin_h, cos_h = np.sin(theta), np.cos(theta)
        v_dot_h = sin_v * sin_h * np.cos(phi)[None, None, :] + cos_v * cos_h
        n_dot_l = 2.0 * v_dot_h * cos_h - cos_v
        value = lobe(n, cos_h, n_dot_l, cos_v) * n_dot_l * 4.0 * v_dot_h
        integrand = np.where((v_dot_h > 0.0) & (n_dot_l > 0.0), value, 0.0) * sin_h
        step = (top / theta_steps) * (np.pi / phi_steps)
        albedo[i] = 2.0 * integrand.sum(axis=(1, 2)) * step
        rise = (1.0 - np.clip(v_dot_h, 0.0, 1.0)) ** 5
        schlick[i] = 2.0 * (integrand * rise).sum(axis=(1, 2)) * step
    return log_n, cosines, albedo, schlick


def _bilinear(n, cos_view) -> tuple[np.ndarray, np.ndarray]:
    """The table's albedo at (n, cos_view) and along the normal at n, bilinear in
    log(1 + n) and the cosine (arrays of one shape)."""
    log_n, cosines, albedo, _ = _albedo_table()
    x = np.clip(np.log1p(np.asarray(n, np.float64)), 0.0, log_n[-1]) / log_n[-1]
    y = np.clip(np.asarray(cos_view, np.float64), 0.0, 1.0)
    fx, fy = x * (log_n.size - 1), y * (cosines.size - 1)
    i = np.minimum(fx.astype(np.int64), log_n.size - 2)
    j = np.minimum(fy.astype(np.int64), cosines.size - 2)
    tx, ty = fx - i, fy - j
    at = (
        albedo[i, j] * (1 - tx) * (1 - ty)
        + albedo[i + 1, j] * tx * (1 - ty)
        + albedo[i, j + 1] * (1 - tx) * ty
        + albedo[i + 1, j + 1] * tx * ty
    )
    return at, albedo[i, -1] * (1 - tx) + albedo[i + 1, -1] * tx


def blinn_phong_albedo(n):
    """Directional albedo of :func:`lobe` seen along the normal, per unit Ks (from the
    quadrature table): 0.53 at n = 1, 0.97 at 10, 1.00 from 100 on (scalars or arrays)."""
    return _bilinear(n, np.ones_like(np.asarray(n, np.float64)))[1]


def view_ratio_rows(n) -> np.ndarray:
    """(len(n), TABLE_COSINES) the lobe's albedo for exponents ``n`` (m,) at the table's view
    cosines, for :func:`view_ratio_of_rows` (the last column is the albedo along the normal)."""
    n = np.asarray(n, np.float64).reshape(-1, 1)
    shape = (n.shape[0], TABLE_COSINES)
    cosines = np.broadcast_to(np.linspace(0.0, 1.0, TABLE_COSINES)[None, :], shape)
    return _bilinear(np.broadcast_to(n, shape), cosines)[0]


def grazing_damping_rows(n) -> np.ndarray:
    """(len(n), TABLE_COSINES) how much of Fresnel's rise toward grazing views the lobes of
    exponents ``n`` (m,) keep, at the table's view cosines c: Schlick's (1 - V.H)^5 averaged
    over the lobe, over (1 - c)^5, at most 1. Sharp lobes keep all of it; a rough lobe's
    half vectors face the viewer more than its normal does, so it keeps less (0.35 at n = 13
    and 80 degrees). The sharpest lobes, n >= MAX_SHININESS (a mirror's), keep exactly all
    of it. Interpolate with :func:`engine.tracer.vec.of_rows`."""
    log_n, cosines, albedo, schlick = _albedo_table()
    x = np.clip(np.log1p(np.asarray(n, np.float64)), 0.0, log_n[-1]) / log_n[-1]
    fx = x * (log_n.size - 1)
    i = np.minimum(fx.astype(np.int64), log_n.size - 2)
    tx = (fx - i)[:, None]
    mean = schlick / np.maximum(albedo, 1e-30)
    lobe_mean = mean[i] * (1.0 - tx) + mean[i + 1] * tx
    facing = (1.0 - cosines) ** 5
    kept = np.where(facing > 0.0, np.minimum(lobe_mean / np.maximum(facing, 1e-30), 1.0), 1.0)
    sharpest = np.asarray(n, np.float64).reshape(-1) >= MAX_SHININESS
    return np.where(sharpest[:, None], 1.0, kept)


def view_ratio_of_rows(rows: np.ndarray, which: np.ndarray, cos_view: np.ndarray) -> np.ndarray:
    """:func:`view_albedo_ratio` at ``cos_view`` (k,) for the exponents of ``rows[which]``
    (``rows`` from :func:`view_ratio_rows`): the same values, the albedo being linear in the
    cosine between the table's at a given exponent."""
    normal = rows[np.asarray(which, np.int64), TABLE_COSINES - 1]
    return _ratio(of_rows(rows, which, cos_view), normal)


def view_albedo_ratio(n, cos_view):
    """rho(n) seen along the normal over the albedo of the lobe of exponents ``n`` seen at
    ``cos_view`` (arrays of one shape), at most MAX_VIEW_RATIO: what Ks is scaled by so the
    highlight reflects the same share of light from every view."""
    return _ratio(*_bilinear(n, cos_view))


def _ratio(albedo: np.ndarray, normal: np.ndarray) -> np.ndarray:
    return np.minimum(normal / np.maximum(albedo, normal / MAX_VIEW_RATIO), MAX_VIEW_RATIO)
