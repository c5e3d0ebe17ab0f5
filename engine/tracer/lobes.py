"""The Blinn-Phong highlight lobe in terms of a GGX roughness, for arrays or scalars.

The tracer's highlight is ``Ks (n + 2)/(8 pi) (N.H)^n / (L.H)^2`` (see engine.tracer.shading). A
Principled roughness r picks the exponent whose lobe matches a GGX lobe of that roughness,
and Ks is the lobe's albedo over its own directional albedo, so the lobe reflects what it
should whatever n is. That albedo also changes with the view: Kelemen and Szirmay-Kalos'
1/(L.H)^2 has no shadowing, so a rough lobe reflects more toward grazing views (2.1x at
89 degrees for n = 1) and a sharp one, cut by the clamp of (L.H)^2, less. Shading divides
that out (:func:`view_albedo_ratio`), so a highlight's albedo is Ks rho(n) from every view.
"""

from __future__ import annotations

import functools

import numpy as np

MAX_SHININESS = 10000.0
MIN_SHININESS = 1.0
# (L.H)^2 below this (light and view more than 168 degrees apart) counts as this.
MIN_L_DOT_H2 = 0.01
# The table of view albedos: exponents 0..MAX_SHININESS evenly in log(1 + n), view cosines
# 0..1 evenly, and the most a highlight is raised for a view that reflects little of it.
TABLE_EXPONENTS, TABLE_COSINES = 40, 33
MAX_VIEW_RATIO = 4.0


def shininess_from_roughness(roughness):
    """Blinn-Phong exponent matching a GGX lobe of roughness r: n = 2/alpha^2 - 2,
    alpha = r^2, clamped to [1, 10000] (scalars or arrays)."""
    alpha2 = np.maximum(np.asarray(roughness, np.float64), 0.0) ** 4
    sharp = alpha2 <= 2.0 / (MAX_SHININESS + 2.0)
    n = np.clip(2.0 / np.where(sharp, 1.0, alpha2) - 2.0, MIN_SHININESS, MAX_SHININESS)
    return np.where(sharp, MAX_SHININESS, n)


def blinn_phong_albedo(n):
    """Directional albedo at normal view of the lobe (n+2)/(8 pi) (N.H)^n / (L.H)^2:
    with V = N, H lies at half L's angle, so the integral over H's polar angle t in
    [0, pi/4] of (n+2) cos^(n-1) t cos 2t sin t gives
    2 (1 - 2^-(n+2)/2) - (n+2)/n (1 - 2^(-n/2)), rising from 0.31 (n -> 0, the limit
    (n+2)/n (1 - 2^(-n/2)) -> ln 2) to 1 as n grows (scalars or arrays)."""
    n = np.asarray(n, np.float64)
    small = n < 1e-6  # a CUSTOM exponent of 0
    m = np.where(small, 1.0, n)
    tail = np.where(small, np.log(2.0), (m + 2.0) / m * -np.expm1(-m * np.log(2.0) / 2.0))
    return 2.0 * (1.0 - 2.0 ** (-(n + 2.0) / 2.0)) - tail


@functools.cache
def _view_albedo_table() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(log(1 + n) grid, view cosine grid, albedo (exponents, cosines)) of the lobe, by
    midpoint quadrature over half vectors H (polar angle up to where (N.H)^n is below
    e^-32, azimuth over half a turn by symmetry): light L = 2 (V.H) H - V, dL = 4 (V.H) dH."""
    log_n = np.linspace(0.0, np.log1p(MAX_SHININESS), TABLE_EXPONENTS)
    cosines = np.linspace(0.0, 1.0, TABLE_COSINES)
    sin_v = np.sqrt(1.0 - cosines**2)[:, None, None]
    cos_v = cosines[:, None, None]
    albedo = np.empty((TABLE_EXPONENTS, TABLE_COSINES))
    phi_steps, theta_steps = 64, 128
    phi = (np.arange(phi_steps) + 0.5) * np.pi / phi_steps
    for i, n in enumerate(np.expm1(log_n)):
        top = min(0.5 * np.pi, 8.0 / np.sqrt(n + 1.0))
        theta = ((np.arange(theta_steps) + 0.5) * top / theta_steps)[None, :, None]
        sin_h, cos_h = np.sin(theta), np.cos(theta)
        v_dot_h = sin_v * sin_h * np.cos(phi)[None, None, :] + cos_v * cos_h
        n_dot_l = 2.0 * v_dot_h * cos_h - cos_v
        lobe = (n + 2.0) / (8.0 * np.pi) * cos_h**n / np.maximum(v_dot_h**2, MIN_L_DOT_H2)
        integrand = np.where((v_dot_h > 0.0) & (n_dot_l > 0.0), lobe * n_dot_l * 4.0 * v_dot_h, 0.0)
        step = (top / theta_steps) * (np.pi / phi_steps)
        albedo[i] = 2.0 * (integrand * sin_h).sum(axis=(1, 2)) * step
    return log_n, cosines, albedo


def view_albedo_ratio(n, cos_view):
    """rho(n) seen along the normal over the albedo of the lobe of exponents ``n`` seen at
    ``cos_view`` (arrays of one shape), at most MAX_VIEW_RATIO: what Ks is scaled by so the
    highlight reflects the same share of light from every view (bilinear in log(1 + n) and
    the cosine)."""
    log_n, cosines, albedo = _view_albedo_table()
    x = np.clip(np.log1p(np.asarray(n, np.float64)), 0.0, log_n[-1]) / log_n[-1]
    y = np.clip(np.asarray(cos_view, np.float64), 0.0, 1.0)
    fx, fy = x * (log_n.size - 1), y * (cosines.size - 1)
    i, j = (
        np.minimum(fx.astype(np.int64), log_n.size - 2),
        np.minimum(fy.astype(np.int64), cosines.size - 2),
    )
    tx, ty = fx - i, fy - j
    at = (
        albedo[i, j] * (1 - tx) * (1 - ty)
        + albedo[i + 1, j] * tx * (1 - ty)
        + albedo[i, j + 1] * (1 - tx) * ty
        + albedo[i + 1, j + 1] * tx * ty
    )
    normal = albedo[i, -1] * (1 - tx) + albedo[i + 1, -1] * tx
    return np.minimum(normal / np.maximum(at, normal / MAX_VIEW_RATIO), MAX_VIEW_RATIO)
