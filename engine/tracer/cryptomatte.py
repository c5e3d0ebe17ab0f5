"""Cryptomatte: per pixel, the objects (materials, assets) it sees ranked by coverage.

Ids follow the Cryptomatte specification as Cycles writes it: the 32-bit MurmurHash3 of
the name (x86 variant, seed 0), turned into a float32 by clamping its exponent bits to
1..254 so it is never a NaN, an infinity or a denormal. A pixel's coverage of an id is the
share of its samples that saw it on the camera's path, weighted by what reaches the
surface and its opacity (a half-clear cut-out gives half to itself, half to what lies
behind). The film keeps the ``levels`` largest per pixel, as (id, coverage) pairs.
"""

from __future__ import annotations

import struct

import numpy as np

_MASK32 = 0xFFFFFFFF


def _rotl(x: int, r: int) -> int:
    return ((x << r) | (x >> (32 - r))) & _MASK32


def murmur3_32(data: bytes, seed: int = 0) -> int:
    """MurmurHash3_x86_32 of ``data``."""
    c1, c2 = 0xCC9E2D51, 0x1B873593
    h = seed & _MASK32
    blocks = len(data) // 4
    for (k,) in struct.iter_unpack("<I", data[: 4 * blocks]):
        k = _rotl((k * c1) & _MASK32, 15) * c2 & _MASK32
        h = (_rotl(h ^ k, 13) * 5 + 0xE6546B64) & _MASK32
    tail = data[4 * blocks :]
    k = 0
    for i, byte in enumerate(tail):
        k ^= byte << (8 * i)
    if tail:
        h ^= _rotl((k * c1) & _MASK32, 15) * c2 & _MASK32
    h ^= len(data)
    h ^= h >> 16
    h = (h * 0x85EBCA6B) & _MASK32
    h ^= h >> 13
    h = (h * 0xC2B2AE35) & _MASK32
    return h ^ (h >> 16)


def name_hash(name: str) -> int:
    """The 32-bit hash of a name (UTF-8), as the manifest lists it."""
    return murmur3_32(name.encode("utf-8"))


def name_id(name: str) -> float:
    """The float32 id a pass stores for ``name``."""
    h = name_hash(name)
    exponent = min(max((h >> 23) & 0xFF, 1), 254)
    bits = (h & 0x80000000) | (exponent << 23) | (h & 0x7FFFFF)
    return struct.unpack("<f", struct.pack("<I", bits))[0]


def manifest(names: list[str]) -> dict[str, str]:
    """The Cryptomatte manifest of ``names``: name -> its hash as 8 hex digits."""
    return {name: f"{name_hash(name):08x}" for name in dict.fromkeys(names)}


def ranked(
    pixel: np.ndarray, ids: np.ndarray, weight: np.ndarray, samples: np.ndarray, levels: int
) -> np.ndarray:
    """(p, 2 levels) float32 (id, coverage) pairs per pixel, the largest coverage first.

    ``pixel``, ``ids`` (float32) and ``weight`` (n,) are every hit on a camera path;
    ``samples`` (p,) each pixel's sample count, which coverage is a share of. Ties keep the
    smaller id first, so the order never depends on the hits' order."""
    out = np.zeros((samples.shape[0], 2 * levels), np.float32)
    if pixel.size == 0:
        return out
    bits = np.asarray(ids, np.float32).view(np.uint32).astype(np.int64)
    key = np.asarray(pixel, np.int64) << 32 | bits
    unique, inverse = np.unique(key, return_inverse=True)
    coverage = np.bincount(inverse, weights=weight, minlength=unique.size)
    at = unique >> 32
    coverage = coverage / samples[at]
    order = np.lexsort((unique & _MASK32, -coverage, at))  # by pixel, then coverage, then id
    at, unique, coverage = at[order], unique[order], coverage[order]
    first = np.searchsorted(at, at)  # each pixel's first row in the sorted order
    rank = np.arange(at.size) - first
    keep = rank < levels
    chosen_ids = (unique[keep] & _MASK32).astype(np.uint32).view(np.float32)
    out[at[keep], 2 * rank[keep]] = chosen_ids
    out[at[keep], 2 * rank[keep] + 1] = coverage[keep]
    return out
