"""Colour nodes applied at hits to a texture's colour, as Cycles' SVM nodes compute them.

Each function maps linear RGB (n, 3) float64 to linear RGB (n, 3). The formulas follow
Cycles (``svm_mix``, ``svm_invert``, ``svm_gamma``, ``svm_brightness_contrast``,
``svm_hsv``, ``rgb_ramp_lookup``); the tests check them against Cycles renders.
"""

from __future__ import annotations

import enum

import numpy as np

LUMINANCE = np.array([0.2126, 0.7152, 0.0722])  # colour -> value, as Blender converts


class ColorNode(enum.IntEnum):
    MIX = 0  # params: factor, clamp (0/1); with a blend mode and the other input's colour
    INVERT = 1  # params: factor
    GAMMA = 2  # params: gamma
    BRIGHT_CONTRAST = 3  # params: brightness, contrast
    HUE_SATURATION = 4  # params: hue, saturation, value, factor
    RAMP = 5  # params: interpolate (0/1); a (size, 3) table over [0, 1] of the value


BLENDS = (
    "MIX",
    "ADD",
    "MULTIPLY",
    "SUBTRACT",
    "SCREEN",
    "DIVIDE",
    "DIFFERENCE",
    "DARKEN",
    "LIGHTEN",
    "OVERLAY",
)


def mix(a: np.ndarray, b: np.ndarray, t: float, blend: str) -> np.ndarray:
    """Cycles' Mix (colour) node: ``a`` blended with ``b`` by factor ``t``, per channel."""
    s = 1.0 - t
    if blend == "MIX":
        return s * a + t * b
    if blend == "ADD":
        return a + t * b
    if blend == "MULTIPLY":
        return a * (s + t * b)
    if blend == "SUBTRACT":
        return a - t * b
    if blend == "SCREEN":
        return 1.0 - (s + t * (1.0 - b)) * (1.0 - a)
    if blend == "DIVIDE":
        safe = np.where(b != 0.0, b, 1.0)
        return np.where(b != 0.0, s * a + t * a / safe, a)
    if blend == "DIFFERENCE":
        return s * a + t * np.abs(a - b)
    if blend == "DARKEN":
        return s * a + t * np.minimum(a, b)
    if blend == "LIGHTEN":
        return s * a + t * np.maximum(a, b)
    if blend == "OVERLAY":
        low = a * (s + 2.0 * t * b)
        high = 1.0 - (s + 2.0 * t * (1.0 - b)) * (1.0 - a)
        return np.where(a < 0.5, low, high)
    raise ValueError(f"unknown blend {blend}")


def invert(c: np.ndarray, factor: float) -> np.ndarray:
    return (1.0 - factor) * c + factor * (1.0 - c)


def gamma(c: np.ndarray, exponent: float) -> np.ndarray:
    """``c ** gamma`` where c > 0 (Cycles leaves other values as they are)."""
    positive = c > 0.0
    return np.where(positive, np.power(np.where(positive, c, 1.0), exponent), c)


def bright_contrast(c: np.ndarray, brightness: float, contrast: float) -> np.ndarray:
    """``max(0, (1 + contrast) c + brightness - contrast / 2)``."""
    return np.maximum((1.0 + contrast) * c + (brightness - 0.5 * contrast), 0.0)


def hue_saturation(
    c: np.ndarray, hue: float, saturation: float, value: float, factor: float
) -> np.ndarray:
    """Hue turned by ``hue - 0.5``, saturation (clamped to [0, 1]) and value scaled, the
    result mixed with ``c`` by ``factor`` and kept non-negative."""
    h, s, v = _rgb_to_hsv(c)
    h = np.mod(h + hue + 0.5, 1.0)
    s = np.clip(s * saturation, 0.0, 1.0)
    out = _hsv_to_rgb(h, s, v * value)
    return np.maximum(factor * out + (1.0 - factor) * c, 0.0)


def ramp(c: np.ndarray, table: np.ndarray, interpolate: bool) -> np.ndarray:
    """A Color Ramp read at the luminance of ``c`` (clamped to [0, 1]) from its ``table``
    of evenly spaced entries, linearly between them unless the ramp is Constant."""
    size = table.shape[0]
    f = np.clip(np.nan_to_num(c @ LUMINANCE), 0.0, 1.0) * (size - 1)
    i = np.clip(np.floor(f).astype(np.int64), 0, size - 1)
    out = table[i]
    if interpolate:
        t = (f - i)[:, None]
        out = (1.0 - t) * out + t * table[np.minimum(i + 1, size - 1)]
    return out


def _rgb_to_hsv(c: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r, g, b = c[:, 0], c[:, 1], c[:, 2]
    top = np.maximum(np.maximum(r, g), b)
    low = np.minimum(np.minimum(r, g), b)
    delta = top - low
    s = np.where(top != 0.0, delta / np.where(top != 0.0, top, 1.0), 0.0)
    d = np.where(delta != 0.0, delta, 1.0)
    h = np.where(r == top, (g - b) / d, np.where(g == top, 2.0 + (b - r) / d, 4.0 + (r - g) / d))
    h = np.where(s != 0.0, np.mod(h / 6.0, 1.0), 0.0)
    return h, s, top


def _hsv_to_rgb(h: np.ndarray, s: np.ndarray, v: np.ndarray) -> np.ndarray:
    k = np.stack(
        [np.mod(5.0 + 6.0 * h, 6.0), np.mod(3.0 + 6.0 * h, 6.0), np.mod(1.0 + 6.0 * h, 6.0)], 1
    )
    weight = np.clip(np.minimum(k, 4.0 - k), 0.0, 1.0)
    return v[:, None] * (1.0 - s[:, None] * weight)
