"""Deterministic low-discrepancy samples keyed by (pixel, sample, dimension).

A sample value depends only on the global pixel index, the sample index and
the dimension, never on tiles or threads, so any split of the image renders
bit-identical pixels. Within a pixel the points of a 2-D dimension pair are
the R2 sequence (Roberts 2018); a per-(pixel, dimension) Cranley-Patterson
rotation from an integer hash decorrelates neighbouring pixels.
"""

from __future__ import annotations

import numpy as np

# Sample dimensions: pairs for the pixel filter's offset and the point on the lens, one for
# the instant of the shutter, then one pair per (bounce depth, light) from
# LIGHT_DIMENSION_BASE on.
FILTER_DIMENSION = 0
LENS_DIMENSION = 2
TIME_DIMENSION = 4
OCCLUSION_DIMENSION = 6  # the Ambient Occlusion pass's direction at a sample's first hit
AMBIENT_DIMENSION = 8  # the ambient term's occlusion rays (at every depth, keyed by it)
LIGHT_DIMENSION_BASE = 10

# The plastic number's powers give the R2 sequence's generators.
_PLASTIC = 1.324717957244746
_R2_A1 = 1.0 / _PLASTIC
_R2_A2 = 1.0 / _PLASTIC**2
R2_GENERATORS = (_R2_A1, _R2_A2)
# Points on the lens come from the third and fourth coordinates of Roberts' R4 sequence
# (generators 1/phi^k, phi the positive root of x^5 = x + 1). With the pixel filter's R2
# points they form a well-spread 4-D set (L2-star discrepancy below that of random points
# at 4 to 64 samples); taking R2 points again would repeat the filter's pattern, shifted.
_R4_PHI = 1.1673039782614187
LENS_GENERATORS = (_R4_PHI**-3, _R4_PHI**-4)
# The ambient occlusion rays take R4's first two coordinates: with R2 they would repeat the
# pixel filter's pattern within each pixel (a sample's ray tied to its place in the pixel)
AMBIENT_GENERATORS = (_R4_PHI**-1, _R4_PHI**-2)


def _hash32(x: np.ndarray) -> np.ndarray:
    """Lowbias32 integer hash (Chris Wellons) of uint32 values (arithmetic wraps mod 2^32)."""
    x = x ^ (x >> np.uint32(16))
    x *= np.uint32(0x7FEB352D)
    x ^= x >> np.uint32(15)
    x *= np.uint32(0x846CA68B)
    x ^= x >> np.uint32(16)
    return x


def _uint32(x: np.ndarray | int) -> np.ndarray:
    """Integer keys as uint32 arrays, modulo 2^32."""
    return np.atleast_1d(np.asarray(x)).astype(np.uint32)


def hash_uniform(
    pixel: np.ndarray, key: np.ndarray | int, dimension: int, seed: int = 0
) -> np.ndarray:
    """A uniform value in [0, 1) from (pixel, key, dimension, seed), float64."""
    h = _hash32(_uint32(pixel) + np.uint32((seed * 0x9E3779B9) & 0xFFFFFFFF))
    h = _hash32(h ^ _uint32(key) * np.uint32(0x85EBCA6B))
    h = _hash32(h ^ np.uint32((dimension * 0xC2B2AE35 + 0x27D4EB2F) & 0xFFFFFFFF))
    return h.astype(np.float64) * (1.0 / 4294967296.0)


def _fraction(x: np.ndarray) -> np.ndarray:
    """``x mod 1`` for x >= 0, exact like ``np.mod`` and several times faster."""
    return x - np.floor(x)


def _wrap(x: np.ndarray) -> np.ndarray:
    """``x mod 1`` for x in [0, 2) (a sample plus a rotation), in place, exact."""
    x -= x >= 1.0
    return x


def r2_points(
    index: np.ndarray, generators: tuple[float, float] = R2_GENERATORS
) -> tuple[np.ndarray, np.ndarray]:
    """The R2 low-discrepancy sequence at integer indices, two float64 arrays in [0, 1)
    (or the Kronecker sequence of other ``generators``)."""
    i = np.asarray(index, np.float64) + 0.5
    return _fraction(i * generators[0]), _fraction(i * generators[1])


def pixel_samples_2d(
    pixel: np.ndarray,
    begin: int,
    end: int,
    dimension: int,
    seed: int = 0,
    generators: tuple[float, float] = R2_GENERATORS,
) -> tuple[np.ndarray, np.ndarray]:
    """Points ``begin..end-1`` of the 2-D dimension pair starting at ``dimension`` for each
    pixel of ``pixel`` (p,): two arrays (p * (end - begin),), a pixel's samples consecutive."""
    u, v = stratified_2d(pixel, 0, end - begin, dimension, seed, first=begin, generators=generators)
    return u.T.reshape(-1), v.T.reshape(-1)


def pixel_spread_2d(
    pixel: np.ndarray, sample: np.ndarray, count: int, key: int, dimension: int, seed: int = 0
) -> tuple[np.ndarray, np.ndarray]:
    """Points ``sample * count .. sample * count + count - 1`` of the Kronecker set of
    AMBIENT_GENERATORS rotated per (pixel, ``key``), shape (count, n) for samples
    ``sample`` (n,) of pixels ``pixel`` (n,): the ``count`` points of each sample spread
    over the square, and the points of a pixel's samples together, so a pixel's samples
    share out one well-spread set."""
    index = np.asarray(sample, np.int64)[None, :] * count + np.arange(count)[:, None]
    u, v = r2_points(index, AMBIENT_GENERATORS)
    ru = hash_uniform(pixel, key, dimension, seed)
    rv = hash_uniform(pixel, key, dimension + 1, seed)
    return _wrap(u + ru), _wrap(v + rv)


def per_sample_2d(
    pixel: np.ndarray, sample: np.ndarray, dimension: int, seed: int = 0
) -> tuple[np.ndarray, np.ndarray]:
    """Point ``sample`` (n,) of the R2 set rotated per pixel ``pixel`` (n,): a pixel's
    samples spread over the square as its camera samples spread over the pixel."""
    u, v = r2_points(np.asarray(sample))
    ru = hash_uniform(pixel, 0, dimension, seed)
    rv = hash_uniform(pixel, 0, dimension + 1, seed)
    return _wrap(u + ru), _wrap(v + rv)


def stratified_2d(
    key_pixel: np.ndarray,
    key_sample: np.ndarray | int,
    count: int,
    dimension: int,
    seed: int = 0,
    first: int = 0,
    generators: tuple[float, float] = R2_GENERATORS,
) -> tuple[np.ndarray, np.ndarray]:
    """Points ``first..first+count-1`` of the R2 set (or the Kronecker set of other
    ``generators``) for each of n (pixel, sample) keys, shape (count, n).

    The same point set is rotated per key, so every key gets a well-spread
    pattern (soft-shadow samples on a light, camera samples in a pixel).
    """
    u, v = r2_points(np.arange(first, first + count), generators)
    ru = hash_uniform(key_pixel, key_sample, dimension, seed)
    rv = hash_uniform(key_pixel, key_sample, dimension + 1, seed)
    return _wrap(u[:, None] + ru), _wrap(v[:, None] + rv)


def cos_sin(angle: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cosine and sine of sample angles (radians), computed in float32, returned as float64
    and scaled to a unit pair (so points stay on the unit circle, directions unit).
    numpy's float32 kernels are vectorised and here 25 times faster than its float64 ones
    (65 536 cosines: 35 against 886 us); a sample angle only places a sample point, for
    which float32's 1e-7 relative precision is plenty."""
    angle32 = np.asarray(angle, np.float32)
    c, s = np.cos(angle32).astype(np.float64), np.sin(angle32).astype(np.float64)
    length = np.sqrt(c * c + s * s)
    return c / length, s / length


def concentric_disk(u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Shirley-Chiu map of the unit square onto the unit disk (area preserving).

    The two wedges' formulas are chosen by multiplying with 0/1 weights, which is exact
    for finite values and twice as fast as ``np.where`` on masks that change at random
    from sample to sample."""
    a = 2.0 * u - 1.0
    b = 2.0 * v - 1.0
    on_a = (np.abs(a) > np.abs(b)).astype(np.float64)  # |a| > |b|: r = a, phi = pi/4 b/a
    on_b = 1.0 - on_a  # otherwise r = b, phi = pi/2 - pi/4 a/b
    r = a * on_a + b * on_b
    ratio = (b * on_a + a * on_b) / np.where(r == 0.0, 1.0, r)  # r = 0 only at the centre
    phi = (np.pi / 4) * ratio * (on_a - on_b) + (np.pi / 2) * on_b
    c, s = cos_sin(phi)
    return r * c, r * s


def regular_polygon(
    u: np.ndarray, v: np.ndarray, corners: int, rotation: float
) -> tuple[np.ndarray, np.ndarray]:
    """Map the unit square uniformly onto the regular polygon with ``corners`` corners
    inscribed in the unit circle, a corner at angle ``rotation + pi / corners`` (as Cycles'
    ``regular_polygon_sample``): ``u`` picks the wedge between the centre and one edge and
    then, with ``v``, a point of that triangle."""
    scaled = np.asarray(u, np.float64) * corners
    corner = np.minimum(np.floor(scaled), corners - 1)
    root = np.sqrt(scaled - corner)  # uniform triangle weights: 1 - root, v * root
    a, b = 1.0 - root, v * root
    half = np.pi / corners
    x, y = (a + b) * np.cos(half), (a - b) * np.sin(half)
    turns = rotation + np.arange(corners) * (2.0 * half)  # one per wedge
    wedge = corner.astype(np.int64)
    c, s = np.cos(turns)[wedge], np.sin(turns)[wedge]
    return c * x - s * y, s * x + c * y
