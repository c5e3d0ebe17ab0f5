"""Embree (embreex) behind one small interface that hides its traps.

embreex facts this module relies on (checked against embreex 4.4):
- ``run(..., query='OCCLUDED', output=1)`` returns uninitialised arrays, so
  occlusion queries never ask for ``output``;
- a float32 ``dists`` array is overwritten in place with ``tfar``, so the caller's
  array is never passed, only a fresh copy;
- float64 inputs raise ``ValueError``: everything is converted to contiguous
  float32 here;
- ``u, v, Ng`` are garbage where nothing was hit: they are read only where
  ``primID >= 0``;
- there is no ``tnear``: a ray starting on a triangle hits it at ``t = 0``
  (see :mod:`engine.tracer.spawn` for the origin offsets that this forces);
- scenes are built in robust (watertight) mode and committed before any thread
  can race on the lazy commit inside ``run``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .errors import SceneError

NO_HIT = -1


def _embreex():
    try:
        from embreex import mesh_construction, rtcore_scene
    except ImportError as exc:  # pragma: no cover - depends on the installation
        raise SceneError(
            "the Whitted engine needs the 'embreex' package (Intel Embree); "
            f"it could not be imported: {exc}"
        ) from exc
    return rtcore_scene, mesh_construction


@dataclass
class Hits:
    """Closest hits of a batch of rays; ``prim`` is NO_HIT where nothing was hit."""

    t: np.ndarray  # (n,) float64, in units of the direction's length; inf on a miss
    prim: np.ndarray  # (n,) int64 triangle index into the baked table
    u: np.ndarray  # (n,) float64 barycentric of vertex 1 (0 on a miss)
    v: np.ndarray  # (n,) float64 barycentric of vertex 2 (0 on a miss)


def _as_f32(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float32)


class EmbreeTriangles:
    """One committed robust Embree scene over a set of triangles (float32 vertices)."""

    def __init__(self, vertices32: np.ndarray, ids: np.ndarray) -> None:
        rtcore_scene, mesh_construction = _embreex()
        self.ids = np.asarray(ids, np.int64)  # local primID -> baked triangle index
        self.scene = rtcore_scene.EmbreeScene(robust=True)
        mesh_construction.TriangleMesh(self.scene, _as_f32(vertices32))
        self.scene.run(np.zeros((1, 3), np.float32), np.ones((1, 3), np.float32), dists=0.0)

    def intersect(self, origins: np.ndarray, directions: np.ndarray, tfar: np.ndarray) -> Hits:
        n = origins.shape[0]
        out = self.scene.run(
            _as_f32(origins), _as_f32(directions), dists=np.array(tfar, np.float32), output=1
        )
        local = out["primID"].astype(np.int64)
        hit = local >= 0
        prim = np.full(n, NO_HIT, np.int64)
        prim[hit] = self.ids[local[hit]]
        t = np.where(hit, out["tfar"].astype(np.float64), np.inf)
        u = np.where(hit, out["u"].astype(np.float64), 0.0)
        v = np.where(hit, out["v"].astype(np.float64), 0.0)
        return Hits(t, prim, u, v)

    def occluded(self, origins: np.ndarray, directions: np.ndarray, tfar: np.ndarray) -> np.ndarray:
        ids = self.scene.run(
            _as_f32(origins),
            _as_f32(directions),
            dists=np.array(tfar, np.float32),
            query="OCCLUDED",
        )
        return ids >= 0


class Accelerator:
    """Embree scenes per ray kind (camera, shadow, reflection, refraction).

    Kinds whose visible triangle sets are identical share one scene, so the
    common case (everything visible to every ray) builds a single BVH.
    ``recorder``, when set, receives ``(query, scene, origins, directions, tfar)``
    for every Embree call, so a benchmark can replay exactly the same rays
    through raw embreex.
    """

    def __init__(self, vertices32: np.ndarray, visible: dict[str, np.ndarray]) -> None:
        self.recorder: Callable[..., None] | None = None
        self.by_kind: dict[str, EmbreeTriangles | None] = {}
        built: list[tuple[np.ndarray, EmbreeTriangles | None]] = []
        for kind, mask in visible.items():
            for other_mask, scene in built:
                if np.array_equal(mask, other_mask):
                    self.by_kind[kind] = scene
                    break
            else:
                ids = np.flatnonzero(mask)
                scene = EmbreeTriangles(vertices32[ids], ids) if ids.size else None
                built.append((mask, scene))
                self.by_kind[kind] = scene

    def intersect(
        self, kind: str, origins: np.ndarray, directions: np.ndarray, tfar: np.ndarray
    ) -> Hits:
        scene = self.by_kind.get(kind)
        n = origins.shape[0]
        if scene is None or n == 0:
            z = np.zeros(n)
            return Hits(np.full(n, np.inf), np.full(n, NO_HIT, np.int64), z, z.copy())
        if self.recorder is not None:
            self.recorder("INTERSECT", scene.scene, origins, directions, tfar)
        return scene.intersect(origins, directions, tfar)

    def occluded(
        self, origins: np.ndarray, directions: np.ndarray, tfar: np.ndarray, kind: str = "shadow"
    ) -> np.ndarray:
        scene = self.by_kind.get(kind)
        if scene is None or origins.shape[0] == 0:
            return np.zeros(origins.shape[0], bool)
        if self.recorder is not None:
            self.recorder("OCCLUDED", scene.scene, origins, directions, tfar)
        return scene.occluded(origins, directions, tfar)
