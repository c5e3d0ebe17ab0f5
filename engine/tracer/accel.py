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
  can race on the lazy commit inside ``run``;
- even robust mode lets a few rays aimed exactly at a shared vertex slip through
  a closed mesh (0.01-0.5 % of them; Embree issues #174, #181, #188, #381): rays
  the caller knows must hit something can be re-cast once, see
  :meth:`Accelerator.intersect`.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .errors import SceneError
from .vec import dot, orthonormal_basis

NO_HIT = -1
# A missed must-hit ray is re-cast once, turned by this angle (16 float32 ulps of a unit
# direction, about 1.9e-6 rad). Vertex-aimed rays inside a closed jittered sphere: 4 ulps
# left 9-15 of 400 000 missed, 16 ulps 0-2.
RETRY_TURN_RAD = 16 * 2.0**-23
# Rays starting more than this many bounding-box diagonals from the triangles are moved up to
# just short of the box (this fraction of a diagonal) before Embree sees them: see approach().
APPROACH_FACTOR = 16.0
APPROACH_MARGIN = 1e-2


_DEVICE_LOCK = threading.Lock()
_SHARED_LOCK = threading.Lock()  # guards the still parts shared between instants
_device = None  # the process's one Embree device, made on first use


def _embreex():
    """embreex's scene and mesh modules and the shared Embree device.

    Every scene is built on one device: embreex makes a device per scene
    otherwise, and crashes once about a thousand of them are alive.
    """
    try:
        from embreex import mesh_construction, rtcore, rtcore_scene
    except ImportError as exc:  # pragma: no cover - depends on the installation
        raise SceneError(
            "the Whitted engine needs the 'embreex' package (Intel Embree); "
            f"it could not be imported: {exc}"
        ) from exc
    global _device
    with _DEVICE_LOCK:
        if _device is None:
            _device = rtcore.EmbreeDevice()
    return rtcore_scene, mesh_construction, _device


@dataclass
class Hits:
    """Closest hits of a batch of rays; ``prim`` is NO_HIT where nothing was hit."""

    t: np.ndarray  # (n,) float64, in units of the direction's length; inf on a miss
    prim: np.ndarray  # (n,) int64 triangle index into the baked table
    u: np.ndarray  # (n,) float64 barycentric of vertex 1 (0 on a miss)
    v: np.ndarray  # (n,) float64 barycentric of vertex 2 (0 on a miss)
    retried: int = 0  # extra casts of missed rays (see Accelerator.retry_misses)

    @classmethod
    def misses(cls, n: int) -> Hits:
        """``n`` rays that hit nothing."""
        return cls(np.full(n, np.inf), np.full(n, NO_HIT, np.int64), np.zeros(n), np.zeros(n))


def _as_f32(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float32)


def turned(directions: np.ndarray, angle: float = RETRY_TURN_RAD) -> np.ndarray:
    """``directions`` (n, 3) turned by ``angle`` (radians, small) about a fixed perpendicular.

    Lengths are kept (to angle^2 / 2), so distances along the turned ray stay in the
    caller's units.
    """
    d = np.asarray(directions, np.float64)
    length = np.sqrt(dot(d, d))
    tangent, _ = orthonormal_basis(d / np.maximum(length, 1e-300)[:, None])
    return d + (angle * length)[:, None] * tangent


def _pick(take_b: np.ndarray, a: Hits, b: Hits) -> Hits:
    """Per ray ``b``'s hit where ``take_b``, ``a``'s elsewhere."""
    return Hits(
        np.where(take_b, b.t, a.t),
        np.where(take_b, b.prim, a.prim),
        np.where(take_b, b.u, a.u),
        np.where(take_b, b.v, a.v),
    )


def _nearer(a: Hits, b: Hits) -> Hits:
    """Per ray the nearer of two hits (``a`` at equal distances)."""
    return _pick((b.prim != NO_HIT) & (b.t < a.t), a, b)


def _nearer_where_both_hit(a: Hits, b: Hits) -> Hits:
    """Per ray the nearer of two hits where both rays hit, a miss elsewhere."""
    both = (a.prim != NO_HIT) & (b.prim != NO_HIT)
    return _pick(~both, _nearer(a, b), Hits.misses(a.t.shape[0]))


class _Bounded:
    """Triangles inside an axis-aligned box ``lo``, ``hi`` (float64): where rays from far
    away should start, and which rays can reach them."""

    lo: np.ndarray
    hi: np.ndarray

    def approach(
        self, origins: np.ndarray, directions: np.ndarray, tfar: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Where each ray should start before it is cast: ``(start, step)``.

        Embree's edge tests work on vertex-minus-origin vectors in float32: seen from
        a million times their size away, facets lose their shape and a few rays slip
        through a closed mesh (a 64 x 32 UV sphere of radius 1 at 1e5: 3 in 10 000).
        Rays that start more than ``APPROACH_FACTOR`` box diagonals from the triangles'
        bounding box therefore start just short of it instead, at a float32 point
        ``step`` along the ray (the caller adds it back to ``t``); every other ray has
        ``step = 0``. A far ray that cannot reach the box within ``tfar`` gets
        ``step = inf``: it cannot hit and need not be cast.
        """
        step = np.zeros(origins.shape[0])
        diag = float(np.linalg.norm(self.hi - self.lo))
        reach = APPROACH_FACTOR * diag / np.sqrt(3.0)  # a cube inside the far-away limit
        near_box = step.size == 0 or all(
            origins[:, k].min() >= self.lo[k] - reach and origins[:, k].max() <= self.hi[k] + reach
            for k in range(3)
        )
        if near_box:
            return origins, step  # every ray starts near the triangles (all secondary rays do)
        gap = np.maximum(np.maximum(self.lo - origins, origins - self.hi), 0.0)
        far = np.flatnonzero(dot(gap, gap) > (APPROACH_FACTOR * diag) ** 2)
        if far.size == 0:
            return origins, step
        o, d = origins[far], directions[far]
        scale = float(np.abs(np.concatenate([self.lo, self.hi])).max())
        margin = max(APPROACH_MARGIN * diag, 8.0 * float(np.spacing(np.float32(scale))))
        ahead = self._box_entry(o, d) - margin
        reaches = np.isfinite(ahead) & (ahead < tfar[far])
        ahead = np.where(reaches, np.maximum(ahead, 0.0), 0.0)
        moved = (o + ahead[:, None] * d).astype(np.float32).astype(np.float64)
        # The distance to the rounded start, so t stays consistent with the hit point.
        exact = dot(moved - o, d) / dot(d, d)
        start = np.array(origins, np.float64, copy=True)
        start[far] = moved
        step[far] = np.where(reaches, exact, np.inf)
        return start, step

    def _box_entry(
        self, origins: np.ndarray, directions: np.ndarray, margin: float = 0.0
    ) -> np.ndarray:
        """Distance along each ray to the bounding box grown by ``margin`` (float64 slab
        test): negative from inside, inf on a miss."""
        lo, hi = self.lo - margin, self.hi + margin
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            inv = 1.0 / directions
            t0, t1 = (lo - origins) * inv, (hi - origins) * inv
        near_k, far_k = np.minimum(t0, t1), np.maximum(t0, t1)
        near = np.fmax(np.fmax(near_k[:, 0], near_k[:, 1]), near_k[:, 2])
        far = np.fmin(np.fmin(far_k[:, 0], far_k[:, 1]), far_k[:, 2])
        return np.where((near <= far) & (far >= 0.0), near, np.inf)

    def crosses_bounds(
        self, origins: np.ndarray, directions: np.ndarray, tfar: np.ndarray
    ) -> np.ndarray:
        """(n,) bool: the ray segments meet the triangles' bounding box (with a margin of
        a few float32 steps of the box's size)."""
        margin = 1e-5 * (np.abs(self.lo).max() + np.abs(self.hi).max()) + 1e-30
        entry = self._box_entry(origins, directions, margin)
        return (entry < np.inf) & (entry <= tfar)


class EmbreeTriangles(_Bounded):
    """One committed robust Embree scene over a set of triangles (float32 vertices): their
    corners (k, 3, 3), or with ``corner_index`` (k, 3) rows of the points ``vertices32``
    (p, 3), which embreex copies into Embree 2.4 times faster when corners share points
    (it copies element by element: 2.8 us per triangle as corners). Both give Embree the
    same triangles in the same order."""

    def __init__(
        self, vertices32: np.ndarray, ids: np.ndarray, corner_index: np.ndarray | None = None
    ) -> None:
        rtcore_scene, mesh_construction, device = _embreex()
        self.ids = np.asarray(ids, np.int64)  # local primID -> baked triangle index
        self.robust = True  # watertight mode: Embree's Pluecker test, conservative traversal
        self.scene = rtcore_scene.EmbreeScene(device, robust=self.robust)
        points = np.asarray(vertices32).reshape(-1, 3)
        if corner_index is not None:  # only the points these triangles use, renumbered
            used = np.zeros(points.shape[0], bool)
            used[np.asarray(corner_index).reshape(-1)] = True
            renumbered = np.cumsum(used, dtype=np.int64) - 1
            corner_index = renumbered[corner_index].astype(np.int32)
            points = points[used]
        self.lo = points.min(axis=0).astype(np.float64)  # float32 bounds are exact ones
        self.hi = points.max(axis=0).astype(np.float64)
        if corner_index is None:
            mesh_construction.TriangleMesh(self.scene, _as_f32(vertices32))
        else:
            mesh_construction.TriangleMesh(self.scene, _as_f32(points), corner_index)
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


class TriangleSet(_Bounded):
    """The Embree scenes that together hold the triangles one kind of ray can hit: one
    scene, or with motion blur a scene of what stays still (shared by every instant of
    the shutter) and one of what moves."""

    def __init__(self, parts: tuple[EmbreeTriangles, ...]) -> None:
        self.parts = parts
        self.lo = np.min([part.lo for part in parts], axis=0)
        self.hi = np.max([part.hi for part in parts], axis=0)
        self.robust = all(part.robust for part in parts)


class Accelerator:
    """Embree scenes per ray kind (camera, shadow, reflection, refraction).

    Kinds whose visible triangle sets are identical share one scene, so the
    common case (everything visible to every ray) builds a single BVH. With
    ``static_count`` the first that many triangles are the same in every instant of
    the shutter: their Embree scenes come from (and go into) ``shared``, keyed by the
    triangles they hold, so each instant builds only what moves.
    ``indexed``, when given, is the same triangles as placed points (p, 3) float32 and
    their rows (m, 3), which Embree is given instead of the corners (faster to copy in).
    ``recorder``, when set, receives ``(query, scene, origins, directions, tfar)``
    for every Embree call (query ``INTERSECT``, ``RETRY`` for re-cast misses, or
    ``OCCLUDED``), so a benchmark can replay exactly the same rays through raw
    embreex.
    """

    def __init__(
        self,
        vertices32: np.ndarray,
        visible: dict[str, np.ndarray],
        static_count: int = 0,
        shared: dict[bytes, EmbreeTriangles] | None = None,
        indexed: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> None:
        self.recorder: Callable[..., None] | None = None
        self.by_kind: dict[str, TriangleSet | None] = {}
        shared = {} if shared is None else shared
        built: dict[bytes, TriangleSet | None] = {}  # packed mask -> its scene
        for kind, mask in visible.items():
            packed = np.packbits(np.asarray(mask, bool)).tobytes()
            if packed in built:
                self.by_kind[kind] = built[packed]
            else:
                parts = []
                still = np.flatnonzero(mask[:static_count])
                if still.size:
                    key = still.tobytes()
                    with _SHARED_LOCK:  # instants' integrators may be built concurrently
                        if key not in shared:
                            shared[key] = self._triangles(vertices32, indexed, still)
                        parts.append(shared[key])
                moving = np.flatnonzero(mask[static_count:]) + static_count
                if moving.size:
                    parts.append(self._triangles(vertices32, indexed, moving))
                scene = TriangleSet(tuple(parts)) if parts else None
                built[packed] = scene
                self.by_kind[kind] = scene

    @staticmethod
    def _triangles(vertices32, indexed, rows: np.ndarray) -> EmbreeTriangles:
        """An Embree scene of the triangles ``rows``: indexed into the points when given."""
        if indexed is None:
            return EmbreeTriangles(vertices32[rows], rows)
        points32, corner_index = indexed
        return EmbreeTriangles(points32, rows, corner_index[rows])

    def intersect(
        self,
        kind: str,
        origins: np.ndarray,
        directions: np.ndarray,
        tfar: np.ndarray,
        must_hit: np.ndarray | None = None,
        seal: np.ndarray | None = None,
    ) -> Hits:
        """Closest triangle hits of rays of ``kind``; misses flagged in ``must_hit`` or
        ``seal`` (n,) are re-cast by :meth:`retry_misses`."""
        scene = self.by_kind.get(kind)
        n = origins.shape[0]
        if scene is None or n == 0:
            return Hits.misses(n)
        tfar = np.broadcast_to(np.asarray(tfar, np.float64), (n,))
        hits = self._cast(scene, origins, directions, tfar)
        must_hit = np.zeros(n, bool) if must_hit is None else np.asarray(must_hit, bool)
        seal = np.zeros(n, bool) if seal is None else np.asarray(seal, bool)
        again = np.flatnonzero((must_hit | seal) & (hits.prim == NO_HIT))
        if again.size:
            retry = self.retry_misses(
                kind,
                np.asarray(origins)[again],
                np.asarray(directions)[again],
                tfar[again],
                must_hit[again],
                seal[again],
            )
            hits.t[again], hits.prim[again] = retry.t, retry.prim
            hits.u[again], hits.v[again] = retry.u, retry.v
            hits.retried = retry.retried
        return hits

    def retry_misses(
        self,
        kind: str,
        origins: np.ndarray,
        directions: np.ndarray,
        tfar: np.ndarray,
        must_hit: np.ndarray,
        seal: np.ndarray,
    ) -> Hits:
        """Second casts of rays that missed (every row is a miss).

        Robust Embree still lets a few rays aimed exactly at a shared vertex slip
        through a mesh; two (n,) bool masks say which misses to check again:

        - ``must_hit``: rays that cannot miss (they travel inside a closed mesh).
          The ray is cast once more with its direction turned by ``RETRY_TURN_RAD``
          and the turned ray's hit is taken.
        - ``seal`` (ignored where ``must_hit``): rays whose miss may be a crack
          (camera rays). Rays that cross the scene's bounding box are cast again
          turned both ways about the same axis, and the nearer hit is taken only if
          both hit: the ray was surrounded by surface. A ray past a silhouette has
          surface on one side only and stays a miss, so outlines do not move.

        ``Hits.retried`` counts the extra casts.
        """
        n = origins.shape[0]
        out = Hits.misses(n)
        scene = self.by_kind.get(kind)
        if scene is None or n == 0:
            return out
        # Turn rays from where they would start near the box, so a turn never spans more
        # than RETRY_TURN_RAD times the scene's size.
        start, step = scene.approach(origins, directions, tfar)
        reaches = np.isfinite(step)
        must_hit = np.asarray(must_hit, bool) & reaches
        sealed = np.asarray(seal, bool) & ~must_hit & reaches
        sealed &= scene.crosses_bounds(origins, directions, tfar)
        for rows, both_ways in ((np.flatnonzero(must_hit), False), (np.flatnonzero(sealed), True)):
            if rows.size == 0:
                continue
            o, d, far = start[rows], directions[rows], tfar[rows] - step[rows]
            retry = self._cast(scene, o, turned(d), far, "RETRY")
            out.retried += int(rows.size)
            if both_ways:
                other = self._cast(scene, o, turned(d, -RETRY_TURN_RAD), far, "RETRY")
                out.retried += int(rows.size)
                retry = _nearer_where_both_hit(retry, other)
            out.t[rows], out.prim[rows] = retry.t + step[rows], retry.prim
            out.u[rows], out.v[rows] = retry.u, retry.v
        return out

    def _cast(self, scene: TriangleSet, origins, directions, tfar, query="INTERSECT") -> Hits:
        """The nearest hit over the set's Embree scenes."""
        hits = None
        for part in scene.parts:
            if hits is None:
                hits = self._cast_part(part, origins, directions, tfar, query)
            else:  # only what is nearer than the hits so far
                nearer = np.minimum(tfar, hits.t)
                hits = _nearer(hits, self._cast_part(part, origins, directions, nearer, query))
        return hits

    def _cast_part(
        self, scene: EmbreeTriangles, origins, directions, tfar, query="INTERSECT"
    ) -> Hits:
        """One Embree call, rays from far away started at the box (see ``approach``)."""
        tfar = np.broadcast_to(np.asarray(tfar, np.float64), (origins.shape[0],))
        start, step = scene.approach(origins, directions, tfar)
        if not step.any():
            if self.recorder is not None:
                self.recorder(query, scene.scene, origins, directions, tfar)
            return scene.intersect(origins, directions, tfar)
        n = origins.shape[0]
        hits = Hits.misses(n)
        live = np.flatnonzero(np.isfinite(step))
        if live.size:
            o, d, far = start[live], directions[live], tfar[live] - step[live]
            if self.recorder is not None:
                self.recorder(query, scene.scene, o, d, far)
            part = scene.intersect(o, d, far)
            hits.t[live], hits.prim[live] = part.t + step[live], part.prim
            hits.u[live], hits.v[live] = part.u, part.v
        return hits

    def occluded(
        self, origins: np.ndarray, directions: np.ndarray, tfar: np.ndarray, kind: str = "shadow"
    ) -> np.ndarray:
        scene = self.by_kind.get(kind)
        blocked = np.zeros(origins.shape[0], bool)
        if scene is None or origins.shape[0] == 0:
            return blocked
        for index, part in enumerate(scene.parts):
            if index == 0:  # every ray; then only those still unblocked
                rows, o, d, far = slice(None), origins, directions, tfar
            else:
                rows = np.flatnonzero(~blocked)
                if rows.size == 0:
                    break
                o, d, far = origins[rows], directions[rows], np.asarray(tfar)[rows]
            if self.recorder is not None:
                self.recorder("OCCLUDED", part.scene, o, d, far)
            blocked[rows] = part.occluded(o, d, far)
        return blocked
