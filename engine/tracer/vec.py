"""Elementwise vector helpers on (n, 3) arrays.

Written out per component (no BLAS, no reductions), so a ray's result never
depends on how many other rays share its batch: this is what keeps images
bit-identical across tile sizes and thread counts.
"""

from __future__ import annotations

import numpy as np


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise dot product over the last axis, e.g. (n, 3) x (n, 3) -> (n,)."""
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]


def rows(a: np.ndarray, index: np.ndarray) -> np.ndarray:
    """``a[index]`` for integer ``index`` along the first axis; ``np.take`` copies rows of
    a 2-D or 3-D array three to four times faster than fancy indexing."""
    return np.take(a, index, axis=0)


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.stack(
        [
            a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
            a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
            a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0],
        ],
        axis=-1,
    )


def components(a: np.ndarray) -> np.ndarray:
    """Vectors (n, 3) as a contiguous component-major array (3, n).

    Sample batches are kept component-major: an operation between a row of
    components and a per-point array then runs over one contiguous loop, where
    the (n, 3) layout would loop over runs of three.
    """
    return np.ascontiguousarray(np.asarray(a).T)


def dot_components(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Dot product over the first axis of component-major arrays, e.g. (3, k, n) x (3, n)."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross_components(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product of component-major vectors (3, ...)."""
    return np.stack(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def norms(a: np.ndarray) -> np.ndarray:
    """Lengths of component-major vectors (3, ...)."""
    return np.sqrt(dot_components(a, a))


def scale(a: np.ndarray, s: np.ndarray) -> np.ndarray:
    """``a * s[..., None]`` for vectors a (..., 3) (or one vector (3,)) and scalars s (...),
    one component at a time: the same values, without numpy's inner loops over runs of
    three."""
    a, s = np.asarray(a), np.asarray(s)
    shape = (*s.shape, 3) if a.ndim == 1 else a.shape  # s matches a's rows or is a scalar
    out = np.empty(shape, np.result_type(a, s))
    for c in range(3):
        np.multiply(a[..., c], s, out=out[..., c])
    return out


def divide(a: np.ndarray, s: np.ndarray) -> np.ndarray:
    """``a / s[..., None]``, one component at a time (see :func:`scale`)."""
    out = np.empty(a.shape, np.result_type(a, s))
    for c in range(3):
        np.divide(a[..., c], s, out=out[..., c])
    return out


def select(mask: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.where(mask[..., None], a, b)`` for vectors (..., 3), one component at a time."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape), np.result_type(a, b))
    for c in range(3):
        out[..., c] = np.where(mask, a[..., c], b[..., c])
    return out


def finite_nonzero(a: np.ndarray) -> np.ndarray:
    """(...,) bool: the vectors (..., 3) that are finite and not zero, one component at a
    time (a NaN or infinite component makes the sum of magnitudes fail both tests)."""
    size = np.abs(a[..., 0]) + np.abs(a[..., 1]) + np.abs(a[..., 2])
    return (size > 0.0) & (size < np.inf)


def length(a: np.ndarray) -> np.ndarray:
    return np.sqrt(dot(a, a))


def normalize(a: np.ndarray, fallback: np.ndarray | None = None) -> np.ndarray:
    """Unit vectors; zero-length rows become ``fallback`` (default +Z) instead of NaN."""
    n = length(a)
    ok = n > 0.0
    if ok.all():
        return divide(a, n)
    out = divide(a, np.where(ok, n, 1.0))
    if fallback is None:
        fallback = np.array([0.0, 0.0, 1.0])
    return select(ok, out, fallback)


def apply_linear(m: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``m @ v`` for every row of v, with m a 3x3 (or the 3x3 part of a 4x4)."""
    v = np.asarray(v)
    out = np.empty((*v.shape[:-1], 3), np.result_type(v, m))
    for c in range(3):
        out[..., c] = v[..., 0] * m[c, 0] + v[..., 1] * m[c, 1] + v[..., 2] * m[c, 2]
    return out


def apply_point(m: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Affine 4x4 ``m`` applied to points (n, 3)."""
    return apply_linear(m, p) + m[:3, 3]


def orthonormal_basis(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit tangents completing unit normals (n, 3) to a right-handed frame (Duff et al.)."""
    sign = np.where(n[..., 2] >= 0.0, 1.0, -1.0)
    a = -1.0 / (sign + n[..., 2])
    b = n[..., 0] * n[..., 1] * a
    t = np.stack([1.0 + sign * n[..., 0] ** 2 * a, sign * b, -sign * n[..., 0]], axis=-1)
    s = np.stack([b, sign + n[..., 1] ** 2 * a, -n[..., 1]], axis=-1)
    return t, s


def interpolate(bary: tuple[np.ndarray, np.ndarray, np.ndarray], corners: np.ndarray) -> np.ndarray:
    """``b0 c0 + b1 c1 + b2 c2`` per row for barycentrics (3 x (n,)) and per-corner values
    (n, 3, k): (n, k), float64."""
    out = np.empty((corners.shape[0], corners.shape[2]))
    for c in range(corners.shape[2]):
        out[:, c] = bary[0] * corners[:, 0, c] + bary[1] * corners[:, 1, c]
        out[:, c] += bary[2] * corners[:, 2, c]
    return out


def of_rows(rows: np.ndarray, which: np.ndarray, cosine: np.ndarray) -> np.ndarray:
    """``rows[which]`` (rows of values at cosines evenly over [0, 1], ``which`` (n,)) at
    ``cosine`` ((n,) or (k, n)), linear between the rows' cosines."""
    nodes = rows.shape[1]
    x = np.clip(cosine, 0.0, 1.0) * (nodes - 1)
    j = np.minimum(x.astype(np.int64), nodes - 2)
    t = x - j
    at = np.asarray(which, np.int64) * nodes + j
    flat = rows.reshape(-1)
    return flat[at] * (1.0 - t) + flat[at + 1] * t


def cofactor_matrix(m3: np.ndarray) -> np.ndarray:
    """``|det| * inverse-transpose`` of a 3x3 (its cofactors, sign-corrected).

    Maps outward normals to outward normals like the inverse transpose, but
    stays finite for a zero-scale instance: scaled to zero on one axis, the
    faces that survive get the limit normal along that axis; on two or three
    axes every triangle is degenerate and dropped.
    """
    a, b, c = m3[:, 0], m3[:, 1], m3[:, 2]
    cofactors = np.stack([np.cross(b, c), np.cross(c, a), np.cross(a, b)], axis=1)
    return cofactors * (-1.0 if np.linalg.det(m3) < 0.0 else 1.0)
