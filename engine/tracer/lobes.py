"""The Blinn-Phong highlight lobe in terms of a GGX roughness, for arrays or scalars.

The tracer's highlight is ``Ks (n + 2)/(8 pi) (N.H)^n / (L.H)^2`` (see engine.tracer.shading). A
Principled roughness r picks the exponent whose lobe matches a GGX lobe of that roughness,
and Ks is the lobe's albedo over its own directional albedo, so the lobe reflects what it
should whatever n is.
"""

from __future__ import annotations

import numpy as np

MAX_SHININESS = 10000.0
MIN_SHININESS = 1.0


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
    small = n < 1e-6
    m = np.where(small, 1.0, n)
    tail = np.where(small, np.log(2.0), (m + 2.0) / m * -np.expm1(-m * np.log(2.0) / 2.0))
    return 2.0 * (1.0 - 2.0 ** (-(n + 2.0) / 2.0)) - tail
