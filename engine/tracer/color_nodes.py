"""Colour and value nodes applied at hits to a texture's colour, as Cycles' SVM nodes
compute them.

Colour functions map linear RGB (n, 3) float64 to linear RGB (n, 3); value functions (Math,
Map Range) map values (n,) to values. The formulas follow Cycles (``svm_mix``,
``svm_invert``, ``svm_gamma``, ``svm_brightness_contrast``, ``svm_hsv``,
``rgb_ramp_lookup``, ``svm_math``, ``svm_map_range``); the tests check them against Cycles.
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
    MATH = 6  # params: the other two inputs, clamp (0/1); with an operation
    MAP_RANGE = 7  # params: from min, from max, to min, to max, steps, clamp (0/1)
    MIX_BY_FACTOR = (
        8  # params: clamp factor (0/1), clamp (0/1); two colours, the texture the factor
    )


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


MATH_OPERATIONS = (
    "ADD",
    "SUBTRACT",
    "MULTIPLY",
    "DIVIDE",
    "MULTIPLY_ADD",
    "POWER",
    "MINIMUM",
    "MAXIMUM",
    "LESS_THAN",
    "GREATER_THAN",
    "ABSOLUTE",
    "SQRT",
)
MAP_RANGE_MODES = ("LINEAR", "STEPPED", "SMOOTHSTEP", "SMOOTHERSTEP")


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
    """``c ** gamma`` where c > 0 (Cycles leaves other values as they are; a gamma of 0
    gives white everywhere)."""
    if exponent == 0.0:
        return np.ones_like(c)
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
    of evenly spaced entries (Cycles bakes 257, at i / 256), linearly between them unless
    the ramp is Constant, where the entry below is read."""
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


def math(a: np.ndarray, b: np.ndarray, c: np.ndarray, operation: str) -> np.ndarray:
    """Cycles' Math node on values (n,) (or scalars): safe division and square root give 0,
    a negative base with a fractional exponent too."""
    if operation == "ADD":
        return a + b
    if operation == "SUBTRACT":
        return a - b
    if operation == "MULTIPLY":
        return a * b
    if operation == "DIVIDE":
        return np.where(b != 0.0, a / np.where(b != 0.0, b, 1.0), 0.0)
    if operation == "MULTIPLY_ADD":
        return a * b + c
    if operation == "POWER":
        allowed = (a >= 0.0) | (np.floor(b) == b)
        with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
            out = np.power(np.where(allowed, a, 0.0), b)
        return np.where(allowed & np.isfinite(out), out, 0.0)
    if operation == "MINIMUM":
        return np.minimum(a, b)
    if operation == "MAXIMUM":
        return np.maximum(a, b)
    if operation == "LESS_THAN":
        return (a < b).astype(np.float64)
    if operation == "GREATER_THAN":
        return (a > b).astype(np.float64)
    if operation == "ABSOLUTE":
        return np.abs(a)
    if operation == "SQRT":
        return np.where(a > 0.0, np.sqrt(np.maximum(a, 0.0)), 0.0)
    raise ValueError(f"unknown math operation {operation}")


def map_range(
    v: np.ndarray,
    from_min: float,
    from_max: float,
    to_min: float,
    to_max: float,
    steps: float,
    clamp: bool,
    mode: str,
) -> np.ndarray:
    """Cycles' Map Range (Float): ``v`` from [from_min, from_max] to [to_min, to_max]
    (a zero-width source range gives factor 0), Linear, Stepped, Smoothstep or
    Smootherstep; clamped to the target range when ``clamp`` (Linear and Stepped)."""
    width = from_max - from_min
    factor = (v - from_min) / width if width != 0.0 else np.zeros_like(v)
    if mode == "STEPPED":
        factor = np.floor(factor * (steps + 1.0)) / steps if steps > 0.0 else np.zeros_like(v)
    elif mode == "SMOOTHSTEP":
        t = np.clip(factor, 0.0, 1.0)
        factor = t * t * (3.0 - 2.0 * t)
    elif mode == "SMOOTHERSTEP":
        t = np.clip(factor, 0.0, 1.0)
        factor = t * t * t * (t * (t * 6.0 - 15.0) + 10.0)
    out = to_min + factor * (to_max - to_min)
    if clamp and mode in {"LINEAR", "STEPPED"}:
        out = np.clip(out, min(to_min, to_max), max(to_min, to_max))
    return out
