"""Mirror reflection, Snell refraction and Fresnel reflectance.

Conventions: ``v`` is the unit vector from the surface toward the viewer
(``v = -d``), ``n`` the unit normal on the viewer's side (``n.v >= 0``), ``n_v``
the index of refraction on the viewer's side and ``n_t`` the other side's. The
functions work elementwise on arrays of any float dtype. Total internal
reflection is decided once, in :func:`refraction_cosine`, and every other
quantity reuses its ``cos_t`` so Fresnel and direction cannot disagree.
"""

from __future__ import annotations

import numpy as np

from .scene import FresnelMode
from .vec import dot, normalize, scale


def reflect(v: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Mirror direction ``r = -v + 2 (n.v) n`` (the slides' form), (n, 3)."""
    return scale(n, 2.0 * dot(n, v)) - v


def refraction_cosine(cos_i: np.ndarray, eta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(cos_t, tir)`` for incidence cosine ``cos_i`` and ``eta = n_v / n_t``.

    ``sin^2(theta_t) = (1 - cos_i^2) eta^2`` (Snell); total internal reflection
    where that reaches 1, and then ``cos_t = 0``.
    """
    cos_i = np.clip(cos_i, 0.0, 1.0)
    sin2_t = (1.0 - cos_i * cos_i) * eta * eta
    tir = sin2_t >= 1.0
    cos_t = np.sqrt(np.maximum(1.0 - sin2_t, 0.0))
    return np.where(tir, 0.0, cos_t).astype(cos_i.dtype, copy=False), tir


def refract(v: np.ndarray, n: np.ndarray, eta: np.ndarray, cos_t: np.ndarray) -> np.ndarray:
    """Snell direction ``t = (n (n.v) - v) eta - n cos_t``, unit, with ``eta = n_v / n_t``.

    This is the slides' ``t = (n(n.v) - v) nv/nt - n sqrt(1 - (1 - (n.v)^2) nv^2/nt^2)``
    with the square root taken once (``cos_t`` from :func:`refraction_cosine`).
    Rows with total internal reflection must not use the result.
    """
    t = scale(scale(n, dot(n, v)) - v, np.asarray(eta)) - scale(n, np.asarray(cos_t))
    return normalize(t, fallback=-n)


def fresnel_exact(
    cos_i: np.ndarray, cos_t: np.ndarray, n_v: np.ndarray, n_t: np.ndarray, tir: np.ndarray
) -> np.ndarray:
    """Unpolarised dielectric reflectance ``(r_s^2 + r_p^2) / 2``; 1 under TIR, 0 when n_v = n_t."""
    cos_i = np.clip(cos_i, 0.0, 1.0)
    s_num, s_den = n_v * cos_i - n_t * cos_t, n_v * cos_i + n_t * cos_t
    p_num, p_den = n_t * cos_i - n_v * cos_t, n_t * cos_i + n_v * cos_t
    ok = (s_den > 0.0) & (p_den > 0.0)
    r_s = s_num / np.where(ok, s_den, 1.0)
    r_p = p_num / np.where(ok, p_den, 1.0)
    f = np.where(ok, 0.5 * (r_s * r_s + r_p * r_p), 1.0)
    f = np.where(tir, 1.0, f)
    return np.where(n_v == n_t, 0.0, np.clip(f, 0.0, 1.0)).astype(np.result_type(cos_i), copy=False)


# Schlick's error term is fitted where his approximation errs most, 82 degrees from the
# normal on the less dense side (Hoffman, "Fresnel Equations Considered Harmful", 2019).
SCHLICK_FIT_COS = float(np.cos(np.radians(82.0)))


def fresnel_schlick(
    cos_i: np.ndarray, cos_t: np.ndarray, n_v: np.ndarray, n_t: np.ndarray, tir: np.ndarray
) -> np.ndarray:
    """Schlick's reflectance with Lazanyi's error term, ``cos`` in the less dense medium:

        F = F0 + (1 - F0)(1 - cos)^5 - a cos (1 - cos)^6,   F0 = ((n_v - n_t)/(n_v + n_t))^2

    ``a`` makes F exact at ``SCHLICK_FIT_COS`` for each pair of indices; plain
    Schlick errs by 0.06 for water and 0.2 for ior 1.1 there, the fitted form stays
    within 0.035 of exact Fresnel from ior 1.1 to 2.4. Going from the denser medium
    the incident cosine would be badly wrong (error 0.96 at 41.8 degrees for glass
    to air), so ``cos_t`` is used there; 1 under TIR, 0 when the indices match.
    """
    dtype = np.result_type(cos_i)
    f0 = ((n_v - n_t) / (n_v + n_t)) ** 2
    c = np.where(n_v > n_t, cos_t, np.clip(cos_i, 0.0, 1.0))
    n_lo, n_hi = np.minimum(n_v, n_t), np.maximum(n_v, n_t)
    c_fit = np.full(np.shape(c), SCHLICK_FIT_COS)
    c_fit_hi, _ = refraction_cosine(c_fit, n_lo / np.maximum(n_hi, 1e-30))
    exact_fit = fresnel_exact(c_fit, c_fit_hi, n_lo, n_hi, np.zeros(np.shape(c), bool))
    m = 1.0 - SCHLICK_FIT_COS
    a = (f0 + (1.0 - f0) * m**5 - exact_fit) / (SCHLICK_FIT_COS * m**6)
    f = f0 + (1.0 - f0) * (1.0 - c) ** 5 - a * c * (1.0 - c) ** 6
    f = np.where(tir, 1.0, np.clip(f, 0.0, 1.0))
    return np.where(n_v == n_t, 0.0, f).astype(dtype, copy=False)


def fresnel_by_mode(
    mode: np.ndarray,
    cos_i: np.ndarray,
    cos_t: np.ndarray,
    n_v: np.ndarray,
    n_t: np.ndarray,
    tir: np.ndarray,
) -> np.ndarray:
    """Reflectance (n,) by each row's ``FresnelMode``: exact, Schlick, or 0 for CONSTANT
    (a constant-alpha split reflects nothing). Each formula runs only on its own rows."""
    f = np.zeros(np.shape(cos_i))
    for fresnel_mode, fresnel_of in (
        (FresnelMode.EXACT, fresnel_exact),
        (FresnelMode.SCHLICK, fresnel_schlick),
    ):
        uses = np.flatnonzero(mode == fresnel_mode)
        if uses.size:
            f[uses] = fresnel_of(cos_i[uses], cos_t[uses], n_v[uses], n_t[uses], tir[uses])
    return f
