"""The colour of a black body at a temperature, as Blender's Blackbody node gives it: linear
Rec.709 (scene linear), normalised to a luminance of 1, then negative channels clamped (so
the coolest colours' luminance is above 1, as in Cycles), for temperatures clamped to
[800, 12000] K as Cycles clamps them.

Planck's spectral radiance is integrated against the CIE 1931 2-degree colour matching
functions in Wyman, Sloan and Shirley's multi-lobe Gaussian fit (JCGT 2013), 360-830 nm,
then turned from XYZ into Rec.709 with the D65 white. Against Cycles' own fit (measured in
tests/blender/test_blackbody_parity.py): within 1 % from 3000 K up, within 2 % (and 0.002)
at 2000 K. Below, Cycles' fit is redder: red 6 % higher at 1000 K, 10 % at 800 K, and the
faint green a third of Whitted's at 1000 K (Wyman's fit of the red tail).
Temperatures are read from a table over log T, built once.
"""

from __future__ import annotations

import functools

import numpy as np

from .color_nodes import LUMINANCE

COOLEST_K, HOTTEST_K = 800.0, 12000.0  # Cycles' range; outside, the nearest end's colour
TABLE_SIZE = 1024  # entries over log T: adjacent entries differ by under 0.3 % of T
SECOND_RADIATION_M_K = 1.4387769e-2  # h c / k, metre kelvin
XYZ_TO_REC709 = np.array(
    [
        [3.2404542, -1.5371385, -0.4985314],
        [-0.9692660, 1.8760108, 0.0415560],
        [0.0556434, -0.2040259, 1.0572252],
    ]
)


def _lobe(wavelength: np.ndarray, mean: float, below: float, above: float) -> np.ndarray:
    spread = np.where(wavelength < mean, below, above)
    return np.exp(-0.5 * ((wavelength - mean) / spread) ** 2)


def matching_functions(wavelength_nm: np.ndarray) -> np.ndarray:
    """(n, 3) CIE 1931 x, y, z at ``wavelength_nm`` (n,), Wyman et al.'s multi-lobe fit."""
    w = wavelength_nm
    x = 1.056 * _lobe(w, 599.8, 37.9, 31.0) + 0.362 * _lobe(w, 442.0, 16.0, 26.7)
    x -= 0.065 * _lobe(w, 501.1, 20.4, 26.2)
    y = 0.821 * _lobe(w, 568.8, 46.9, 40.5) + 0.286 * _lobe(w, 530.9, 16.3, 31.1)
    z = 1.217 * _lobe(w, 437.0, 11.8, 36.0) + 0.681 * _lobe(w, 459.0, 26.0, 13.8)
    return np.stack([x, y, z], axis=-1)


def _computed(kelvin: np.ndarray) -> np.ndarray:
    """(n, 3) the normalised colour at ``kelvin`` (n,), by the integral (1 nm steps)."""
    wavelength = np.arange(360.0, 831.0, 1.0)
    metres = wavelength * 1e-9
    with np.errstate(over="ignore"):
        planck = 1.0 / (metres**5 * np.expm1(SECOND_RADIATION_M_K / (metres * kelvin[:, None])))
    rgb = (planck @ matching_functions(wavelength)) @ XYZ_TO_REC709.T
    return np.maximum(rgb / (rgb @ LUMINANCE)[:, None], 0.0)  # as Cycles: clamped after


@functools.cache
def _table() -> tuple[np.ndarray, np.ndarray]:
    log_k = np.linspace(np.log(COOLEST_K), np.log(HOTTEST_K), TABLE_SIZE)
    return log_k, _computed(np.exp(log_k))


def blackbody(kelvin) -> np.ndarray:
    """Colours (n, 3) (or (3,) for a float) of black bodies at ``kelvin`` (n,), clamped to
    Cycles' range; NaN temperatures give the coolest colour."""
    k = np.asarray(kelvin, np.float64)
    log_k, colors = _table()
    at = np.log(np.clip(np.nan_to_num(k, nan=COOLEST_K), COOLEST_K, HOTTEST_K))
    return np.stack([np.interp(at, log_k, colors[:, c]) for c in range(3)], axis=-1)
