"""The Sky Texture's Preetham model (Preetham, Shirley and Smits, "A Practical Analytic
Model for Daylight", 1999), as Cycles evaluates it.

The sky's luminance Y and chromaticity x, y along a direction at zenith angle theta and
angle gamma from the sun are their zenith values times Perez's distribution
F(theta, gamma) / F(0, theta_sun), F = (1 + A e^(B / cos theta)) (1 + C e^(D gamma) +
E cos^2 gamma), with A..E linear in the turbidity T (the paper's Appendix A.2). Cycles
scales the zenith luminance (kcd/m^2) by 0.06, clamps theta to just above the horizon (the
ground shows the horizon's colour), and turns xyY into scene-linear RGB. Preetham draws
no sun disc. Tabulated on engine.tracer.sky's grid (sun toward +X), so lookups, the
ambient light and the world's glossy table read it as they read the physical skies.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from .blackbody import XYZ_TO_REC709
from .sky import Atmosphere, SkyTable, table_directions

# Perez coefficients A..E per quantity: (slope in T, offset), Preetham's Appendix A.2
PEREZ_Y = (
    (0.1787, -1.4630),
    (-0.3554, 0.4275),
    (-0.0227, 5.3251),
    (0.1206, -2.5771),
    (-0.0670, 0.3703),
)
PEREZ_X = (
    (-0.0193, -0.2592),
    (-0.0665, 0.0008),
    (-0.0004, 0.2125),
    (-0.0641, -0.8989),
    (-0.0033, 0.0452),
)
PEREZ_Y_CHROMA = (
    (-0.0167, -0.2608),
    (-0.0950, 0.0092),
    (-0.0079, 0.2102),
    (-0.0441, -1.6537),
    (-0.0109, 0.0529),
)
# zenith chromaticity: rows T^2, T, 1; columns theta_sun^3, ^2, ^1, ^0
ZENITH_X = (
    (0.00166, -0.00375, 0.00209, 0.0),
    (-0.02903, 0.06377, -0.03202, 0.00394),
    (0.11693, -0.21196, 0.06052, 0.25886),
)
ZENITH_Y = (
    (0.00275, -0.00610, 0.00317, 0.0),
    (-0.04214, 0.08970, -0.04153, 0.00516),
    (0.15346, -0.26756, 0.06670, 0.26688),
)
LUMINANCE_SCALE = 0.06  # Cycles' scale of the zenith luminance
HORIZON_MARGIN = 0.001  # radians: zenith angles are clamped to pi/2 less this


def _perez(coefficients, turbidity: float, theta: np.ndarray, gamma: np.ndarray) -> np.ndarray:
    a, b, c, d, e = (slope * turbidity + offset for slope, offset in coefficients)
    return (1.0 + a * np.exp(b / np.cos(theta))) * (
        1.0 + c * np.exp(d * gamma) + e * np.cos(gamma) ** 2
    )


def _zenith_chroma(rows, turbidity: float, theta_sun: float) -> float:
    powers = np.array([theta_sun**3, theta_sun**2, theta_sun, 1.0])
    return float(np.array([turbidity**2, turbidity, 1.0]) @ (np.array(rows) @ powers))


def preetham_xyz(directions: np.ndarray, sun: np.ndarray, turbidity: float) -> np.ndarray:
    """(n, 3) CIE XYZ of the sky along unit ``directions`` (n, 3) for the unit direction
    toward the sun ``sun`` (3,) and ``turbidity``, +Z up."""
    theta_sun = math.acos(max(-1.0, min(1.0, float(sun[2]))))
    t = float(turbidity)
    chi = (4.0 / 9.0 - t / 120.0) * (math.pi - 2.0 * theta_sun)
    zenith_y = ((4.0453 * t - 4.9710) * math.tan(chi) - 0.2155 * t + 2.4192) * LUMINANCE_SCALE
    zenith_x = _zenith_chroma(ZENITH_X, t, theta_sun)
    zenith_chroma_y = _zenith_chroma(ZENITH_Y, t, theta_sun)
    theta = np.minimum(
        np.arccos(np.clip(directions[:, 2], -1.0, 1.0)), 0.5 * math.pi - HORIZON_MARGIN
    )
    gamma = np.arccos(np.clip(directions @ sun, -1.0, 1.0))
    at_zenith = np.zeros(1), np.full(1, theta_sun)

    def scaled(coefficients, zenith):
        return (
            zenith / _perez(coefficients, t, *at_zenith)[0] * _perez(coefficients, t, theta, gamma)
        )

    luminance = scaled(PEREZ_Y, zenith_y)
    x, y = scaled(PEREZ_X, zenith_x), scaled(PEREZ_Y_CHROMA, zenith_chroma_y)
    safe_y = np.where(y > 0.0, y, 1.0)
    big_x = np.where(y > 0.0, x / safe_y * luminance, 0.0)
    big_z = np.where(y > 0.0, (1.0 - x - y) / safe_y * luminance, 0.0)
    return np.stack([big_x, luminance, big_z], axis=1)


@functools.lru_cache(maxsize=8)
def preetham_table(elevation: float, azimuth: float, turbidity: float) -> SkyTable:
    """The sky table (engine.tracer.sky.SkyTable, Multiple Scattering's layout) of a
    Preetham sky whose sun is at ``elevation`` and ``azimuth`` (radians, atan2(y, x))."""
    directions, rows = table_directions(False)
    sun = np.array([math.cos(elevation), 0.0, math.sin(elevation)])
    rgb = np.maximum(preetham_xyz(directions, sun, turbidity) @ XYZ_TO_REC709.T, 0.0)
    return SkyTable(
        rgb.reshape(rows, -1, 3), False, elevation, azimuth, Atmosphere(0.0, 1.0, 1.0, 1.0)
    )
