"""Shadow queries: how much of a light reaches a point along a segment.

Opaque scenes need one occlusion query per shadow ray. Where a shadow-casting
material transmits (alpha < 1), shadow rays instead walk through the surfaces
they cross and keep ``(1 - alpha)(1 - F) transmission`` at each (F by the material's
Fresnel mode at the crossing angle, 0 for CONSTANT; ``transmission`` its per-channel
tint; alpha times the material's mask texture where it has one): glass casts a lighter
shadow, coloured glass a coloured one, a cut-out none.
Refraction does not bend shadow rays (no caustics). One
occlusion query against the opaque casters comes first; only the rays it
leaves open walk through the transmissive ones.
"""

from __future__ import annotations

import threading

import numpy as np

from .accel import NO_HIT, Accelerator
from .errors import RenderAborted
from .geometry import SceneGeometry
from .optics import fresnel_by_mode, refraction_cosine
from .scene import Materials
from .spawn import offset_origin
from .stats import Stats
from .surface import decode, smooth_normals
from .texcoords import RAY_SHADOW, HitFrame, hit_luminance
from .textures import Texture
from .vec import dot

MAX_SHADOW_CROSSINGS = 16  # surfaces a transparent shadow ray may pass
SHADOW_KINDS = ("shadow", "shadow_opaque", "shadow_transmissive")


def linked_kind(kind: str, light: int | None) -> str:
    """The Accelerator kind of shadow rays ``kind`` toward light ``light`` when it has
    shadow linking (its own casters), else ``kind``."""
    return kind if light is None else f"{kind} of light {light}"


def linked_to(mask: np.ndarray, objects: np.ndarray | None, count: int) -> np.ndarray:
    """(count,) bool: a light's linking ``mask`` (its receivers or blockers, per light-linking
    object) read at each of ``count`` primitives or points on ``objects`` (-1: not
    numbered; None: nothing numbered), True where nothing is known (not linked: all count).
    """
    if objects is None:
        return np.ones(count, bool)
    known = (objects >= 0) & (objects < mask.shape[0])
    return np.where(known, mask[np.where(known, objects, 0)], True)


class ShadowTester:
    def __init__(
        self,
        geo: SceneGeometry,
        accel: Accelerator,
        materials: Materials,
        transparent: bool,
        coloured: bool,
        abort: threading.Event,
        textures: list[Texture] | None = None,
    ) -> None:
        self.abort = abort  # set when the render is cancelled: stop before the next batch
        self.geo = geo
        self.accel = accel
        self.mat = materials
        self.transparent = transparent
        self.textures = list(textures or ())  # what the materials' alpha masks name
        self.spheres = {None: self._sphere_casters(None)}  # light (None: unlinked) -> ids
        for index, light in enumerate(geo.lights):
            if light.blockers is not None:
                self.spheres[index] = self._sphere_casters(light.blockers)
        # a transmissive caster tints in colour: transmittance per channel (grey tints scale
        # the one value)
        self.coloured = coloured and transparent

    def transmittance(
        self,
        origins: np.ndarray,
        directions: np.ndarray,
        tfar: np.ndarray,
        origin_sphere: np.ndarray,
        stats: Stats,
        light: int | None = None,
        straight_only: bool = False,
    ) -> np.ndarray:
        """Fraction (n,) of light arriving through the segments, per channel (n, 3) when
        :attr:`coloured`; counts rays in ``stats``. ``light``: the index of a light with
        shadow linking (only its casters block it), None for the others. With
        ``straight_only`` only what lets light straight through (cut-outs, Transparent
        BSDFs) passes it, refracting glass blocks (Cycles' ambient occlusion).

        Raises :class:`RenderAborted` when the render has been cancelled.
        """
        if self.abort.is_set():
            raise RenderAborted
        stats.rays["shadow"] += int(origins.shape[0])
        casters, opaque, transmissive = self.spheres[light]
        with stats.timed("shadow"):
            if not self.transparent:
                kind = linked_kind("shadow", light)
                return 1.0 - self._blocked(origins, directions, tfar, origin_sphere, kind, casters)
            kind = linked_kind("shadow_opaque", light)
            clear = 1.0 - self._blocked(origins, directions, tfar, origin_sphere, kind, opaque)
            open_ = np.flatnonzero(clear > 0.0)
            result = np.repeat(clear[:, None], 3, axis=1) if self.coloured else clear
            if open_.size:
                result[open_] = self._walk(
                    origins[open_],
                    directions[open_],
                    tfar[open_],
                    origin_sphere[open_],
                    stats,
                    linked_kind("shadow_transmissive", light),
                    transmissive,
                    straight_only,
                )
            return result

    def _sphere_casters(self, blockers: np.ndarray | None) -> tuple[np.ndarray, ...]:
        """Ids of the spheres casting shadows (all, opaque, transmissive) toward a light of
        shadow linking ``blockers`` (None: every caster)."""
        spheres = self.geo.spheres
        casts = spheres.visible["shadow"]
        if blockers is not None:
            casts = casts & linked_to(blockers, spheres.objects, len(spheres))
        opaque = ~self.mat.transmits[spheres.material_ids]
        return tuple(np.flatnonzero(casts & part) for part in (True, opaque, ~opaque))

    def _blocked(self, origins, directions, tfar, origin_sphere, kind, sphere_ids) -> np.ndarray:
        blocked = self.accel.occluded(origins, directions, tfar, kind)
        open_ = np.flatnonzero(~blocked)
        if sphere_ids.size and open_.size:
            _, sphere = self.geo.spheres.subset(sphere_ids).intersect(
                origins[open_], directions[open_], tfar[open_], origin_sphere[open_]
            )
            blocked[open_] = sphere >= 0
        return blocked.astype(np.float64)

    def _walk(
        self, origins, directions, tfar, origin_sphere, stats, kind, spheres, straight_only
    ) -> np.ndarray:
        n = origins.shape[0]
        result = np.ones((n, 3) if self.coloured else n)
        live = np.arange(n)
        o, d, far, osph = origins, directions, tfar.astype(np.float64), origin_sphere
        for crossing in range(MAX_SHADOW_CROSSINGS):
            if crossing:
                stats.rays["shadow"] += int(live.size)
            hits = self.accel.intersect(kind, o, d, far)
            t, prim = hits.t, hits.prim
            sphere = np.full(live.size, -1, np.int64)
            if spheres.size:
                ts, sphere = self.geo.spheres.subset(spheres).intersect(
                    o, d, np.minimum(t, far), osph
                )
                t = np.where(sphere >= 0, ts, t)
                prim = np.where(sphere >= 0, NO_HIT, prim)
            hit = (prim != NO_HIT) | (sphere >= 0)
            if not hit.any():
                break
            h = np.flatnonzero(hit)
            surf = decode(
                self.geo, o[h], d[h], t[h], prim[h], hits.u[h], hits.v[h], sphere[h], False
            )
            coverage = self._coverage(
                surf.material, prim[h], sphere[h], hits.u[h], hits.v[h], surf, d[h], t[h]
            )
            passing = self._crossing_transmission(d[h], surf.ng, surf.material)
            if straight_only:  # refracting surfaces stop the ray
                straight = self.mat.straight[surf.material]
                passing = passing * (straight[:, None] if passing.ndim == 2 else straight)
            if coverage is not None:  # a cut-out's clear share passes straight, untinted
                c = coverage[:, None] if passing.ndim == 2 else coverage
                passing = (1.0 - c) + c * passing
            result[live[h]] *= passing
            kept = result[live[h]]
            go_on = (kept.max(axis=1) if self.coloured else kept) > 0.0
            h, surf_keep = h[go_on], np.flatnonzero(go_on)
            if h.size == 0:
                break
            new_o = offset_origin(
                surf.p[surf_keep], surf.ng[surf_keep], d[h], surf.p_error[surf_keep]
            )
            travelled = np.sqrt(dot(new_o - o[h], new_o - o[h]))
            o, d, far = new_o, d[h], np.maximum(far[h] - travelled, 0.0)
            osph, live = surf.sphere[surf_keep], live[h]
        else:
            result[live] = 0.0  # still crossing surfaces: treat as blocked
        return result

    def _coverage(self, mat, prim, sphere, u, v, surf, d, t) -> np.ndarray | None:
        """Opacity factors (n,) of the crossed surfaces ``surf`` (hit along directions
        ``d`` at distances ``t``) where they have alpha masks; None where none has."""
        if not (self.mat.alpha_texture[mat] >= 0).any():
            return None
        back = dot(d, surf.ng) > 0.0  # the shadow ray meets the surface's back
        facing = np.where(back, -1.0, 1.0)[:, None]
        normal = smooth_normals(self.geo, prim, u, v, surf.ng)  # as camera rays see it
        ray = np.full(d.shape[0], RAY_SHADOW, np.int8)
        frame = HitFrame(normal * facing, surf.ng * facing, -d, back, ray, t)
        geo, p = self.geo, surf.p
        return alpha_coverage(self.textures, self.mat, geo, mat, prim, sphere, u, v, p, frame)

    def _crossing_transmission(self, d, ng, mat) -> np.ndarray:
        """What of the light passes a crossing of materials ``mat`` (their cut-out masks
        aside): the transmitted share (1 - alpha) past Fresnel, times the tint. A shadow
        ray goes straight, so its angle to the surface is the one the light meets it at
        outside: Fresnel is taken from that side, entering and leaving alike (by
        reciprocity a slab's exit reflects what its entry does). Taken from inside at the
        straight angle, every ray past the critical angle (41.8 degrees for glass) would
        be totally reflected, which the bent light never is."""
        alpha = self.mat.alpha[mat]
        mode = self.mat.fresnel[mat]
        ior = self.mat.ior[mat]
        n_v, n_t = np.ones_like(ior), ior
        cos_i = np.abs(dot(d, ng))
        cos_t, tir = refraction_cosine(cos_i, n_v / n_t)
        kept = (1.0 - alpha) * (1.0 - fresnel_by_mode(mode, cos_i, cos_t, n_v, n_t, tir))
        tint = self.mat.transmission[mat]
        return kept[:, None] * tint if self.coloured else kept * tint[:, 0]


def alpha_coverage(
    textures: list[Texture],
    materials: Materials,
    geo: SceneGeometry,
    material: np.ndarray,
    prim: np.ndarray,
    sphere: np.ndarray,
    u: np.ndarray,
    v: np.ndarray,
    p: np.ndarray,
    frame: HitFrame | None = None,
) -> np.ndarray | None:
    """The opacity factor (n,) in [0, 1] of hits (seen as ``frame`` says) on materials with
    an alpha mask: the mask's luminance (1 where a material has none); None where no hit
    has a mask."""
    column = materials.alpha_texture
    value = hit_luminance(textures, column, geo, material, prim, sphere, u, v, p, frame)
    return None if value is None else np.clip(value, 0.0, 1.0)
