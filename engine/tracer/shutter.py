"""Motion blur: the scene at several instants of the shutter, each camera sample seeing one.

The caller (the Blender sync) evaluates the scene at ``count`` instants, the
centres of equal parts of the shutter interval, earliest first. Camera sample j
of a pixel sees instant ``floor(count * frac((j + 0.5) g + r))``: a Kronecker
sequence with g the first generator of Roberts' R3 sequence (1/phi, phi the
positive root of x^4 = x + 1), rotated per pixel by r from the sample hash. Among
the candidates measured (base-2 radical inverse, golden ratio, sqrt 2 - 1, R3's
and R4's other generators, random points) it gave the lowest joint L2-star
discrepancy with the pixel filter's R2 points and the lens's R4 points at 16 to
64 samples; the radical inverse, which gives each pixel every instant exactly
once, ties the instant to the sample index modulo the instant count and so to a
narrow strip of the filter's offsets (blurred edges 20-40 % noisier). A pixel's
samples still spread evenly: 8 samples over 8 instants see each at most twice,
64 over 64 at most twice. Neighbouring pixels start at different instants, so too
few samples show as noise, not as bands. The instant depends only on (pixel,
sample), never on tiles or threads.
"""

from __future__ import annotations

from dataclasses import fields, replace

import numpy as np

from .memory import BAKED_TRIANGLE_BYTES, affordable
from .sampling import TIME_DIMENSION, hash_uniform
from .scene import Camera, Mesh, Scene

_R3_PHI = 1.2207440846057596
TIME_GENERATOR = 1.0 / _R3_PHI


def shutter_instants(pixel: np.ndarray, sample: np.ndarray, count: int, seed: int) -> np.ndarray:
    """Which of ``count`` instants each camera sample (global pixel index, sample index)
    sees, int64 in [0, count), each equally often."""
    u = (np.asarray(sample, np.float64) + 0.5) * TIME_GENERATOR
    u -= np.floor(u)
    u += hash_uniform(pixel, 0, TIME_DIMENSION, seed)
    u -= u >= 1.0
    return np.minimum((u * count).astype(np.int64), count - 1)


def instant_times(
    open_frame: float, close_frame: float, count: int, openness: np.ndarray | None = None
) -> list[float]:
    """Frame times (fractional) of ``count`` instants of the shutter [open_frame, close_frame]:
    the centres of equal parts of it, or, with ``openness`` (the shutter curve sampled
    evenly over the interval, how far the shutter is open), the quantiles that split the
    exposure into equal parts, as Cycles draws time through the curve's inverse CDF."""
    fractions = (np.arange(count) + 0.5) / count
    if openness is not None:
        weight = np.abs(np.asarray(openness, np.float64))
        steps = np.concatenate([[0.0], np.cumsum(0.5 * (weight[1:] + weight[:-1]))])
        if steps[-1] > 0.0:
            grid = np.linspace(0.0, 1.0, weight.size)
            fractions = np.interp(fractions, steps / steps[-1], grid)
        else:  # a shutter that never opens: Cycles takes every sample at its close
            fractions = np.ones(count)
    return [float(open_frame + f * (close_frame - open_frame)) for f in fractions]


SPHERE_PROXY_TRIANGLES = 12  # the bounding boxes Embree finds many analytic spheres by


def scene_triangles(scene: Scene) -> int:
    """Triangles the scene bakes into, every instance counted (and each analytic sphere's
    proxy box)."""
    meshes = sum(len(mesh.triangles) * len(mesh.instances) for mesh in scene.meshes)
    return meshes + SPHERE_PROXY_TRIANGLES * len(scene.spheres.radii)


def affordable_instants(count: int, triangles: int, available: int | None) -> int:
    """How many of ``count`` instants, each baking ``triangles`` triangles, fit in
    ``MEMORY_SHARE`` of ``available`` bytes (all of them when that is unknown); at least 1.
    Each is counted with a BVH of its own, an upper bound where still geometry shares one."""
    if triangles == 0:
        return count
    return max(1, affordable(count, BAKED_TRIANGLE_BYTES * triangles, available))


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
    if not all(meshes_match(ma, mb) for ma, mb in zip(a.meshes, b.meshes, strict=True)):
        return False
    sa, sb = a.spheres, b.spheres
    if not (_same_arrays(sa.centers, sb.centers) and _same_arrays(sa.radii, sb.radii)):
        return False
    return all(
        np.array_equal(la.matrix, lb.matrix) for la, lb in zip(a.lights, b.lights, strict=True)
    )


def meshes_match(a: Mesh, b: Mesh) -> bool:
    """Whether two meshes bake into the same triangles: vertices, triangles, materials,
    normals, texture coordinates, placements and ray visibility all equal."""
    flags = ("visible_to_camera", "casts_shadows", "visible_to_glossy", "visible_to_transmission")
    return (
        _same_arrays(a.vertices, b.vertices)
        and _same_arrays(a.triangles, b.triangles)
        and _same_arrays(a.material_ids, b.material_ids)
        and _same_arrays(a.instances, b.instances)
        and _same_arrays(a.corner_normals, b.corner_normals)
        and _same_arrays(a.corner_uvs, b.corner_uvs)
        and _same_arrays(a.corner_colors, b.corner_colors)
        and _same_arrays(a.corner_hair, b.corner_hair)
        and _same_arrays(a.corner_tangents, b.corner_tangents)
        and _same_arrays(a.undeformed, b.undeformed)
        and _same_spaces(a.texture_space, b.texture_space)
        and all(getattr(a, flag) == getattr(b, flag) for flag in flags)
    )


def still_first(instants: list[Scene]) -> tuple[list[Scene], int]:
    """The instants with the meshes that are the same in all of them moved to the front
    (in order, then the moving ones), and how many those are; 0 when the instants hold
    different numbers of meshes."""
    counts = {len(scene.meshes) for scene in instants}
    if len(instants) < 2 or len(counts) != 1:
        return list(instants), 0
    first = instants[0].meshes
    still = [
        all(meshes_match(mesh, other.meshes[i]) for other in instants[1:])
        for i, mesh in enumerate(first)
    ]
    order = [i for i, s in enumerate(still) if s] + [i for i, s in enumerate(still) if not s]
    ordered = [replace(scene, meshes=[scene.meshes[i] for i in order]) for scene in instants]
    return ordered, sum(still)


def _same_spaces(a: tuple | None, b: tuple | None) -> bool:
    """Whether two texture spaces (location, size) are equal (or both None)."""
    if a is None or b is None:
        return a is b
    return all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))


def _same_arrays(a: np.ndarray | None, b: np.ndarray | None) -> bool:
    if a is None or b is None:
        return a is b
    return np.array_equal(a, b)
