"""Fresnel's rise toward grazing views: the shape S(c) a material's reflection follows.

A layer that reflects F0 seen head on reflects more toward grazing views, up to all of the
light: F(c) = F0 + (1 - F0) S(c) at the cosine c between the view (or, for a microfacet,
the half vector) and the normal. For a dielectric S is exact Fresnel of the index ratio
eta, remapped to run from 0 facing the surface to 1 at grazing,

    S(c) = (F(c, eta) - F(1, eta)) / (1 - F(1, eta)),

as Cycles' Principled BSDF shapes its dielectric reflection (measured: the rise of a smooth
black plastic in Cycles 5.3 is exact Fresnel within 0.3 %). For a metal it is Schlick's
(1 - c)^5 (Cycles' F82 conductor with a white tint). Materials blend the two by the share of
their rise that is dielectric (``Materials.grazing_dielectric``). An index ratio of 1 has
no dielectric rise: a Principled BSDF with Specular IOR Level 0 reflects nothing at any
angle.
"""

from __future__ import annotations

import numpy as np

from .optics import fresnel_exact, refraction_cosine


def rise_shape(cosine: np.ndarray, eta: np.ndarray, dielectric: np.ndarray) -> np.ndarray:
    """S(c) in [0, 1] at cosines ``cosine`` for index ratios ``eta`` (>= 1) and dielectric
    shares ``dielectric`` (arrays broadcasting together): the share ``dielectric`` of exact
    Fresnel's remapped rise and the rest Schlick's (1 - c)^5."""
    c = np.clip(cosine, 0.0, 1.0)
    schlick = (1.0 - c) ** 5
    dielectric = np.asarray(dielectric, np.float64)
    if not dielectric.any():
        return schlick
    eta = np.maximum(np.asarray(eta, np.float64), 1.0)
    cos_t, tir = refraction_cosine(c, 1.0 / eta)
    fresnel = fresnel_exact(c, cos_t, 1.0, eta, tir)
    f0 = ((eta - 1.0) / (eta + 1.0)) ** 2
    exact = np.clip((fresnel - f0) / (1.0 - f0), 0.0, 1.0)
    return dielectric * exact + (1.0 - dielectric) * schlick


# Rows of S tabulated at evenly spaced cosines, linear between: within 1e-4 of the exact
# shape for index ratios 1.33 to 2.5 (1.4e-4), 3e-4 at 1.05, at a tenth of its cost per sample.
SHAPE_NODES = 257


def shape_rows(eta: np.ndarray, dielectric: np.ndarray) -> np.ndarray:
    """(m, SHAPE_NODES) :func:`rise_shape` of materials of index ratios ``eta`` (m,) and
    dielectric shares ``dielectric`` (m,) at SHAPE_NODES cosines evenly over [0, 1], looked
    up with :func:`engine.tracer.vec.of_rows`."""
    cosines = np.linspace(0.0, 1.0, SHAPE_NODES)[None, :]
    eta = np.asarray(eta, np.float64).reshape(-1, 1)
    return rise_shape(cosines, eta, np.asarray(dielectric, np.float64).reshape(-1, 1))
