"""Colour and value nodes evaluated at hits on textures' colours, as Cycles' SVM nodes
compute them.

Colours are linear RGB (n, 3) float64 (or a constant (3,)); values are (n,) (or a float).
Every input of a node may vary per hit, so the formulas broadcast. They follow Cycles
(``svm_mix``, ``svm_invert``, ``svm_gamma``, ``svm_brightness_contrast``, ``svm_hsv``,
``rgb_ramp_lookup``, ``svm_node_curves``, ``svm_math``, ``svm_map_range``,
``svm_node_clamp``, ``svm_separate_color``, ``svm_combine_color``); the tests check them
against Cycles.
"""

from __future__ import annotations

import enum

import numpy as np

LUMINANCE = np.array([0.2126, 0.7152, 0.0722])  # colour -> value, as Blender converts


class ColorNode(enum.IntEnum):
    """A node kind; the comment lists its inputs in order (each a texture or a constant;
    ``COLOR_INPUTS`` tells colours from values) and the settings ``params`` holds."""

    MIX = 0  # factor, A, B; params: clamp factor (0/1), clamp result (0/1); a blend
    INVERT = 1  # factor, colour
    GAMMA = 2  # colour, gamma
    BRIGHT_CONTRAST = 3  # colour, brightness, contrast
    HUE_SATURATION = 4  # hue, saturation, value, factor, colour
    RAMP = 5  # factor; params: interpolate (0/1); a (size, 3) table over [0, 1]
    MATH = 6  # the three values; params: clamp (0/1); an operation
    MAP_RANGE = 7  # value, from min, from max, to min, to max, steps; params: clamp; a mode
    CURVES = 8  # factor, colour; params: min x, max x, extrapolate (0/1); a (size, 3) table
    CLAMP = 9  # value, min, max; a clamp type (MINMAX, RANGE)
    SEPARATE = 10  # colour; params: channel (0, 1, 2); a mode (RGB, HSV, HSL)
    COMBINE = 11  # the three channels; a mode (RGB, HSV, HSL)
    MIX_VALUE = 12  # factor, A, B (values); params: clamp factor (0/1)
    VECTOR_MATH = 13  # A, B, C (vectors), scale; an operation
    MAPPING = 14  # vector, location, rotation (XYZ Euler, radians), scale; a vector type
    MIX_VECTOR = 15  # factor, A, B (vectors); params: clamp factor (0/1)
    LAYER_WEIGHT = 16  # blend, normal, incoming, backfacing; an output (FRESNEL, FACING)
    FRESNEL = 17  # IOR, normal, incoming, backfacing
    WHITE_NOISE = 18  # vector, W; params: dimensions (1 to 4); an output (VALUE, COLOR)
    GREY = 19  # colour: its luminance (an RGB to BW node)
    # vector, center, axis, angle, rotation (XYZ Euler, radians); params: invert (0/1); a type
    VECTOR_ROTATE = 20
    # factor, value; params: min x, max x, extrapolate (0/1); a (size, 3) table, the baked
    # curve in each column (a Float Curve node)
    FLOAT_CURVE = 21
    BLACKBODY = 22  # temperature (kelvin): the colour of a black body (engine.tracer.blackbody)
    # factor, vector; params: min x, max x, extrapolate (0/1); a (size, 3) table, each
    # component's baked curve (a Vector Curves node: RGB Curves' lookup, a vector out)
    VECTOR_CURVES = 23


# per kind, which inputs are colours (the others are values)
COLOR_INPUTS = {
    ColorNode.MIX: (False, True, True),
    ColorNode.INVERT: (False, True),
    ColorNode.GAMMA: (True, False),
    ColorNode.BRIGHT_CONTRAST: (True, False, False),
    ColorNode.HUE_SATURATION: (False, False, False, False, True),
    ColorNode.RAMP: (False,),
    ColorNode.MATH: (False, False, False),
    ColorNode.MAP_RANGE: (False,) * 6,
    ColorNode.CURVES: (False, True),
    ColorNode.CLAMP: (False, False, False),
    ColorNode.SEPARATE: (True,),
    ColorNode.COMBINE: (False, False, False),
    ColorNode.MIX_VALUE: (False, False, False),
    ColorNode.VECTOR_MATH: (True, True, True, False),
    ColorNode.MAPPING: (True, True, True, True),
    ColorNode.MIX_VECTOR: (False, True, True),
    ColorNode.LAYER_WEIGHT: (False, True, True, False),
    ColorNode.FRESNEL: (False, True, True, False),
    ColorNode.WHITE_NOISE: (True, False),
    ColorNode.GREY: (True,),
    ColorNode.VECTOR_ROTATE: (True, True, True, False, True),
    ColorNode.FLOAT_CURVE: (False, False),
    ColorNode.BLACKBODY: (False,),
    ColorNode.VECTOR_CURVES: (False, True),
}
# kinds whose output is a value (a grey where a colour is read)
VALUE_OUTPUTS = {
    ColorNode.MATH,
    ColorNode.MAP_RANGE,
    ColorNode.CLAMP,
    ColorNode.SEPARATE,
    ColorNode.MIX_VALUE,
    ColorNode.LAYER_WEIGHT,
    ColorNode.FRESNEL,
    ColorNode.GREY,
    ColorNode.FLOAT_CURVE,
}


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


MAP_RANGE_MODES = ("LINEAR", "STEPPED", "SMOOTHSTEP", "SMOOTHERSTEP")
CLAMP_TYPES = ("MINMAX", "RANGE")
COLOR_MODES = ("RGB", "HSV", "HSL")
MAPPING_TYPES = ("POINT", "TEXTURE", "VECTOR", "NORMAL")
LAYER_WEIGHT_OUTPUTS = ("FRESNEL", "FACING")
WHITE_NOISE_OUTPUTS = ("VALUE", "COLOR")
ROTATE_TYPES = ("AXIS_ANGLE", "X_AXIS", "Y_AXIS", "Z_AXIS", "EULER_XYZ")
COMBINE_MODES = (*COLOR_MODES, "XYZ")  # XYZ: a Combine XYZ node (its output a vector)
VECTOR_VALUE_OPERATIONS = ("DOT_PRODUCT", "DISTANCE", "LENGTH")  # whose output is a value


def column(x):
    """A value input (n,) as a column (n, 1) that broadcasts over colours; floats as they are."""
    x = np.asarray(x, np.float64)
    return x[:, None] if x.ndim == 1 else x


def mix(a: np.ndarray, b: np.ndarray, t, blend: str) -> np.ndarray:
    """Cycles' Mix (colour) node: ``a`` blended with ``b`` by factor ``t`` (a float or an
    (n, 1) column), per channel."""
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


def invert(c: np.ndarray, factor) -> np.ndarray:
    return (1.0 - factor) * c + factor * (1.0 - c)


def gamma(c: np.ndarray, exponent) -> np.ndarray:
    """``c ** gamma`` where c > 0 (Cycles leaves other values as they are; a gamma of 0
    gives white)."""
    positive = c > 0.0
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
        powered = np.where(positive, np.power(np.where(positive, c, 1.0), exponent), c)
    return np.where(exponent == 0.0, 1.0, powered)


def bright_contrast(c: np.ndarray, brightness, contrast) -> np.ndarray:
    """``max(0, (1 + contrast) c + brightness - contrast / 2)``."""
    return np.maximum((1.0 + contrast) * c + (brightness - 0.5 * contrast), 0.0)


def hue_saturation(c: np.ndarray, hue, saturation, value, factor) -> np.ndarray:
    """Hue turned by ``hue - 0.5``, saturation (clamped to [0, 1]) and value scaled, the
    result mixed with ``c`` by ``factor`` and kept non-negative (the four are floats or
    (n,) values)."""
    h, s, v = rgb_to_hsv(c)
    h = np.mod(h + hue + 0.5, 1.0)
    s = np.clip(s * saturation, 0.0, 1.0)
    out = hsv_to_rgb(h, s, v * value)
    factor = column(factor)
    return np.maximum(factor * out + (1.0 - factor) * c, 0.0)


def ramp(f: np.ndarray, table: np.ndarray, interpolate: bool) -> np.ndarray:
    """A Color Ramp (n, 3) read at values ``f`` (n,) (clamped to [0, 1]) from its
    ``table`` of evenly spaced entries (Cycles bakes 257, at i / 256), linearly between
    them unless the ramp is Constant, where the entry below is read."""
    size = table.shape[0]
    f = np.clip(np.nan_to_num(np.asarray(f, np.float64)), 0.0, 1.0) * (size - 1)
    i = np.clip(np.floor(f).astype(np.int64), 0, size - 1)
    out = table[i]
    if interpolate:
        t = (f - i)[..., None]
        out = (1.0 - t) * out + t * table[np.minimum(i + 1, size - 1)]
    return out


def curves(
    c: np.ndarray, factor, table: np.ndarray, low: float, high: float, extrapolate: bool
) -> np.ndarray:
    """RGB Curves: each channel of ``c`` (n, 3) read from its column of ``table`` (size, 3),
    the baked curves (the combined curve, then the channel's) at evenly spaced x from
    ``low`` to ``high``, linearly between entries and, where ``extrapolate``, along the end
    segments beyond them (else the end values); mixed with ``c`` by ``factor``."""
    size = table.shape[0]
    x = (c - low) / (high - low)
    f = np.clip(np.nan_to_num(x), 0.0, 1.0) * (size - 1)
    i = np.clip(np.floor(f).astype(np.int64), 0, size - 2)
    t = f - i
    channels = np.arange(3)
    inside = (1.0 - t) * table[i, channels] + t * table[i + 1, channels]
    if extrapolate:
        below = table[0] + (table[0] - table[1]) * (-x * (size - 1))
        above = table[-1] + (table[-1] - table[-2]) * ((x - 1.0) * (size - 1))
        inside = np.where(x < 0.0, below, np.where(x > 1.0, above, inside))
    factor = column(factor)
    return (1.0 - factor) * c + factor * inside


def clamp(v, low, high, kind: str):
    """Cycles' Clamp node: ``v`` into [low, high]; a Range clamp swaps reversed bounds."""
    if kind == "RANGE":
        low, high = np.minimum(low, high), np.maximum(low, high)
    return np.minimum(np.maximum(v, low), high)


def separate(c: np.ndarray, mode: str) -> np.ndarray:
    """``c`` (n, 3) as RGB, HSV or HSL channels (n, 3), as Cycles' Separate Color gives them."""
    if mode == "HSV":
        return np.stack(rgb_to_hsv(c), axis=-1)
    if mode == "HSL":
        return _rgb_to_hsl(c)
    return c


def combine(x, y, z, mode: str) -> np.ndarray:
    """Colours (n, 3) from channels (floats or (n,)) in RGB, HSV or HSL, as Cycles' Combine
    Color makes them (hue outside [0, 1] too)."""
    x, y, z = np.broadcast_arrays(*(np.atleast_1d(np.asarray(a, np.float64)) for a in (x, y, z)))
    if mode == "HSV":
        return hsv_to_rgb(x, y, z)
    if mode == "HSL":
        return _hsl_to_rgb(x, y, z)
    return np.stack([x, y, z], axis=-1)


def rgb_to_hsv(c: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Hue, saturation and value (each (n,)) of colours ``c`` (n, 3) (or (3,): floats), as
    Cycles' rgb_to_hsv."""
    r, g, b = c[..., 0], c[..., 1], c[..., 2]
    top = np.maximum(np.maximum(r, g), b)
    low = np.minimum(np.minimum(r, g), b)
    delta = top - low
    s = np.where(top != 0.0, delta / np.where(top != 0.0, top, 1.0), 0.0)
    d = np.where(delta != 0.0, delta, 1.0)
    h = np.where(r == top, (g - b) / d, np.where(g == top, 2.0 + (b - r) / d, 4.0 + (r - g) / d))
    h = np.where(s != 0.0, np.mod(h / 6.0, 1.0), 0.0)
    return h, s, top


def hsv_to_rgb(h: np.ndarray, s: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Colours (n, 3) of hue, saturation and value (each (n,)): Cycles' hsv_to_rgb branch by branch: a hue outside [0, 1) falls in the last sector
    (or the first, for exactly 1), as there."""
    h = np.where(h == 1.0, 0.0, h) * 6.0
    sector = np.floor(h)
    f = h - sector
    p, q, t = v * (1.0 - s), v * (1.0 - s * f), v * (1.0 - s * (1.0 - f))
    choices = [(v, t, p), (q, v, p), (p, v, t), (p, q, v), (t, p, v)]
    conditions = [sector == float(i) for i in range(5)]
    out = np.stack(
        [np.select(conditions, [c[k] for c in choices], (v, p, q)[k]) for k in range(3)], -1
    )
    return np.where((s != 0.0)[..., None], out, v[..., None])


def _rgb_to_hsl(c: np.ndarray) -> np.ndarray:
    r, g, b = c[..., 0], c[..., 1], c[..., 2]
    top = np.maximum(np.maximum(r, g), b)
    low = np.minimum(np.minimum(r, g), b)
    lightness = np.minimum(1.0, (top + low) / 2.0)
    delta = top - low
    grey = delta == 0.0
    d = np.where(grey, 1.0, delta)
    under = np.where(lightness > 0.5, 2.0 - top - low, top + low)
    s = np.where(grey, 0.0, delta / np.where(under != 0.0, under, 1.0))
    h = np.where(
        r == top,
        (g - b) / d + np.where(g < b, 6.0, 0.0),
        np.where(g == top, (b - r) / d + 2.0, (r - g) / d + 4.0),
    )
    return np.stack([np.where(grey, 0.0, h) / 6.0, s, lightness], axis=-1)


def _hsl_to_rgb(h: np.ndarray, s: np.ndarray, lightness: np.ndarray) -> np.ndarray:
    n = np.stack(
        [np.abs(h * 6.0 - 3.0) - 1.0, 2.0 - np.abs(h * 6.0 - 2.0), 2.0 - np.abs(h * 6.0 - 4.0)], -1
    )
    chroma = (1.0 - np.abs(2.0 * lightness - 1.0)) * s
    return (np.clip(n, 0.0, 1.0) - 0.5) * chroma[..., None] + lightness[..., None]


def _safe_divide(a, b):
    return np.where(b != 0.0, a / np.where(b != 0.0, b, 1.0), 0.0)


def _smooth_min(a, b, k):
    """Cycles' smoothminf: the minimum rounded over a distance ``k`` (k = 0: the minimum)."""
    safe_k = np.where(k != 0.0, k, 1.0)
    h = np.maximum(safe_k - np.abs(a - b), 0.0) / safe_k
    return np.where(k != 0.0, np.minimum(a, b) - h * h * h * safe_k / 6.0, np.minimum(a, b))


def _power(a, b):
    """Cycles' safe_powf: 0 for a negative base with a fractional exponent."""
    allowed = (a >= 0.0) | (np.floor(b) == b)
    return np.where(allowed, np.power(np.where(allowed, a, 0.0), b), 0.0)


def _wrap(a, high, low):
    span = high - low
    safe = np.where(span != 0.0, span, 1.0)
    return np.where(span != 0.0, a - span * np.floor((a - low) / safe), low)


def _pingpong(a, b):
    safe = np.where(b != 0.0, b, 1.0)
    t = (a - b) / (safe * 2.0)
    return np.where(b != 0.0, np.abs((t - np.floor(t)) * safe * 2.0 - safe), 0.0)


# Cycles' svm_math, each operation of its values a, b, c (safe forms give 0 where Cycles does)
MATH = {
    "ADD": lambda a, b, c: a + b,
    "SUBTRACT": lambda a, b, c: a - b,
    "MULTIPLY": lambda a, b, c: a * b,
    "DIVIDE": lambda a, b, c: _safe_divide(a, b),
    "MULTIPLY_ADD": lambda a, b, c: a * b + c,
    "POWER": lambda a, b, c: _power(a, b),
    "LOGARITHM": lambda a, b, c: np.where(
        (a > 0.0) & (b > 0.0),
        _safe_divide(np.log(np.where(a > 0.0, a, 1.0)), np.log(np.where(b > 0.0, b, 1.0))),
        0.0,
    ),
    "SQRT": lambda a, b, c: np.where(a > 0.0, np.sqrt(np.maximum(a, 0.0)), 0.0),
    "INVERSE_SQRT": lambda a, b, c: np.where(
        a > 0.0, 1.0 / np.sqrt(np.where(a > 0.0, a, 1.0)), 0.0
    ),
    "ABSOLUTE": lambda a, b, c: np.abs(a),
    "EXPONENT": lambda a, b, c: np.exp(a),
    "MINIMUM": lambda a, b, c: np.minimum(a, b),
    "MAXIMUM": lambda a, b, c: np.maximum(a, b),
    "LESS_THAN": lambda a, b, c: (a < b).astype(np.float64),
    "GREATER_THAN": lambda a, b, c: (a > b).astype(np.float64),
    "SIGN": lambda a, b, c: np.sign(a),
    "COMPARE": lambda a, b, c: (
        (a == b) | (np.abs(a - b) <= np.maximum(c, np.finfo(np.float32).eps))
    ).astype(np.float64),
    "SMOOTH_MIN": lambda a, b, c: _smooth_min(a, b, c),
    "SMOOTH_MAX": lambda a, b, c: -_smooth_min(-a, -b, c),
    "ROUND": lambda a, b, c: np.floor(a + 0.5),
    "FLOOR": lambda a, b, c: np.floor(a),
    "CEIL": lambda a, b, c: np.ceil(a),
    "TRUNC": lambda a, b, c: np.trunc(a),
    "FRACT": lambda a, b, c: a - np.floor(a),
    "MODULO": lambda a, b, c: np.where(b != 0.0, np.fmod(a, np.where(b != 0.0, b, 1.0)), 0.0),
    "FLOORED_MODULO": lambda a, b, c: np.where(b != 0.0, a - np.floor(_safe_divide(a, b)) * b, 0.0),
    "WRAP": lambda a, b, c: _wrap(a, b, c),
    "SNAP": lambda a, b, c: np.floor(_safe_divide(a, b)) * b,
    "PINGPONG": lambda a, b, c: _pingpong(a, b),
    "SINE": lambda a, b, c: np.sin(a),
    "COSINE": lambda a, b, c: np.cos(a),
    "TANGENT": lambda a, b, c: np.tan(a),
    "ARCSINE": lambda a, b, c: np.arcsin(np.clip(a, -1.0, 1.0)),
    "ARCCOSINE": lambda a, b, c: np.arccos(np.clip(a, -1.0, 1.0)),
    "ARCTANGENT": lambda a, b, c: np.arctan(a),
    "ARCTAN2": lambda a, b, c: np.arctan2(a, b),
    "SINH": lambda a, b, c: np.sinh(a),
    "COSH": lambda a, b, c: np.cosh(a),
    "TANH": lambda a, b, c: np.tanh(a),
    "RADIANS": lambda a, b, c: a * (np.pi / 180.0),
    "DEGREES": lambda a, b, c: a * (180.0 / np.pi),
}
MATH_OPERATIONS = tuple(MATH)


def math(a: np.ndarray, b: np.ndarray, c: np.ndarray, operation: str) -> np.ndarray:
    """Cycles' Math node on values (n,) (or scalars): safe division, roots and logarithms
    give 0, a negative base with a fractional exponent too; an overflowing power or
    exponent is infinite (a texture graph's result that is not finite is black,
    engine.tracer.textures)."""
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        return np.asarray(MATH[operation](a, b, c), np.float64)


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
    with np.errstate(divide="ignore", invalid="ignore"):
        factor = np.where(width != 0.0, (v - from_min) / np.where(width != 0.0, width, 1.0), 0.0)
        if mode == "STEPPED":
            stepped = np.floor(factor * (steps + 1.0)) / np.where(steps > 0.0, steps, 1.0)
            factor = np.where(steps > 0.0, stepped, 0.0)
    if mode == "SMOOTHSTEP":
        t = np.clip(factor, 0.0, 1.0)
        factor = t * t * (3.0 - 2.0 * t)
    elif mode == "SMOOTHERSTEP":
        t = np.clip(factor, 0.0, 1.0)
        factor = t * t * t * (t * (t * 6.0 - 15.0) + 10.0)
    out = to_min + factor * (to_max - to_min)
    if clamp and mode in {"LINEAR", "STEPPED"}:
        out = np.clip(out, np.minimum(to_min, to_max), np.maximum(to_min, to_max))
    return out


def _normalize(a: np.ndarray) -> np.ndarray:
    """Unit vectors of ``a`` (zero stays zero), Cycles' safe_normalize."""
    length = np.sqrt(np.sum(a * a, axis=-1, keepdims=True))
    return np.where(length != 0.0, a / np.where(length != 0.0, length, 1.0), a)


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.sum(a * b, axis=-1)


def _project(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    square = _dot(b, b)[..., None]
    return np.where(
        square != 0.0, _dot(a, b)[..., None] / np.where(square != 0.0, square, 1.0) * b, 0.0
    )


def _reflect(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    n = _normalize(b)
    return a - 2.0 * _dot(a, n)[..., None] * n


def _refract(a: np.ndarray, b: np.ndarray, eta) -> np.ndarray:
    """``a`` refracted at the plane of normal ``b`` with index ratio ``eta``; 0 under
    total internal reflection."""
    n, eta = _normalize(b), column(eta)
    cos = _dot(a, n)[..., None]
    k = 1.0 - eta * eta * (1.0 - cos * cos)
    return np.where(k < 0.0, 0.0, eta * a - (eta * cos + np.sqrt(np.maximum(k, 0.0))) * n)


# Vector Math operations that are the Math operation of the same meaning per component
COMPONENTWISE = {
    name: name
    for name in (
        "ADD",
        "SUBTRACT",
        "MULTIPLY",
        "DIVIDE",
        "MULTIPLY_ADD",
        "MINIMUM",
        "MAXIMUM",
        "ABSOLUTE",
        "ROUND",
        "FLOOR",
        "CEIL",
        "MODULO",
        "SNAP",
        "WRAP",
        "POWER",
        "SIGN",
        "SINE",
        "COSINE",
        "TANGENT",
    )
} | {"FRACTION": "FRACT"}
# Cycles' svm_vector_math, each operation of its vectors a, b, c and scale s
VECTOR_MATH = {
    **{name: (lambda a, b, c, s, op=op: MATH[op](a, b, c)) for name, op in COMPONENTWISE.items()},
    "CROSS_PRODUCT": lambda a, b, c, s: np.cross(*np.broadcast_arrays(a, b)),
    "PROJECT": lambda a, b, c, s: _project(a, b),
    "REFLECT": lambda a, b, c, s: _reflect(a, b),
    "REFRACT": lambda a, b, c, s: _refract(a, b, s),
    "FACEFORWARD": lambda a, b, c, s: np.where((_dot(c, b) < 0.0)[..., None], a, -a),
    "SCALE": lambda a, b, c, s: a * column(s),
    "NORMALIZE": lambda a, b, c, s: _normalize(a),
    "DOT_PRODUCT": lambda a, b, c, s: _dot(a, b),
    "DISTANCE": lambda a, b, c, s: np.sqrt(_dot(a - b, a - b)),
    "LENGTH": lambda a, b, c, s: np.sqrt(_dot(a, a)),
}
VECTOR_OPERATIONS = tuple(VECTOR_MATH)


def vector_math(a: np.ndarray, b: np.ndarray, c: np.ndarray, scale, operation: str):
    """Cycles' Vector Math node on vectors (n, 3) (or (3,)): a vector, or for Dot Product,
    Distance and Length a value (n,). Division, Modulo, Snap, Wrap, Power and Normalize are
    safe (0 where Cycles gives 0)."""
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return VECTOR_MATH[operation](a, b, c, scale)


def mapping(v: np.ndarray, location, rotation, scale, kind: str) -> np.ndarray:
    """Cycles' Mapping node on vectors (n, 3) (or (3,)): Point R (S v) + L, Texture
    R^T (v - L) / S, Vector R (S v), Normal unit(R (v / S)), with R the XYZ Euler rotation
    (radians) and divisions by a zero scale giving 0."""
    if kind == "POINT":
        return _rotated(v * scale, rotation) + location
    if kind == "TEXTURE":
        return _safe_divide(_rotated(v - location, rotation, inverse=True), scale)
    if kind == "VECTOR":
        return _rotated(v * scale, rotation)
    return _normalize(_rotated(_safe_divide(v, scale), rotation))


def vector_rotate(v, center, axis, angle, rotation, kind: str, invert: bool) -> np.ndarray:
    """Cycles' Vector Rotate node: vectors ``v`` (n, 3) (or (3,)) turned about ``center``
    by an XYZ Euler ``rotation`` (R = Rz Ry Rx; inverted: R^T), or by ``angle`` (radians,
    negated when inverted) about the X, Y or Z axis or the unit ``axis`` (a zero axis
    leaves ``v`` as it is), right-handed."""
    v = np.asarray(v, np.float64)
    offset = v - center
    if kind == "EULER_XYZ":
        return _rotated(offset, rotation, inverse=invert) + center
    if kind == "AXIS_ANGLE":
        axis = np.asarray(axis, np.float64)
        size = np.sqrt(np.sum(axis * axis, axis=-1, keepdims=True))
        unit = axis / np.where(size > 0.0, size, 1.0)
    else:
        unit = np.eye(3)[("X_AXIS", "Y_AXIS", "Z_AXIS").index(kind)]
        size = np.ones(1)
    angle = -column(angle) if invert else column(angle)
    cos, sin = np.cos(angle), np.sin(angle)
    along = np.sum(unit * offset, axis=-1, keepdims=True) * unit
    turned = cos * offset + sin * np.cross(unit, offset) + (1.0 - cos) * along + center
    return np.where(size > 0.0, turned, v)


def _rotated(v, angles, inverse: bool = False) -> np.ndarray:
    """Vectors ``v`` turned about X, then Y, then Z by ``angles`` (an XYZ Euler: R = Rz Ry Rx),
    or with ``inverse`` by R^T (Z, Y, X turned back)."""
    v = np.asarray(v, np.float64)
    angles = np.asarray(angles, np.float64)
    out = np.broadcast_to(v, np.broadcast_shapes(v.shape, angles.shape)).copy()
    axes = (2, 1, 0) if inverse else (0, 1, 2)
    for axis in axes:
        angle = -angles[..., axis] if inverse else angles[..., axis]
        cos, sin = np.cos(angle), np.sin(angle)
        i, j = [(1, 2), (2, 0), (0, 1)][axis]  # the plane turned, right-handed
        a, b = out[..., i].copy(), out[..., j].copy()
        out[..., i] = cos * a - sin * b
        out[..., j] = sin * a + cos * b
    return out


def fresnel_dielectric_cos(cos_i, eta):
    """Cycles' ``fresnel_dielectric_cos``: the unpolarised Fresnel reflectance at incidence
    cosine ``cos_i`` (its magnitude) for relative index ``eta``; 1 under total internal
    reflection."""
    c = np.abs(cos_i)
    g = eta * eta - 1.0 + c * c
    root = np.sqrt(np.maximum(g, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        a = (root - c) / (root + c)
        b = (c * (root + c) - 1.0) / (c * (root - c) + 1.0)
        f = 0.5 * a * a * (1.0 + b * b)
    return np.where(g > 0.0, np.nan_to_num(f, nan=1.0), 1.0)


def fresnel(ior, normal, incoming, backfacing) -> np.ndarray:
    """Cycles' Fresnel node: the dielectric reflectance for IOR ``ior`` (at least 1e-5;
    its inverse seen from the back) at the angle between ``incoming`` and ``normal``."""
    eta = np.maximum(ior, 1e-5)
    eta = np.where(np.asarray(backfacing) > 0.5, 1.0 / eta, eta)
    return fresnel_dielectric_cos(np.sum(incoming * normal, axis=-1), eta)


def layer_weight(blend, normal, incoming, backfacing, output: str) -> np.ndarray:
    """Cycles' Layer Weight node: Fresnel, the reflectance of a dielectric of
    1 / max(1 - blend, 1e-5) (inverted seen from the back), or Facing, 1 - |I.N|^b with
    b = 2 blend below 1/2 and 1 / (2 (1 - blend)) above (blend clamped to [0, 1))."""
    cos = np.sum(incoming * normal, axis=-1)
    if output == "FRESNEL":
        eta = np.maximum(1.0 - np.asarray(blend, np.float64), 1e-5)
        eta = np.where(np.asarray(backfacing) > 0.5, eta, 1.0 / eta)
        return fresnel_dielectric_cos(cos, eta)
    b = np.clip(blend, 0.0, 1.0 - 1e-5)
    exponent = np.where(b < 0.5, 2.0 * b, 0.5 / (1.0 - b))
    facing = np.abs(cos)
    with np.errstate(divide="ignore"):
        powered = np.where(np.asarray(blend) != 0.5, np.power(facing, exponent), facing)
    return 1.0 - powered
