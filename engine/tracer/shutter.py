"""Motion blur: the scene at several instants of the shutter, each camera sample seeing one.

The caller (the Blender sync) evaluates the scene at ``count`` instants, the
centres of equal parts of the shutter interval, earliest first. Camera sample j
of a pixel sees instant ``floor(count * frac(vdc(j) + r))``, where vdc is the
base-2 radical inverse (van der Corput) and r a per-pixel rotation from the
sample hash: any power-of-two prefix of a pixel's samples spreads evenly over the
shutter (8 samples over 8 instants see each once), and neighbouring pixels start
at different instants, so too few samples show as noise, not as bands. The
instant depends only on (pixel, sample), never on tiles or threads.
"""

from __future__ import annotations

from dataclasses import fields

import numpy as np

from .sampling import TIME_DIMENSION, hash_uniform
from .scene import Camera, Scene


def radical_inverse_2(index: np.ndarray) -> np.ndarray:
    """The base-2 radical inverse of non-negative integers below 2^32, float64 in [0, 1)."""
    x = np.asarray(index).astype(np.uint32)
    for shift, mask in ((16, 0x0000FFFF), (8, 0x00FF00FF), (4, 0x0F0F0F0F), (2, 0x33333333)):
        s, m = np.uint32(shift), np.uint32(mask)
        x = ((x & m) << s) | ((x >> s) & m)
    s, m = np.uint32(1), np.uint32(0x55555555)
    x = ((x & m) << s) | ((x >> s) & m)
    return x.astype(np.float64) * (1.0 / 4294967296.0)


def shutter_instants(pixel: np.ndarray, sample: np.ndarray, count: int, seed: int) -> np.ndarray:
    """Which of ``count`` instants each camera sample (global pixel index, sample index)
    sees, int64 in [0, count)."""
    u = radical_inverse_2(sample) + hash_uniform(pixel, 0, TIME_DIMENSION, seed)
    u -= u >= 1.0
    return np.minimum((u * count).astype(np.int64), count - 1)


def instant_times(open_frame: float, close_frame: float, count: int) -> list[float]:
    """Frame times (frames, fractional) of ``count`` instants: the centres of equal parts
    of the shutter interval [open_frame, close_frame]."""
    step = (close_frame - open_frame) / count
    return [open_frame + (k + 0.5) * step for k in range(count)]


def scenes_match(a: Scene, b: Scene) -> bool:
    """Whether two instants show the same scene: camera, mesh vertices, normals and
    placements, spheres and lights all equal, so blurring between them changes nothing."""
    lens = [f.name for f in fields(Camera) if f.name != "matrix"]
    if not np.array_equal(a.camera.matrix, b.camera.matrix) or any(
        getattr(a.camera, name) != getattr(b.camera, name) for name in lens
    ):
        return False
    if len(a.meshes) != len(b.meshes) or len(a.lights) != len(b.lights):
        return False
    for ma, mb in zip(a.meshes, b.meshes, strict=True):
        if not (
            _same_arrays(ma.vertices, mb.vertices)
            and _same_arrays(ma.triangles, mb.triangles)
            and _same_arrays(ma.instances, mb.instances)
            and _same_arrays(ma.corner_normals, mb.corner_normals)
        ):
            return False
    sa, sb = a.spheres, b.spheres
    if not (_same_arrays(sa.centers, sb.centers) and _same_arrays(sa.radii, sb.radii)):
        return False
    return all(
        np.array_equal(la.matrix, lb.matrix) for la, lb in zip(a.lights, b.lights, strict=True)
    )


def _same_arrays(a: np.ndarray | None, b: np.ndarray | None) -> bool:
    if a is None or b is None:
        return a is b
    return np.array_equal(a, b)
