"""Blender's Noise Texture (3D, fBm) and Wave Texture, as Cycles evaluates them,
vectorised over points.

Perlin gradient noise on the integer lattice, each corner's gradient picked by Bob
Jenkins' lookup3 hash of the cell (``hash_uint3``), blended by the quintic fade
6t^5 - 15t^4 + 10t^3 and scaled by 0.982 into about [-1, 1] (``snoise``). The fractal
sums ``int(detail) + 1`` octaves, each ``lacunarity`` times finer and ``roughness``
times weaker, blending in one more octave by the fraction of ``detail``; normalised it
maps into [0, 1]. Distortion moves the point by noise at offsets seeded by hashes of
floats, and the Color output takes the fractal at two more such offsets. Coordinates
repeat every 1e5 on each side of 0 (Cycles' precision guard, a C fmod). Integer arithmetic is uint32, as in Cycles;
the rest float64 (Cycles computes in float32: values agree to about 1e-6).
"""

from __future__ import annotations

import numpy as np

_U32 = np.uint32
NOISE_SCALE_3D = 0.9820  # remaps 3D Perlin noise to about [-1, 1] (OSL's measured factor)
PERIOD = 100000.0  # noise repeats every this many units on each axis
MAX_DETAIL = 15.0  # Cycles clamps Detail to [0, 15]


def _rot(x: np.ndarray, k: int) -> np.ndarray:
    return (x << _U32(k)) | (x >> _U32(32 - k))


def _final(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """lookup3's final mix of three uint32 words; returns c."""
    c = (c ^ b) - _rot(b, 14)
    a = (a ^ c) - _rot(c, 11)
    b = (b ^ a) - _rot(a, 25)
    c = (c ^ b) - _rot(b, 16)
    a = (a ^ c) - _rot(c, 4)
    b = (b ^ a) - _rot(a, 14)
    return (c ^ b) - _rot(b, 24)


def _mix(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> tuple:
    """lookup3's mix of three uint32 words: six rounds of x = (x - z) ^ rot(z, k), z += y,
    the words' roles turning by one each round (back where they began after six)."""
    for k in (4, 6, 8, 16, 19, 4):
        a = (a - c) ^ _rot(c, k)
        c = c + b
        a, b, c = b, c, a
    return a, b, c


def hash_uint(kx: np.ndarray) -> np.ndarray:
    """lookup3 of one uint32 word (Cycles' ``hash_uint``)."""
    start = _U32(0xDEADBEEF + (1 << 2) + 13)
    with np.errstate(over="ignore"):
        a = np.asarray(kx, _U32) + start
        return _final(a, np.full_like(a, start), np.full_like(a, start))


def hash_uint4(kx: np.ndarray, ky: np.ndarray, kz: np.ndarray, kw: np.ndarray) -> np.ndarray:
    """lookup3 of four uint32 words (Cycles' ``hash_uint4``)."""
    start = _U32(0xDEADBEEF + (4 << 2) + 13)
    with np.errstate(over="ignore"):
        a = np.asarray(kx, _U32) + start
        b = np.asarray(ky, _U32) + start
        c = np.asarray(kz, _U32) + start
        a, b, c = _mix(a, b, c)
        return _final(a + np.asarray(kw, _U32), b, c)


def hash_uint2(kx: np.ndarray, ky: np.ndarray) -> np.ndarray:
    """lookup3 of two uint32 words (Cycles' ``hash_uint2``)."""
    start = _U32(0xDEADBEEF + (2 << 2) + 13)
    with np.errstate(over="ignore"):
        a = np.asarray(kx, _U32) + start
        b = np.asarray(ky, _U32) + start
        return _final(a, b, np.full_like(a, start))


def hash_uint3(kx: np.ndarray, ky: np.ndarray, kz: np.ndarray) -> np.ndarray:
    """lookup3 of three uint32 words (Cycles' ``hash_uint3``)."""
    start = _U32(0xDEADBEEF + (3 << 2) + 13)
    with np.errstate(over="ignore"):
        a = np.asarray(kx, _U32) + start
        b = np.asarray(ky, _U32) + start
        c = np.asarray(kz, _U32) + start
        return _final(a, b, c)


def hash_float2_to_float(x: float, y: float) -> float:
    """Cycles' ``hash_float2_to_float``: the hash of two float32s' bits, in [0, 1]."""
    bits = np.array([x, y], np.float32).view(_U32)
    return float(hash_uint2(bits[:1], bits[1:])[0]) / float(0xFFFFFFFF)


def seed_offset(seed: float) -> np.ndarray:
    """Cycles' ``random_float3_offset``: a point in [100, 200]^3 picked by ``seed``."""
    return np.array([100.0 + hash_float2_to_float(seed, float(i)) * 100.0 for i in range(3)])


def _gradient_table() -> np.ndarray:
    """Perlin's gradients as Cycles' ``grad3`` picks them by the low 4 bits of a hash h:
    +-1 on u's axis (x for h < 8, else y) plus +-1 on v's (y for h < 4, x for h 12 and
    14, else z), negative where bits 0 and 1 say. (3, 16) float64, one row per axis."""
    table = np.zeros((3, 16))
    for h in range(16):
        u = 0 if h < 8 else 1
        v = 1 if h < 4 else (0 if h in (12, 14) else 2)
        table[u, h] += -1.0 if h & 1 else 1.0
        table[v, h] += -1.0 if h & 2 else 1.0
    return table


GRADIENTS = _gradient_table()


def _fade(t: np.ndarray) -> np.ndarray:
    return t * t * t * (t * (t * 6.0 - 15.0) + 10.0)


def _lerp(a: np.ndarray, b: np.ndarray, t: np.ndarray) -> np.ndarray:
    return a + t * (b - a)


def perlin(p: np.ndarray) -> np.ndarray:
    """3D Perlin noise (n,) at points ``p`` (n, 3), unscaled: the eight corners' gradients
    dotted with the offsets to them, blended by the faded fractions (x, then y, then z)."""
    cell = np.floor(p)
    f = [np.ascontiguousarray(p[:, a] - cell[:, a]) for a in range(3)]
    low = [np.ascontiguousarray(cell[:, a]).astype(np.int64).astype(_U32) for a in range(3)]
    with np.errstate(over="ignore"):
        ends = [(c, c + _U32(1)) for c in low]  # two's complement, as Cycles' int -> uint
    offsets = [(fa, fa - 1.0) for fa in f]
    gx, gy, gz = GRADIENTS

    def corner(dx: int, dy: int, dz: int) -> np.ndarray:
        h = hash_uint3(ends[0][dx], ends[1][dy], ends[2][dz]) & _U32(15)
        return gx[h] * offsets[0][dx] + gy[h] * offsets[1][dy] + gz[h] * offsets[2][dz]

    u, v, w = (_fade(fa) for fa in f)
    planes = []
    for dz in (0, 1):
        rows = [_lerp(corner(0, dy, dz), corner(1, dy, dz), u) for dy in (0, 1)]
        planes.append(_lerp(rows[0], rows[1], v))
    return _lerp(planes[0], planes[1], w)


def signed_noise(p: np.ndarray) -> np.ndarray:
    """Cycles' ``snoise_3d``: noise in about [-1, 1], repeating every PERIOD."""
    correction = 0.5 * (np.abs(p) >= 1e6)
    p = np.fmod(p, PERIOD) + correction
    return NOISE_SCALE_3D * perlin(p)


def fbm(
    p: np.ndarray,
    detail: float,
    roughness: float,
    lacunarity: float,
    normalize: bool,
    clamp: bool = True,
) -> np.ndarray:
    """Fractal Brownian motion of :func:`signed_noise` (n,) at points ``p`` (n, 3). With
    ``clamp`` (the Noise node's), Detail is held to [0, 15] and Roughness to >= 0; the
    Wave node's distortion takes them as they are, as Cycles does."""
    if clamp:
        detail = float(np.clip(detail, 0.0, MAX_DETAIL))
        roughness = max(float(roughness), 0.0)
    scale, amplitude, total_amplitude = 1.0, 1.0, 0.0
    total = np.zeros(p.shape[0])
    for _ in range(int(detail) + 1):
        total += amplitude * signed_noise(scale * p)
        total_amplitude += amplitude
        amplitude *= roughness
        scale *= lacunarity
    fraction = detail - np.floor(detail)
    with np.errstate(divide="ignore", invalid="ignore"):  # no octave (Detail < 0): NaN
        if fraction == 0.0:
            return 0.5 * total / total_amplitude + 0.5 if normalize else total
    finer = total + amplitude * signed_noise(scale * p)
    if normalize:
        with np.errstate(divide="ignore", invalid="ignore"):
            coarse = 0.5 * total / total_amplitude + 0.5
            finer = 0.5 * finer / (total_amplitude + amplitude) + 0.5
        return (1.0 - fraction) * coarse + fraction * finer
    return (1.0 - fraction) * total + fraction * finer


def noise_texture(
    p: np.ndarray,
    detail: float,
    roughness: float,
    lacunarity: float,
    distortion: float,
    normalize: bool,
    color: bool,
) -> np.ndarray:
    """The Noise Texture's Fac (n,) or, with ``color``, its Color (n, 3) at points ``p``
    (n, 3), already multiplied by the node's Scale."""
    if distortion != 0.0:
        moved = [signed_noise(p + seed_offset(float(i))) * distortion for i in range(3)]
        p = p + np.stack(moved, axis=1)
    value = fbm(p, detail, roughness, lacunarity, normalize)
    if not color:
        return value
    channels = [value] + [
        fbm(p + seed_offset(seed), detail, roughness, lacunarity, normalize) for seed in (3.0, 4.0)
    ]
    return np.stack(channels, axis=1)


WAVE_NUDGE = 1e-6  # Cycles moves wave coordinates by (p + 1e-6) * (1 - 1e-6)
BANDS_AXES = {"X": (1, 0, 0), "Y": (0, 1, 0), "Z": (0, 0, 1)}
RINGS_KEPT = {"X": (0, 1, 1), "Y": (1, 0, 1), "Z": (1, 1, 0), "SPHERICAL": (1, 1, 1)}


def wave(
    p: np.ndarray,
    kind: str,
    direction: str,
    profile: str,
    phase: float,
    distortion: float,
    detail: float,
    detail_scale: float,
    detail_roughness: float,
) -> np.ndarray:
    """Cycles' Wave Texture (n,) at points ``p`` (n, 3), already multiplied by the Scale.

    Bands run 20 units of phase per unit along an axis (10 along the diagonal x + y + z);
    rings 20 per unit of distance from an axis (or from the origin). Distortion adds
    ``distortion`` times a normalised fBm of the point in [-1, 1] (lacunarity 2); the
    profile maps the phase to 1/2 - cos(n)/2, a saw n / 2 pi mod 1, or a triangle."""
    p = (p + WAVE_NUDGE) * (1.0 - WAVE_NUDGE)
    if kind == "BANDS":
        if direction == "DIAGONAL":
            n = p.sum(axis=1) * 10.0
        else:
            n = p @ np.asarray(BANDS_AXES[direction], np.float64) * 20.0
    else:
        kept = p * np.asarray(RINGS_KEPT[direction], np.float64)
        n = np.sqrt((kept * kept).sum(axis=1)) * 20.0
    n = n + phase
    if distortion != 0.0:
        turbulence = fbm(p * detail_scale, detail, detail_roughness, 2.0, True, clamp=False)
        n = n + distortion * (turbulence * 2.0 - 1.0)
    if profile == "SIN":
        return 0.5 + 0.5 * np.sin(n - 0.5 * np.pi)
    n = n / (2.0 * np.pi)
    if profile == "SAW":
        return n - np.floor(n)
    return np.abs(n - np.floor(n + 0.5)) * 2.0
