"""Blender's White Noise Texture as Cycles evaluates it: a lookup3 hash of the point's
float32 bits, in [0, 1] (``hash_float*_to_float`` for the value, ``hash_float*_to_float3``
for the colour), in 1 to 4 dimensions (W the fourth coordinate, or the only one in 1D).
The same float32 point always gives the same value; a point that differs in its last bit
gives an unrelated one."""

from __future__ import annotations

import numpy as np

from .noise import hash_uint, hash_uint2, hash_uint3, hash_uint4

UNIT = np.float32(1.0 / 0xFFFFFFFF)  # Cycles' uint_to_float_incl scale


def _bits(*words) -> list[np.ndarray]:
    return [np.asarray(w, np.float32).view(np.uint32) for w in np.broadcast_arrays(*words)]


def _unit(hashed: np.ndarray) -> np.ndarray:
    return (hashed.astype(np.float32) * UNIT).astype(np.float64)


HASHES = {1: hash_uint, 2: hash_uint2, 3: hash_uint3, 4: hash_uint4}


def _hash(*words) -> np.ndarray:
    """``hash_floatN_to_float`` of the N float arrays ``words``, (n,) in [0, 1]."""
    return _unit(HASHES[len(words)](*_bits(*words)))


def white_noise(point: np.ndarray, w, dimensions: int, color: bool) -> np.ndarray:
    """White noise at points (n, 3) (W a float or (n,)): a value (n,), or with ``color`` a
    colour (n, 3)."""
    x, y, z = (np.asarray(point[:, i], np.float32) for i in range(3))
    x, y, z, w = np.broadcast_arrays(x, y, z, np.asarray(w, np.float32))
    one, two = np.ones_like(x), np.full_like(x, 2.0)
    if dimensions == 1:
        words, extra = (w,), ((w, one), (w, two))
    elif dimensions == 2:
        words, extra = (x, y), ((x, y, one), (x, y, two))
    elif dimensions == 3:
        words, extra = (x, y, z), ((x, y, z, one), (x, y, z, two))
    else:
        words, extra = (x, y, z, w), ((z, x, w, y), (w, z, y, x))
    value = _hash(*words)
    if not color:
        return value
    return np.stack([value, *(_hash(*e) for e in extra)], axis=1)
