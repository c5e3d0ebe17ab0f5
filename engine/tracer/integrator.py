"""The Whitted wavefront: every live ray of one depth goes through Embree at once.

Loop state, per ray: origin, unit direction, far distance, RGB weight (its
contribution to its sample), the sample it belongs to, the sphere it starts on,
a stack of the media it is inside (indices of refraction), and whether it is a
"see-through" ray (camera ray or straight transmission) that makes the pixel
transparent when it escapes. Each depth: intersect -> shade hits -> spawn
mirror and refraction rays with their weights -> drop rays below the
contribution threshold or past the depth limit.
"""

from __future__ import annotations

import itertools
import threading
from dataclasses import dataclass, replace

import numpy as np

from . import aovs, lamps
from .accel import NO_HIT, Accelerator
from .bump import BARYCENTRIC_STEP, bumped_normals
from .errors import RenderAborted
from .geometry import SceneGeometry
from .irradiance import (
    ambient_ratio,
    ambient_sun_light,
    ambient_sun_parts,
    lobe_ratio,
    radiance_ratio,
)
from .lights import Emitter
from .lobes import lobe_width, shininess_from_roughness
from .normal_maps import mapped_normals, valid_reflection_normals
from .optics import fresnel_by_mode, reflect, refract, refraction_cosine
from .plan import Plan
from .sampling import (
    AMBIENT_DIMENSION,
    OCCLUSION_DIMENSION,
    concentric_disk,
    per_sample_2d,
    pixel_spread_2d,
)
from .scene import MAX_MIX_DEPTH, DisplacementMethod, FresnelMode, LightType, Materials, World
from .settings import RenderSettings
from .shading import (
    SAMPLES_PER_RUN,
    Lighting,
    MaterialTerms,
    ShadingPoints,
    emitted_light,
    occlusion_visibility,
    run_bounds,
    shade,
    surface_world_light,
    textured_world_light,
    view_rise,
    world_light,
)
from .shadows import ShadowTester, alpha_coverage, linked_to
from .spawn import offset_origin
from .stats import Stats
from .surface import decode
from .texcoords import (
    RAY_CAMERA,
    RAY_REFLECTION,
    RAY_REFRACTION,
    HitFrame,
    hit_coordinates,
    hit_luminance,
    hit_tint,
)
from .textures import Texture, TextureCoordinates, environment
from .vec import (
    components,
    dot,
    dot_components,
    interpolate,
    length,
    normalize,
    orthonormal_basis,
    rows,
    scale,
)

KIND_CAMERA, KIND_REFLECTION, KIND_REFRACTION = RAY_CAMERA, RAY_REFLECTION, RAY_REFRACTION
# The Ray Visibility a ray needs to see a lamp: on the camera's path, mirror, refraction
LAMP_VISIBILITY = (lamps.CAMERA, lamps.GLOSSY, lamps.TRANSMISSION)
KIND_NAMES = ("camera", "reflection", "refraction")
# Cycles' pass alpha threshold: clearer cut-outs leave the passes to what is seen through them
PASS_ALPHA = 0.5
# Cut-out layers (straight-through transmission) a ray still passes beyond Max Depth, as
# Cycles counts them apart (its Transparent bounces, 8 by default)
STRAIGHT_LAYERS = 8
# Rays bent at least this far above (or below) the geometric surface, as a cosine.
MIN_GRAZING_COS = 1e-4


@dataclass
class Rays:
    origin: np.ndarray  # (n, 3) float64 holding float32 values, camera-relative
    direction: np.ndarray  # (n, 3) unit
    tfar: np.ndarray  # (n,)
    weight: np.ndarray  # (n, 3)
    sample: np.ndarray  # (n,) index into the tile's sample buffers
    kinds: np.ndarray  # (n,) int8 KIND_* per ray
    origin_sphere: np.ndarray  # (n,) int64, -1 if the ray does not start on a sphere
    media: np.ndarray  # (n, K) stack of indices of refraction, bottom = outermost
    # (n,) int64 nesting depth (>= 1); may exceed K, when the innermost entries are not kept
    # and the deepest kept one stands in for them until the ray climbs back out
    media_size: np.ndarray
    see_through: np.ndarray  # (n,) bool
    # (n,) bool: the ray travels inside the closed transmissive mesh it starts on, so it
    # must hit a triangle (a miss is cast again, see Accelerator.retry_misses)
    must_hit: np.ndarray
    # (n,) int8 aovs.CAMERA_PATH, or GLOSSY_PATH or TRANSMISSION_PATH with aovs.BOUNCED:
    # which light pass the ray's light goes to
    path_class: np.ndarray
    # (n,) int32 the material whose mirror sent the ray (-1: none): the share of a lamp its
    # highlight's glint already drew is left out where the ray meets the lamp
    mirrored_by: np.ndarray
    # (n,) int8 KIND_* whose Ray Visibility the ray has: its last bend's (what passes
    # straight through cut-outs keeps it, as in Cycles)
    sees: np.ndarray
    # (n,) int32 the light-linking object the ray last bent at (-1: none, the camera's): a
    # lamp it meets shows only if that object receives the lamp's light
    from_object: np.ndarray

    def __len__(self) -> int:
        return int(self.sample.shape[0])

    def take(self, index: np.ndarray) -> Rays:
        return Rays(
            rows(self.origin, index),
            rows(self.direction, index),
            self.tfar[index],
            rows(self.weight, index),
            self.sample[index],
            self.kinds[index],
            self.origin_sphere[index],
            rows(self.media, index),
            self.media_size[index],
            self.see_through[index],
            self.must_hit[index],
            self.path_class[index],
            self.mirrored_by[index],
            self.sees[index],
            self.from_object[index],
        )


def concatenate(parts: list[Rays]) -> Rays | None:
    parts = [p for p in parts if len(p)]
    if not parts:
        return None

    def cat(name):
        return np.concatenate([getattr(p, name) for p in parts])

    return Rays(
        cat("origin"),
        cat("direction"),
        cat("tfar"),
        cat("weight"),
        cat("sample"),
        cat("kinds"),
        cat("origin_sphere"),
        cat("media"),
        cat("media_size"),
        cat("see_through"),
        cat("must_hit"),
        cat("path_class"),
        cat("mirrored_by"),
        cat("sees"),
        cat("from_object"),
    )


@dataclass
class SampleBuffers:
    """Per camera sample: radiance, transparency and first-hit passes."""

    radiance: np.ndarray  # (S, 3)
    transparency: np.ndarray  # (S,) weight of see-through rays that escaped
    holdout: np.ndarray  # (S,) weight of camera paths that met a holdout (clear on any film)
    depth: np.ndarray  # (S,) camera z-depth of the first hit, nan on a miss
    normal: np.ndarray  # (S, 3) shading normal (world orientation) of the first hit
    # the render passes asked for, name -> (S,) or (S, channels) (see engine.tracer.aovs)
    aovs: dict[str, np.ndarray]
    # the ranked (Cryptomatte) passes asked for: name -> the hits on camera paths, as
    # (sample, id, weight) arrays
    crypto: dict[str, list[tuple[np.ndarray, np.ndarray, np.ndarray]]]

    @classmethod
    def zeros(cls, s: int, passes: tuple[str, ...] = ()) -> SampleBuffers:
        """Buffers for ``s`` samples before anything was traced (depth nan: no hit)."""
        return cls(
            np.zeros((s, 3)),
            np.zeros(s),
            np.zeros(s),
            np.full(s, np.nan),
            np.zeros((s, 3)),
            aovs.zeros(passes, s),
            {name: [] for name in aovs.ranked_names(passes)},
        )

    def put(self, rows: np.ndarray, part: SampleBuffers) -> None:
        """Copy ``part`` (the buffers of the samples ``rows``) into these buffers."""
        self.radiance[rows] = part.radiance
        self.transparency[rows] = part.transparency
        self.holdout[rows] = part.holdout
        self.depth[rows] = part.depth
        self.normal[rows] = part.normal
        for name, values in part.aovs.items():
            self.aovs[name][rows] = values
        for name, hits in part.crypto.items():
            self.crypto[name] += [(rows[sample], ids, weight) for sample, ids, weight in hits]


@dataclass(frozen=True)
class CameraView:
    """Where the camera is for the passes: its position relative to the geometry's origin
    (zero unless the geometry is shared between instants of a moving camera), its unit
    view direction, and whether it is orthographic or panoramic."""

    eye: np.ndarray  # (3,)
    forward: np.ndarray  # (3,)
    orthographic: bool = False
    panoramic: bool = False

    def depth(self, p: np.ndarray) -> np.ndarray:
        """(n,) camera z-depth of points (n, 3), m along the view axis; for a panoramic
        camera the distance from it, as Cycles' depth pass."""
        return length(p - self.eye) if self.panoramic else dot(p - self.eye, self.forward)

    def distance(self, p: np.ndarray) -> np.ndarray:
        """(n,) Cycles' camera distance of points: from the camera position for a
        perspective camera, the z-depth for an orthographic one."""
        return self.depth(p) if self.orthographic else length(p - self.eye)


def _rows_of_kinds(kinds: np.ndarray, wanted: list[int]) -> np.ndarray | slice:
    """Rows whose ray kind is one of ``wanted``: a slice (views, no copies) when that is all."""
    mask = _kind_mask(kinds, wanted)
    return slice(None) if mask.all() else np.flatnonzero(mask)


def _kind_mask(kinds: np.ndarray, wanted: list[int]) -> np.ndarray:
    """(n,) bool: the ray's kind is one of ``wanted`` (comparisons, much cheaper than isin)."""
    mask = kinds == wanted[0]
    for kind in wanted[1:]:
        mask |= kinds == kind
    return mask


def _scatter_add(target: np.ndarray, index: np.ndarray, values: np.ndarray) -> None:
    """``target[index] += values`` with repeated indices, in array order (deterministic)."""
    n = target.shape[0]
    if values.ndim == 1:
        target += np.bincount(index, weights=values, minlength=n)
        return
    for c in range(values.shape[1]):
        target[:, c] += np.bincount(index, weights=values[:, c], minlength=n)


@dataclass
class Split:
    """How hits divide what arrives along their rays: the per-channel factors (n, 3) of the
    mirror and refraction rays' weights, and the refraction's geometry."""

    reflect: np.ndarray
    refract: np.ndarray
    eta: np.ndarray  # (n,) n_incident / n_transmitted
    cos_t: np.ndarray  # (n,) cosine of the refracted direction
    tir: np.ndarray  # (n,) bool: total internal reflection
    straight: np.ndarray  # (n,) bool: light passes straight through (ior 1, constant split)


def shadow_ratio(lit: np.ndarray, unshadowed: np.ndarray) -> np.ndarray:
    """(n, 3) what shadows leave of a shadow catcher's light: lit / unshadowed per channel
    (a channel without light is not shadowed), in [0, 1]. As in Cycles, the catcher seen by
    the camera is clear film darkened by 1 - its mean over channels."""
    ratio = np.where(unshadowed > 0.0, lit / np.where(unshadowed > 0.0, unshadowed, 1.0), 1.0)
    return np.clip(ratio, 0.0, 1.0)


class Integrator:
    """Runs the wavefront for batches of camera rays of one tile."""

    def __init__(
        self,
        geometry: SceneGeometry,
        accel: Accelerator,
        materials: Materials,
        world: World,
        settings: RenderSettings,
        plan: Plan,
        view: CameraView,
        abort: threading.Event,
        textures: list[Texture] | None = None,
    ) -> None:
        """``view``: the camera, for the passes; ``textures`` those the materials refer
        to."""
        self.geo = geometry
        self.accel = accel
        self.mat = materials
        self.world = world
        self.settings = settings
        self.plan = plan
        self.view = view
        self.light_passes = aovs.wants_light(settings.passes)
        self.background = np.asarray(world.background, np.float64)
        self.textures = list(textures or ())
        self.abort = abort  # set when the render is cancelled
        shadows = (
            ShadowTester(
                geometry,
                accel,
                materials,
                plan.transparent_shadows,
                plan.coloured_shadows,
                abort,
                self.textures,
            )
            # occlusion rays ask the same
            if plan.shadows or plan.ambient_occlusion or "ao" in settings.passes
            else None
        )
        self.lighting = Lighting(
            MaterialTerms.of(materials, np.asarray(world.ambient, np.float64)),
            geometry.lights,
            shadows,
            settings.shadow_samples,
            settings.seed,
            tuple(
                Emitter.of(light.triangles, light.triangle_radiance)
                if light.type == LightType.MESH
                else None
                for light in geometry.lights
            ),
        )
        terms = self.lighting.terms
        # (M,) bool: the material takes the world's ambient light (what occlusion rays serve)
        self._takes_ambient = (np.abs(terms.ka_world).max(axis=1) > 0.0) | (
            np.abs(terms.ka_world_rise).max(axis=1) > 0.0
        )
        self._glossy_world = None  # (M,) bool: the material's rough lobes take world light
        if world.ambient_by_normal is not None:
            self._glossy_world = (np.abs(terms.glossy_world).max(axis=1) > 0.0) | (
                np.abs(terms.glossy_world_rise).max(axis=1) > 0.0
            )

    def run(
        self,
        rays: Rays,
        pixel: np.ndarray,
        sample_index: np.ndarray,
        stats: Stats,
    ) -> SampleBuffers:
        """Trace camera ``rays`` (one per sample) to the depth limit.

        Raises :class:`RenderAborted` between bounces (and between shadow batches)
        once the render's abort event is set.
        """
        s = len(rays)
        buf = SampleBuffers.zeros(s, self.settings.passes)
        depth = 0
        live: Rays | None = rays
        while live is not None and len(live):
            if self.abort.is_set():
                raise RenderAborted
            for k, name in enumerate(KIND_NAMES):
                stats.rays[name] += int(np.count_nonzero(live.kinds == k))
            live = self._bounce(live, depth, buf, pixel, sample_index, stats)
            depth += 1
        return buf

    def _intersect(
        self, rays: Rays, stats: Stats, centred: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Closest hits of ``rays`` among what their Ray Visibility (``Rays.sees``) lets
        them see; ``centred`` (n,) marks camera rays through pixel centres, whose misses are
        checked for cracks whatever the plan says."""
        n = len(rays)
        t = np.full(n, np.inf)
        prim = np.full(n, NO_HIT, np.int64)
        u = np.zeros(n)
        v = np.zeros(n)
        groups: dict[int, list[int]] = {}
        for k, name in enumerate(KIND_NAMES):
            scene = self.accel.by_kind.get(name)
            if scene is not None and np.any(rays.sees == k):
                groups.setdefault(id(scene), []).append(k)
        for kinds in groups.values():
            sel = _rows_of_kinds(rays.sees, kinds)
            hits = self.accel.intersect(
                KIND_NAMES[kinds[0]], rays.origin[sel], rays.direction[sel], rays.tfar[sel]
            )
            t[sel], prim[sel], u[sel], v[sel] = hits.t, hits.prim, hits.u, hits.v
        sphere = np.full(n, -1, np.int64)
        spheres = self.geo.spheres
        by_ids: dict[bytes, list[int]] = {}
        for k, name in enumerate(KIND_NAMES):
            if len(spheres) and np.any(rays.sees == k):
                by_ids.setdefault(spheres.visible[name].tobytes(), []).append(k)
        for kinds in by_ids.values():
            ids = spheres.ids(KIND_NAMES[kinds[0]])
            if ids.size == 0:
                continue
            sel = _rows_of_kinds(rays.sees, kinds)
            ts, hit = spheres.subset(ids).intersect(
                rays.origin[sel],
                rays.direction[sel],
                np.minimum(t[sel], rays.tfar[sel]),
                rays.origin_sphere[sel],
            )
            closer = hit >= 0
            sphere[sel] = hit
            t[sel] = np.where(closer, ts, t[sel])
            prim[sel] = np.where(closer, NO_HIT, prim[sel])
        # Rays inside a closed mesh cannot miss its triangles, and the miss of a camera ray
        # through (or near) a pixel centre may be a crack at a vertex, also in front of a
        # sphere: cast those again up to what they hit.
        missed = prim == NO_HIT
        must_hit = missed & rays.must_hit
        seal = missed & (rays.kinds == KIND_CAMERA)
        if not self.plan.seal_camera_misses:
            seal &= False if centred is None else centred
        for kinds in groups.values():
            sel = np.flatnonzero(_kind_mask(rays.sees, kinds) & (must_hit | seal))
            if sel.size == 0:
                continue
            hits = self.accel.retry_misses(
                KIND_NAMES[kinds[0]],
                rays.origin[sel],
                rays.direction[sel],
                np.minimum(rays.tfar[sel], t[sel]),
                must_hit[sel],
                seal[sel],
            )
            stats.retried += hits.retried
            found = np.flatnonzero(hits.prim != NO_HIT)
            at = sel[found]
            t[at], prim[at] = hits.t[found], hits.prim[found]
            u[at], v[at], sphere[at] = hits.u[found], hits.v[found], -1
        return t, prim, u, v, sphere

    def _bounce(self, rays, depth, buf, pixel, sample_index, stats) -> Rays | None:
        with stats.timed("intersect"):
            centred = sample_index[rays.sample] == 0 if depth == 0 else None
            t, prim, u, v, sphere = self._intersect(rays, stats, centred)
        tri_hit = prim != NO_HIT
        sph_hit = sphere >= 0
        miss = ~(tri_hit | sph_hit)
        if self.plan.lamps_seen:
            self._see_lamps(rays, t, buf)

        # Escaped rays see the world (or nothing, for see-through rays on transparent film).
        if miss.any():
            escaped = np.flatnonzero(miss)
            self._see_world(
                buf,
                rays.sample[escaped],
                rows(rays.direction, escaped),
                rows(rays.weight, escaped),
                rays.see_through[escaped],
                rays.path_class[escaped],
            )

        hit_index = np.flatnonzero(~miss)
        if hit_index.size == 0:
            return None
        if hit_index.size == len(rays):  # every ray hit (inside a closed room): no copies
            r, th, ph, uh, vh, sh = rays, t, prim, u, v, sphere
        else:
            r = rays.take(hit_index)
            th, ph, uh, vh, sh = (
                t[hit_index],
                prim[hit_index],
                u[hit_index],
                v[hit_index],
                sphere[hit_index],
            )
        surf = decode(self.geo, r.origin, r.direction, th, ph, uh, vh, sh)
        p, ng, ns, p_err, mat = surf.p, surf.ng, surf.ns, surf.p_error, surf.material
        view = -r.direction
        entering = dot(r.direction, ng) < 0.0  # hit the outside of the surface
        side = np.where(entering, 1.0, -1.0)
        ng_f = scale(ng, side)  # geometric normal on the viewer's side
        frame = None
        if self.plan.textures:  # what shader nodes read of the hits and the rays meeting them
            # rays straight through cut-outs keep the kind they had (``sees``), as in Cycles;
            # camera rays count no bounces there (the depth of others counts them all)
            bounces = np.where(r.sees == KIND_CAMERA, 0, depth)
            frame = HitFrame(scale(ns, side), ng_f, view, ~entering, r.sees, th, bounces)
        unbent = None
        if self.plan.normal_maps:
            ns, unbent, frame = self._normal_mapped(ns, mat, ph, sh, uh, vh, p, frame)
        ns_f = scale(ns, side)
        coverage = (
            alpha_coverage(self.textures, self.mat, self.geo, mat, ph, sh, uh, vh, p, frame)
            if self.plan.alpha_masks
            else None
        )

        passes = None  # the rows whose hits write the first-hit passes
        if depth == 0 or self.plan.cut_outs:
            passes = self._pass_rows(r, depth, mat, coverage, buf)
            buf.depth[r.sample[passes]] = self.view.depth(p[passes])
            buf.normal[r.sample[passes]] = ns_f[passes]  # turned to the viewer, as Cycles
            if buf.aovs or buf.crypto:
                seen = np.arange(len(r))[passes]
                first = seen[sample_index[r.sample[seen]] == 0]
                self._write_aovs(buf, r, seen, first, p, mat, (ph, sh, uh, vh), coverage)

        shadow_base, on_sphere, hit_mat = surf.shadow_base, surf.sphere, mat
        unmixed = None  # the hit each shaded row copies, where a hit shades as several rows
        if self.plan.mixes:  # per-hit Mix Shaders: a hit shades as each row it mixes
            index, mat, share = self._unmix(mat, ph, sh, uh, vh, p, frame)
            if index is not None:
                unmixed = index
                hit_mat = hit_mat[index]  # the row the ray met (a shadow catcher's, say)
                r = replace(r.take(index), weight=r.weight[index] * share[:, None])
                per_hit = (p, p_err, ng_f, ns_f, view, side, entering, shadow_base, on_sphere)
                p, p_err, ng_f, ns_f, view, side, entering, shadow_base, on_sphere = (
                    x[index] for x in per_hit
                )
                ph, sh, uh, vh = ph[index], sh[index], uh[index], vh[index]
                unbent = None if unbent is None else unbent[index]
                coverage = None if coverage is None else coverage[index]
                frame = None if frame is None else frame.take(index)

        if self.plan.holdouts:  # the camera sees the film clear through holdouts
            camera = np.flatnonzero(r.path_class == aovs.CAMERA_PATH)
            share = self.mat.holdout[mat[camera]]
            if coverage is not None:
                share = share * coverage[camera]
            _scatter_add(buf.holdout, r.sample[camera], r.weight[camera].mean(axis=1) * share)

        # Local illumination.
        tint, rise_tint = (
            self._base_tint(mat, ph, sh, uh, vh, p, frame) if self.plan.textures else (None, None)
        )
        points = ShadingPoints(
            p,
            shadow_base,
            p_err,
            ng_f,
            ns_f,
            view,
            mat,
            on_sphere,
            pixel[r.sample],
            sample_index[r.sample],
            depth,
            tint,
            None if unbent is None else scale(unbent, side),
            self._roughness(mat, ph, sh, uh, vh, p, frame) if self.plan.textures else None,
            None if unbent is None else valid_reflection_normals(ng_f, view, ns_f),
            coverage,
            self._linked_objects(ph, sh) if self.plan.light_linking else None,
            view_rise(self.lighting.terms, mat, dot(ns_f, view)) if self.plan.grazing else None,
            self.plan.reflection and depth < self.settings.max_depth,
            unmixed,
            rise_tint,
            self._sky_ratio(ns_f),
        )
        if self._glossy_world is not None:
            points = replace(points, glossy_sky=self._glossy_sky(points))
        if self.plan.ambient_occlusion:
            points = replace(points, open_sky=self._open_sky(points, coverage, stats))
        if "ao" in buf.aovs:
            self._occlusion(buf, r, points, mat, coverage, stats)
        highlights = np.zeros((len(r), 3)) if self.light_passes else None
        glow = None
        catching, unshadowed = None, None
        if self.plan.shadow_catchers:  # the camera sees only the shadows on a catcher
            camera = r.path_class == aovs.CAMERA_PATH
            catching = np.flatnonzero(self.mat.shadow_catcher[hit_mat] & camera)
            unshadowed = np.zeros((len(r), 3)) if catching.size else None
        split = None
        if self.plan.reflection and depth < self.settings.max_depth:
            # mirror rays go on only where their weight reaches Min Contribution: elsewhere
            # the glints draw the lamps they would have seen
            split = self._split_at(r, mat, coverage, entering, ns_f, view, catching, points)
            reach = (r.weight * split.reflect).max(axis=1) >= self.settings.min_contribution
            points = replace(points, mirrors_traced=reach)
        with stats.timed("shade"):
            local = shade(points, self.lighting, stats, highlights, unshadowed)
            if self.plan.textures:
                glow = self._glow(mat, ph, sh, uh, vh, p, frame)
                if glow is not None:  # textured emission: the texture's colour, not its mean
                    seen = emitted_light(self.lighting.terms, mat, points.rise) * glow
                    seen = seen if coverage is None else seen * coverage[:, None]
                    local += seen
                    if unshadowed is not None:
                        unshadowed += seen
        if unshadowed is not None:
            self._catch_shadows(buf, r, catching, local[catching], unshadowed[catching])
            local[catching] = 0.0
            if highlights is not None:
                highlights[catching] = 0.0
        _scatter_add(buf.radiance, r.sample, r.weight * local)

        if self.light_passes:
            if split is None:
                split = self._split_at(r, mat, coverage, entering, ns_f, view, catching, points)
            self._write_light(buf.aovs, r, local, highlights, glow, points, split, catching)
        if not (self.plan.reflection or self.plan.refraction):
            return None
        beyond = depth >= self.settings.max_depth  # only cut-outs let rays on from here
        if beyond and not (
            self.plan.cut_outs and depth < self.settings.max_depth + STRAIGHT_LAYERS
        ):
            return None
        with stats.timed("spawn"):
            if split is None:
                split = self._split_at(r, mat, coverage, entering, ns_f, view, catching, points)
            on_closed = np.zeros(len(r), bool)
            tri_rows = np.flatnonzero(ph != NO_HIT)
            on_closed[tri_rows] = self.geo.triangles.closed[ph[tri_rows]]
            # bent normals reflect as Cycles' bump map correction has them (none bent: ns_f)
            mirror_ns = ns_f if unbent is None else points.glossy_normal
            return self._spawn(
                r,
                p,
                p_err,
                ng_f,
                ns_f,
                view,
                mat,
                entering,
                sh,
                on_closed,
                mirror_ns,
                split,
                straight_only=beyond,
                objects=points.objects,
            )

    def _occlusion(self, buf, r, points, mat, coverage, stats) -> None:
        """The Ambient Occlusion pass at the hits of ``r`` on the camera's path: one
        cosine-weighted ray per hit about the shading normal, cast up to the world's AO
        distance (counted as shadow rays), 1 where it escapes; weighted, as Cycles blends
        it, by what reaches the hit and the opacity of a cut-out there (mist's weights), so
        a surface behind a cut-out shows through it by the cut-out's transparency."""
        seen = np.flatnonzero(r.path_class == aovs.CAMERA_PATH)
        if seen.size == 0:
            return
        n = len(r)
        cast = np.zeros((1, n), bool)
        cast[0, seen] = True
        open_sky = np.ones(n)
        if self.lighting.shadows is not None:  # else nothing casts shadows: nothing occludes
            u, v = per_sample_2d(
                points.pixel, points.sample, OCCLUSION_DIMENSION, self.settings.seed
            )
            direction = _cosine_directions(points.ns, u[None], v[None])
            distance = np.full((1, n), self.world.ao_distance)
            reached = occlusion_visibility(
                points, direction, distance, cast, self.lighting.shadows, stats
            )
            open_sky = reached.mean(axis=0)[0] if reached.ndim == 3 else reached[0]
        m = mat[seen]
        opacity = np.where(self.mat.straight[m], self.mat.alpha[m], 1.0)
        if coverage is not None:
            opacity = opacity * coverage[seen]
        share = r.weight[seen].mean(axis=1) * opacity * open_sky[seen]
        _scatter_add(buf.aovs["ao"], r.sample[seen], np.repeat(share[:, None], 3, axis=1))

    def _open_sky(self, points: ShadingPoints, coverage, stats) -> np.ndarray:
        """(n, 3) the share of the world's ambient light that reaches ``points`` past the
        scene within World.ao_distance: k cosine-weighted rays about the shading normal
        (RenderSettings.ambient_occlusion_samples; at each depth a pixel's samples share
        out one well-spread set of directions), those below the geometric surface blocked
        by it, glass tinting them as it tints the lamps' shadows; 1 at points that take no
        ambient light, which cast none. Under a world that varies with direction each ray
        weighs by the world's radiance along it (irradiance.radiance_ratio), so a blocked
        bright sky takes more than a blocked dark ground, and a sun kept in the ambient
        light (AmbientByNormal.suns) takes one ray toward it. The points go in runs of
        about SAMPLES_PER_RUN rays, a hit's points together, so memory stays bounded
        whatever k (each point's rays do not depend on the runs)."""
        k, n = self.settings.ambient_occlusion_samples, len(points.material)
        takes = self._takes_ambient[points.material]
        if coverage is not None:
            takes = takes & (coverage > 0.0)
        share = np.ones((n, 3))
        bounds = run_bounds(n, max(1, SAMPLES_PER_RUN // k), points.hit)
        for start, end in itertools.pairwise(bounds):
            run = slice(start, end)
            if takes[run].any():
                share[run] = self._open_sky_run(points.part(run), takes[run], k, stats)
        return share

    def _open_sky_run(self, points: ShadingPoints, takes: np.ndarray, k: int, stats) -> np.ndarray:
        """(n, 3) :meth:`_open_sky` of one run of points, ``takes`` (n,) those that take
        ambient light."""
        n = len(points.material)
        u, v = pixel_spread_2d(
            points.pixel, points.sample, k, points.depth, AMBIENT_DIMENSION, self.settings.seed
        )
        direction = _cosine_directions(points.ns, u, v)
        ng = components(points.ng)
        cast = takes & (dot_components(direction, ng) > 0.0)
        distance = np.full((k, n), self.world.ao_distance)
        shadows = self.lighting.shadows
        reached = occlusion_visibility(
            points, direction, distance, cast, shadows, stats, glass_blocks=False
        )
        ambient = self.world.ambient_by_normal
        if ambient is None:
            share = reached.mean(axis=-2)  # (n,), or (3, n) behind glass
            share = np.repeat(share[None], 3, axis=0) if share.ndim == 1 else share
            return np.where(takes, share, 1.0).T.copy()
        weight = radiance_ratio(ambient, direction.reshape(3, -1).T).T.reshape(3, k, n)
        seen = reached if reached.ndim == 3 else reached[None]
        total = weight.sum(axis=1)
        lit = total > 0.0
        share = np.where(
            lit, (seen * weight).sum(axis=1) / np.where(lit, total, 1.0), seen.mean(axis=1)
        ).T  # (n, 3)
        if len(ambient.suns) and points.sky is not None:
            # the harmonics' part takes the rays' share, each kept sun its own ray's
            sky = points.sky
            gathered = sky - ambient_sun_light(ambient, points.ns)  # the harmonics' part
            gathered = gathered * share
            for sun, part in zip(ambient.suns, ambient_sun_parts(ambient, points.ns), strict=True):
                toward = np.broadcast_to(sun[:, None, None], (3, 1, n))
                aimed = takes & (dot_components(toward, ng) > 0.0) & (part.max(axis=1) > 0.0)
                seen_sun = occlusion_visibility(
                    points,
                    np.ascontiguousarray(toward),
                    distance[:1],
                    aimed,
                    shadows,
                    stats,
                    glass_blocks=False,
                )
                seen_sun = seen_sun[:, 0].T if seen_sun.ndim == 3 else seen_sun[0][:, None]
                gathered = gathered + part * seen_sun
            share = np.where(sky > 0.0, gathered / np.where(sky > 0.0, sky, 1.0), share)
        return np.where(takes[:, None], share, 1.0)

    def _see_world(self, buf, sample, direction, weight, see_through, path_class) -> None:
        """The world seen along ``direction`` (k, 3) by rays of ``weight`` (k, 3) reaching
        ``sample``: its radiance, or on transparent film for see-through rays nothing (the
        film clear by their weight); the Environment pass holds it on any film."""
        shows_bg = ~see_through | self.world.camera_sees_background
        background = self.background
        if self.world.background_texture is not None:
            background = background * environment(self.world.background_texture, direction)
        _scatter_add(buf.radiance, sample, weight * background * shows_bg[:, None])
        if self.light_passes:  # the world, also behind transparent film (as Cycles)
            seen = weight * background
            _write_by_path(buf.aovs, path_class, sample, seen, seen, "environment")
        if see_through.any():
            _scatter_add(buf.transparency, sample, see_through * weight.mean(axis=1))

    def _see_lamps(self, rays, t, buf) -> None:
        """Add the radiance of the lamps with a size that ``rays`` meet before their hits at
        ``t`` (inf: they escape) and their ends, by each lamp's Ray Visibility and the
        visibility each ray has (``Rays.sees``: camera, glossy, transmission). Lamps block
        nothing. A sun is at infinity: rays that escape see it past the camera's clip end,
        as they see the world there."""
        reach = np.minimum(t, rays.tfar)  # the hit, or the camera's clip end
        escaped = np.where(np.isinf(t), np.inf, reach)
        for light in self.lighting.lights:
            allowed = np.array([lamps.seen_by(light, kind) for kind in LAMP_VISIBILITY])
            able = np.flatnonzero(allowed[rays.sees])
            if able.size == 0:
                continue
            far = escaped if light.type == LightType.SUN else reach
            hit, radiance = lamps.seen_radiance(
                light, rows(rays.origin, able), rows(rays.direction, able), far[able]
            )
            if light.receivers is not None:  # only rays from the light's receivers see it
                linked = linked_to(light.receivers, rays.from_object[able[hit]], hit.size)
                hit, radiance = hit[linked], radiance[linked]
            at = able[hit]
            seen = rows(rays.weight, at) * radiance
            by = rays.mirrored_by[at]
            glinted = np.flatnonzero(by >= 0)
            if glinted.size:  # what the mirror's highlight drew of the lamp already
                terms = self.lighting.terms
                m = by[glinted]
                share = terms.mirror_glinted[m] * lamps.glint_weight(
                    light, rows(rays.origin, at[glinted]), terms.mirrored_width[m]
                )
                seen[glinted] *= (1.0 - share)[:, None]
            shown = seen
            if light.of_world and not self.world.camera_sees_background:
                shown = seen * ~rays.see_through[at, None]  # hidden as the world is
            _scatter_add(buf.radiance, rays.sample[at], shown)
            if self.light_passes:  # as an emitting surface would be, or as the world
                name = "environment" if light.of_world else "emission"
                _write_by_path(buf.aovs, rays.path_class[at], rays.sample[at], seen, seen, name)

    def _glossy_sky(self, points: ShadingPoints) -> np.ndarray | None:
        """(n, 3) the world's light the rough highlight lobes of ``points`` gather over its
        mean (None: no point's material has one). Each lobe (the rough lobes' exponent e,
        Materials.ka_glossy_shininess, or a roughness texture's) is a cosine power about the
        dominant direction of a GGX lobe of the highlight's alpha a between the normal N
        and the mirror direction R, normalize(N + (R - N)(1 - a)(sqrt(1 - a) + a))
        (Lagarde and de Rousiers, "Moving Frostbite to PBR", 2014), of power s = 1 + e / 4
        for the highlight's exponent e (a Blinn-Phong lobe about the half vector is about
        four times as narrow about R; a cosine about N at e = 0)."""
        m = points.material
        if not self._glossy_world[m].any():
            return None
        e = self.mat.ka_glossy_shininess[m]  # the rough lobes' own, not a mix's
        if points.roughness is not None:  # a roughness texture sets its own exponent
            textured = np.isfinite(points.roughness)
            own = shininess_from_roughness(np.where(textured, points.roughness, 1.0))
            e = np.where(textured, own, e)
        alpha = lobe_width(e)
        normal = points.ns if points.glossy_normal is None else points.glossy_normal
        mirror = reflect(points.view, normal)
        toward = (1.0 - alpha) * (np.sqrt(1.0 - alpha) + alpha)
        direction = normalize(normal + (mirror - normal) * toward[:, None], fallback=normal)
        return lobe_ratio(self.world.ambient_by_normal, direction, 1.0 + 0.25 * e)

    def _sky_ratio(self, normals: np.ndarray) -> np.ndarray | None:
        """(n, 3) the world's ambient light at ``normals`` over its mean, None for a world
        the same from every direction."""
        ambient = self.world.ambient_by_normal
        return None if ambient is None else ambient_ratio(ambient, normals)

    def _catch_shadows(self, buf, r, catching, lit, unshadowed) -> None:
        """Camera rays ``catching`` of ``r`` at shadow catchers, whose light is ``lit`` with
        shadows and ``unshadowed`` without (k, 3): as in Cycles the catcher shows the world
        behind it (nothing else: not what lies behind the catcher, not another catcher)
        darkened by 1 - the ratio's mean, or with the Shadow Catcher pass the ratio goes to
        the pass, averaged over the samples that reach a catcher by their weight, and the
        film is clear there on any film for the compositor to put the plate behind."""
        ratio = shadow_ratio(lit, unshadowed)
        weight = rows(r.weight, catching)
        sample = r.sample[catching]
        if "shadow_catcher" in buf.aovs:
            reach = np.repeat(weight.mean(axis=1)[:, None], 3, axis=1)
            _scatter_add(buf.aovs["shadow_catcher"], sample, reach * (1.0 - ratio))
            _scatter_add(buf.aovs["shadow_catcher_weight"], sample, reach)
            _scatter_add(buf.holdout, sample, reach[:, 0])
            return
        kept = weight * ratio.mean(axis=1)[:, None]
        self._see_world(
            buf,
            sample,
            rows(r.direction, catching),
            kept,
            r.see_through[catching],
            r.path_class[catching],
        )

    def _write_light(self, out, r, local, highlights, glow, points, split, catching) -> None:
        """The light passes of the hits of ``r`` (see :mod:`engine.tracer.aovs`). On the
        camera's path: the local light split into emission and diffuse and glossy direct
        light (the lamps', and the ambient term's diffuse and glossy shares, the world's
        light, which Cycles counts as direct), and the albedos. On mirror and refraction
        paths: emission is direct light a step from the first surface, the rest indirect."""
        m, weight = points.material, r.weight
        cover = (np.ones(len(m)) if points.coverage is None else points.coverage)[:, None]
        terms = self.lighting.terms
        glowing = emitted_light(terms, m, points.rise)
        emitted = glowing if glow is None else glowing * (1.0 + glow)
        emitted = emitted * cover
        sky, glossy_sky = points.lit_sky, points.lit_glossy_sky
        world = world_light(terms, m, points.rise, sky, glossy_sky) - glowing  # alpha Ka Ia
        glossy_world = world - textured_world_light(terms, m, points.rise, sky, glossy_sky)
        ka, kd = rows(self.mat.ka, m), rows(self.mat.kd, m)
        ka_rise = rows(self.mat.ka_rise, m)
        if points.rise_tint is not None:  # a textured metal's world light is all glossy
            metal = np.flatnonzero(terms.glossy_tinted[m])
            glossy_world[metal] = (surface_world_light(terms, points) - glowing)[metal]
            ka[metal] *= points.tint[metal]
            ka_rise[metal] *= points.rise_tint[metal]
        glossy_world = glossy_world * cover
        if points.rise is not None:
            ka += ka_rise * points.rise[:, None]
            kd += rows(self.mat.kd_rise, m) * points.rise[:, None]
        glossy = highlights + glossy_world
        if catching is not None:  # shadow catchers seen by the camera add no light of theirs
            emitted[catching] = 0.0
            glossy[catching] = 0.0
        on_path = np.flatnonzero(r.path_class == aovs.CAMERA_PATH)
        at, w = r.sample[on_path], rows(weight, on_path)
        parts = {
            "emission": emitted,
            "glossy_direct": glossy,
            "diffuse_direct": local - emitted - glossy,
        }
        for name, values in parts.items():
            if name in out:
                _scatter_add(out[name], at, w * rows(values, on_path))
        alpha = self.mat.alpha[m][:, None]
        if "diffuse_color" in out:
            tinted = kd if points.tint is None else kd * points.tint
            _scatter_add(out["diffuse_color"], at, w * rows(alpha * tinted * cover, on_path))
        if "glossy_color" in out:
            # the mirror's reflectance and the highlight lobe's albedo (Ka beyond Kd);
            # a CUSTOM highlight without either takes its Ks
            lobe = alpha * np.maximum(ka - kd, 0.0)
            albedo = split.reflect + lobe * cover
            albedo = np.where(albedo > 0.0, albedo, rows(terms.specular, m) * cover)
            _scatter_add(out["glossy_color"], at, w * rows(albedo, on_path))
        if "transmission_color" in out:
            albedo = np.where(split.straight[:, None], 0.0, split.refract)
            _scatter_add(out["transmission_color"], at, w * rows(albedo, on_path))
        _write_by_path(out, r.path_class, r.sample, weight * emitted, weight * local, None)

    def _write_aovs(self, buf, r, seen, first, p, mat, hit, coverage) -> None:
        """The render passes of hits: mist and Cryptomatte where rays on the camera's path
        (camera rays and what passes straight through cut-outs) meet a surface, weighted by
        what reaches it and its opacity as in Cycles; UV at the rows ``seen`` (the hits that
        write the depth pass), index and position passes at the rows ``first`` (those of
        each pixel's sample 0). ``hit`` is (prim, sphere, u, v) of the hits."""
        out = buf.aovs
        prim, sphere, u, v = hit
        if "uv" in out:
            corners = self.geo.triangles.texcoords.get(TextureCoordinates.UV)
            uv = np.zeros((seen.size, 3))
            known = np.flatnonzero((sphere[seen] >= 0) | (corners is not None))
            if known.size:
                at = seen[known]
                uv[known] = hit_coordinates(
                    corners,
                    self.geo.spheres,
                    prim[at],
                    sphere[at],
                    u[at],
                    v[at],
                    p[at],
                    TextureCoordinates.UV,
                )
            uv[:, 2] = 1.0  # the share of samples that saw a surface
            out["uv"][r.sample[seen]] = uv
        if "mist" in out or buf.crypto:
            seen = np.flatnonzero(r.path_class == aovs.CAMERA_PATH)
            m = mat[seen]
            opacity = np.where(self.mat.straight[m], self.mat.alpha[m], 1.0)
            if coverage is not None:
                opacity = opacity * coverage[seen]
            visible = r.weight[seen].mean(axis=1) * opacity
            if "mist" in out:
                fog = aovs.mist_factor(self.view.distance(p[seen]), *self.world.mist)
                _scatter_add(out["mist"], r.sample[seen], (1.0 - fog) * visible)
            for name, hits in buf.crypto.items():
                if name == "crypto_material":
                    ids = self.mat.crypto[m]
                else:
                    column = 0 if name == "crypto_object" else 1  # the asset's
                    tri, sph = self.geo.triangles.crypto, self.geo.spheres.crypto
                    ids = _per_object(
                        None if tri is None else tri[:, column],
                        None if sph is None else sph[:, column],
                        prim[seen],
                        sphere[seen],
                        0.0,
                    ).astype(np.float32)
                named = np.flatnonzero(ids != 0.0)  # 0: no name, nothing to pick
                hits.append((r.sample[seen][named], ids[named], visible[named]))
        at = r.sample[first]
        if "object_index" in out:
            tri, sph = self.geo.triangles.pass_index, self.geo.spheres.pass_index
            out["object_index"][at] = _per_object(tri, sph, prim[first], sphere[first], 0)
        if "material_index" in out:
            out["material_index"][at] = self.mat.pass_index[mat[first]]
        if "position" in out:
            out["position"][at] = p[first] + self.geo.origin

    def _pass_rows(self, r, depth, mat, coverage, buf) -> np.ndarray | slice:
        """Rows of ``r`` whose hits write the first-hit passes (depth, normal): each camera
        sample's first hit, except on a cut-out (straight-through transmission) less opaque
        than Cycles' pass alpha threshold, where what is seen through it writes them."""
        if not self.plan.cut_outs:
            return slice(None)
        first = r.see_through & np.isnan(buf.depth[r.sample]) if depth else np.ones(len(r), bool)
        alpha = self.mat.alpha[mat] if coverage is None else self.mat.alpha[mat] * coverage
        straight = self.mat.straight[mat]
        return np.flatnonzero(first & ~(straight & (alpha < PASS_ALPHA)))

    def _unmix(self, mat, prim, sphere, u, v, p, frame) -> tuple:
        """Hits on per-hit Mix Shaders as hits on the rows they mix (nested mixes too, up to
        scene.MAX_MIX_DEPTH): for each resulting row, the hit it copies, its material and the
        factor its weight takes (1 - f for the first row, f for the second; rows of weight 0
        are dropped), hit by hit. (None, ``mat``, None) where no hit mixes."""
        index, material, share = np.arange(mat.shape[0]), mat, np.ones(mat.shape[0])
        column = self.mat.mix_texture
        if not (column[mat] >= 0).any():
            return None, mat, None
        for _ in range(MAX_MIX_DEPTH):
            mixed = column[material] >= 0
            if not mixed.any():
                break
            at, keep = np.flatnonzero(mixed), np.flatnonzero(~mixed)
            hits = index[at]
            seen = None if frame is None else frame.take(hits)
            f = hit_luminance(
                self.textures,
                column,
                self.geo,
                material[at],
                prim[hits],
                sphere[hits],
                u[hits],
                v[hits],
                p[hits],
                seen,
            )
            f = np.clip(np.nan_to_num(f), 0.0, 1.0)
            first, second = self.mat.mix_rows[material[at]].T
            index = np.concatenate([index[keep], hits, hits])
            material = np.concatenate([material[keep], first, second]).astype(mat.dtype)
            share = np.concatenate([share[keep], share[at] * (1.0 - f), share[at] * f])
            alive = np.flatnonzero(share > 0.0)
            index, material, share = index[alive], material[alive], share[alive]
        # hit by hit (the rows of one hit together, in their order): the shading runs keep
        # a hit's rows in one run, where they share its shadow rays
        order = np.argsort(index, kind="stable")
        return index[order], material[order], share[order]

    def _linked_objects(self, prim: np.ndarray, sphere: np.ndarray) -> np.ndarray:
        """(n,) the light-linking object of each hit (triangle or sphere), -1 for none."""
        tri, sph = self.geo.triangles.objects, self.geo.spheres.objects
        return _per_object(tri, sph, prim, sphere, -1).astype(np.int32)

    def _glow(self, material, prim, sphere, u, v, p, frame) -> np.ndarray | None:
        """(n, 3) ``C / mean(C) - 1`` of the emission textures at hits (0 where a material
        has none), what turns the emission (the texture's mean) into the texture's colour;
        None where no hit has one."""
        column = self.mat.emission_texture
        ids = column[material]
        if not (ids >= 0).any():
            return None
        color = self._tint(material, prim, sphere, u, v, p, column, frame)
        mean = self.mat.emission_mean[material]
        ratio = np.where(mean > 0.0, color / np.where(mean > 0.0, mean, 1.0), 0.0)
        return np.where((ids >= 0)[:, None], ratio - 1.0, 0.0)

    def _tint(self, material, prim, sphere, u, v, p, column, frame) -> np.ndarray | None:
        """Colours (n, 3) at hits (seen as ``frame`` says) of the textures the materials'
        ``column`` names (1 where none), or None where no hit has one."""
        geo = self.geo
        return hit_tint(self.textures, column, geo, material, prim, sphere, u, v, p, frame=frame)

    def _base_tint(self, material, prim, sphere, u, v, p, frame) -> tuple:
        """The colour textures' colours (n, 3) at hits (see :meth:`_tint`), none below 0:
        Cycles clamps a base colour there (colour nodes can go negative); over their mean
        where they are a metal's reflectance C (Materials.glossy_tint_mean), with what
        that metal's rise toward grazing views takes there, (1 - C) / (1 - mean) (1
        elsewhere; None where no hit is such a metal). (None, None) where no hit has one."""
        tint = self._tint(material, prim, sphere, u, v, p, self.mat.texture, frame)
        if tint is None:
            return None, None
        tint = np.maximum(tint, 0.0)
        metal = np.flatnonzero(self.mat.glossy_tinted[material])
        if metal.size == 0:
            return tint, None
        mean = self.mat.glossy_tint_mean[material[metal]]  # below 1 (shader_nodes)
        color = np.minimum(tint[metal], 1.0)  # a metal's reflectance, at most 1 as in Cycles
        rise_tint = np.ones_like(tint)
        rise_tint[metal] = (1.0 - color) / (1.0 - mean)
        tint[metal] = color / mean
        return tint, rise_tint

    def _roughness(self, material, prim, sphere, u, v, p, frame) -> np.ndarray | None:
        """GGX roughness (n,) at hits from the materials' roughness textures (their
        luminance), NaN where a material has none; None where no hit has one."""
        column = self.mat.roughness_texture
        geo = self.geo
        value = hit_luminance(self.textures, column, geo, material, prim, sphere, u, v, p, frame)
        if value is None:
            return None
        return np.where(column[material] >= 0, np.clip(value, 0.0, 1.0), np.nan)

    def _normal_mapped(self, ns, material, prim, sphere, u, v, p, frame) -> tuple:
        """Shading normals bent at triangle hits: by the materials' displacements (which
        every shader starts from, as Cycles' Bump Only displacement sets the normal), then
        by their normal maps (made from the unbent normal, as in Cycles), then their bump
        maps; with the normals before the normal and bump maps (None where no hit has one)
        and ``frame`` with the displaced normals."""
        on_triangle = prim != NO_HIT
        mat = self.mat
        at = np.flatnonzero(mat.bends_by_displacement[material] & on_triangle)
        if at.size:
            row = material[at]
            distance = mat.displacement_scale[row]
            both = mat.displacement_method[row] == DisplacementMethod.BOTH
            if self.geo.triangles.normal_scale is not None:
                # object space grows with the object's scale along the normal; Cycles makes
                # the bump of Displacement and Bump in object space, which grows it again
                stretch = self.geo.triangles.normal_scale[prim[at]]
                distance = np.where(mat.displacement_object[row], distance * stretch, distance)
                distance = np.where(both, distance * stretch, distance)
            # Displacement and Bump makes its bump on the surface before the move
            before = both & (self.geo.triangles.undisplaced is not None)
            displaced = ns.copy()
            for part, undisplaced in ((~before, False), (before, True)):
                if part.any():
                    displaced[at[part]] = self._bumped(
                        ns[at[part]],
                        mat.displacement_texture,
                        1.0,
                        distance[part],
                        at[part],
                        material,
                        prim,
                        sphere,
                        u,
                        v,
                        p,
                        frame,
                        undisplaced,
                    )
            if frame is not None:
                side = np.where(frame.backfacing, -1.0, 1.0)
                frame = replace(frame, normal=scale(displaced, side))
        else:
            displaced = ns
        mapped = None
        tangents = self.geo.triangles.tangents
        at = np.flatnonzero((mat.normal_texture[material] >= 0) & on_triangle)
        if at.size and tangents is not None:
            color = self._tint(
                material[at],
                prim[at],
                sphere[at],
                u[at],
                v[at],
                p[at],
                mat.normal_texture,
                None if frame is None else frame.take(at),
            )
            mapped = displaced.copy()
            strength = mat.normal_strength[material[at]]
            mapped[at] = mapped_normals(ns[at], tangents, prim[at], u[at], v[at], color, strength)
        at = np.flatnonzero((mat.bump_texture[material] >= 0) & on_triangle)
        if at.size:
            mapped = displaced.copy() if mapped is None else mapped
            m = material[at]
            mapped[at] = self._bumped(
                mapped[at],
                mat.bump_texture,
                mat.bump_strength[m],
                mat.bump_distance[m],
                at,
                material,
                prim,
                sphere,
                u,
                v,
                p,
                frame,
            )
        return (displaced, None, frame) if mapped is None else (mapped, displaced, frame)

    def _bumped(
        self,
        base,
        column,
        strength,
        distance,
        at,
        material,
        prim,
        sphere,
        u,
        v,
        p,
        frame,
        undisplaced: bool = False,
    ) -> np.ndarray:
        """Normals ``base`` (k, 3) of the triangle hits ``at`` bent by the heights of the
        textures ``column`` names (their luminance), of ``strength`` and ``distance`` (one
        or (k,) each; see engine.tracer.bump); ``undisplaced``: on the triangles before true
        displacement (their edges, points and object coordinates), as Cycles makes the bump
        of Displacement and Bump."""
        m, tri = material[at], prim[at]
        step = BARYCENTRIC_STEP
        triangles, geo, points = self.geo.triangles, self.geo, p[at]
        corners = (triangles.undisplaced if undisplaced else triangles.vertices32)[tri]
        corners = corners.astype(np.float64)
        du, dv = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]
        if undisplaced:
            points = interpolate((1.0 - u[at] - v[at], u[at], v[at]), corners)
            if triangles.undisplaced_object is not None:
                before = {
                    **triangles.texcoords,
                    TextureCoordinates.OBJECT: triangles.undisplaced_object,
                }
                geo = replace(geo, triangles=replace(triangles, texcoords=before))
        seen = None if frame is None else frame.take(at)
        heights = tuple(
            hit_luminance(self.textures, column, geo, m, tri, sphere[at], uu, vv, pp, seen)
            for uu, vv, pp in (
                (u[at], v[at], points),
                (u[at] + step, v[at], points + step * du),
                (u[at], v[at] + step, points + step * dv),
            )
        )
        return bumped_normals(base, du, dv, heights, strength, distance)

    def _split_at(self, r, mat, coverage, entering, ns_f, view, stop=None, points=None) -> Split:
        """How the hits of ``r`` divide what arrives along the rays between mirror and
        refraction (TIR sends all to the mirror, mirrors rise by Fresnel toward grazing
        views); ``coverage`` (n,) is the alpha masks' opacity factor at the hits (None: no
        mask); the rows ``stop`` (None: none; shadow catchers seen by the camera) send no
        ray on."""
        alpha = self.mat.alpha[mat] if coverage is None else self.mat.alpha[mat] * coverage
        mode = self.mat.fresnel[mat]
        ior = self.mat.ior[mat]
        index = np.arange(len(r))
        slots = r.media.shape[1]
        top = r.media[index, np.minimum(r.media_size, slots) - 1]
        below_slot = np.clip(r.media_size - 1, 1, slots) - 1
        below = np.where(r.media_size >= 2, r.media[index, below_slot], 1.0)
        n_v = np.where(entering, top, ior)
        n_t = np.where(entering, ior, below)
        eta = n_v / n_t
        cos_i = np.clip(dot(ns_f, view), 0.0, 1.0)
        cos_t, tir = refraction_cosine(cos_i, eta)
        transmissive = alpha < 1.0
        split_by = np.where(transmissive, mode, FresnelMode.CONSTANT)
        fresnel = fresnel_by_mode(split_by, cos_i, cos_t, n_v, n_t, tir)
        fresnel = np.where(transmissive & tir, 1.0, fresnel)
        shared = ((1.0 - alpha) * fresnel)[:, None] * self.mat.reflection_tint[mat]
        mirror, mirror_rise = self.mat.mirror[mat], self.mat.mirror_rise[mat]
        if points is not None and points.rise_tint is not None:  # a textured metal's colour
            metal = self.mat.glossy_tinted[mat][:, None]
            mirror = np.where(metal, mirror * points.tint, mirror)
            mirror_rise = mirror_rise * points.rise_tint  # 1 off textured metals
        rise = (
            view_rise(self.lighting.terms, mat, cos_i, damped=False) if self.plan.grazing else None
        )
        if rise is not None:
            mirror = mirror + mirror_rise * rise[:, None]
        reflect = alpha[:, None] * mirror + shared
        refract = ((1.0 - alpha) * (1.0 - fresnel))[:, None] * self.mat.transmission[mat]
        if stop is not None:
            reflect[stop] = 0.0
            refract[stop] = 0.0
        return Split(
            reflect,
            refract,
            eta,
            cos_t,
            tir,
            self.mat.straight[mat],
        )

    def _spawn(
        self,
        r,
        p,
        p_err,
        ng_f,
        ns_f,
        view,
        mat,
        entering,
        sphere,
        on_closed,
        mirror_ns,
        split,
        straight_only=False,
        objects=None,
    ) -> Rays | None:
        """Mirror and refraction rays with their weights, as ``split`` divides them.

        ``on_closed`` (n,) marks hits on a closed transmissive mesh. With ``straight_only``
        (beyond Max Depth) only light passing straight through cut-outs goes on."""
        tir, eta, cos_t = split.tir, split.eta, split.cos_t
        refl_w = r.weight * split.reflect
        refr_w = r.weight * split.refract
        threshold = self.settings.min_contribution
        children = []

        keep = (
            np.flatnonzero(refl_w.max(axis=1) >= threshold)
            if self.plan.reflection and not straight_only
            else np.zeros(0, int)
        )
        if keep.size:
            ng_k = rows(ng_f, keep)
            d = _lift_above(reflect(rows(view, keep), rows(mirror_ns, keep)), ng_k)
            origin = offset_origin(rows(p, keep), ng_k, d, rows(p_err, keep))
            children.append(
                self._child(
                    r,
                    keep,
                    origin,
                    d,
                    rows(refl_w, keep),
                    KIND_REFLECTION,
                    sphere,
                    on_closed[keep] & ~entering[keep],  # reflected inside a closed mesh
                    None,
                    mat[keep].astype(np.int32),
                    objects,
                )
            )
            reflected = children[-1]
            reflected.path_class = _bounced(reflected.path_class, aovs.GLOSSY_PATH)

        if self.plan.refraction:
            passes = (refr_w.max(axis=1) >= threshold) & ~tir
            if straight_only:
                passes &= split.straight
            keep = np.flatnonzero(passes)
        else:
            keep = np.zeros(0, int)
        if keep.size:
            ng_k = rows(ng_f, keep)
            d = refract(rows(view, keep), rows(ns_f, keep), eta[keep], cos_t[keep])
            d = -_lift_above(-d, ng_k)
            origin = offset_origin(rows(p, keep), ng_k, d, rows(p_err, keep))
            push = entering[keep]
            child = self._child(
                r,
                keep,
                origin,
                d,
                rows(refr_w, keep),
                KIND_REFRACTION,
                sphere,
                on_closed[keep] & push,  # refracted into a closed mesh
                (push, self.mat.ior[mat[keep]]),
                objects=objects,
            )
            straight = split.straight[keep]
            child.see_through = r.see_through[keep] & straight
            child.sees = np.where(straight, r.sees[keep], KIND_REFRACTION).astype(np.int8)
            child.from_object = np.where(straight, r.from_object[keep], child.from_object)
            # The camera's path goes on through cut-outs; glass makes it a refraction path.
            bent = _bounced(child.path_class, aovs.TRANSMISSION_PATH)
            child.path_class = np.where(straight, child.path_class, bent).astype(np.int8)
            children.append(child)
        return concatenate(children)

    def _child(
        self,
        r,
        keep,
        origin,
        direction,
        weight,
        kind,
        sphere,
        must_hit,
        medium,
        mirrored_by=None,
        objects=None,
    ) -> Rays:
        """Rays ``keep`` of ``r`` continued; ``must_hit`` (len(keep),) marks those travelling
        inside the closed mesh they start on; ``medium`` = (entering, ior) for refraction."""
        media = rows(r.media, keep)
        size = r.media_size[keep]
        if medium is not None:
            push, ior = medium
            slots = media.shape[1]
            stored = np.flatnonzero(push & (size < slots))
            media[stored, size[stored]] = ior[stored]
            size = np.where(push, size + 1, np.maximum(size - 1, 1))
        return Rays(
            origin,
            direction,
            np.full(keep.size, np.inf),
            weight,
            r.sample[keep],
            np.full(keep.size, kind, np.int8),
            sphere[keep],
            media,
            size,
            np.zeros(keep.size, bool),
            must_hit,
            r.path_class[keep],
            np.full(keep.size, -1, np.int32) if mirrored_by is None else mirrored_by,
            np.full(keep.size, kind, np.int8),
            r.from_object[keep] if objects is None else objects[keep],
        )


def _per_object(
    on_triangles: np.ndarray | None,
    on_spheres: np.ndarray | None,
    prim: np.ndarray,
    sphere: np.ndarray,
    fill: float,
) -> np.ndarray:
    """(n,) the per-triangle or per-sphere value (None: all ``fill``) of each hit."""
    out = np.full(prim.shape[0], fill, np.float64)
    on_tri = np.flatnonzero(prim != NO_HIT)
    if on_triangles is not None and on_tri.size:
        out[on_tri] = on_triangles[prim[on_tri]]
    on_sphere = np.flatnonzero(sphere >= 0)
    if on_spheres is not None and on_sphere.size:
        out[on_sphere] = on_spheres[sphere[on_sphere]]
    return out


def _cosine_directions(normals: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(3, k, n) cosine-weighted unit directions about unit ``normals`` (n, 3) from the
    points ``u``, ``v`` (k, n) of the unit square (Malley: the concentric disk lifted onto
    the hemisphere), component-major as shadow rays take them."""
    x, y = concentric_disk(u, v)
    z = np.sqrt(np.maximum(1.0 - x * x - y * y, 0.0))
    t, b = orthonormal_basis(normals)
    t, b, n = components(t)[:, None], components(b)[:, None], components(normals)[:, None]
    return t * x + b * y + n * z


def _bounced(path_class: np.ndarray, lobe: int) -> np.ndarray:
    """The paths of rays sent on by a mirror or refraction (``lobe``): the camera's path
    takes that lobe; any other path has now bounced again."""
    return np.where(path_class == aovs.CAMERA_PATH, lobe, path_class | aovs.BOUNCED).astype(np.int8)


def _write_by_path(
    out: dict[str, np.ndarray],
    path_class: np.ndarray,
    sample: np.ndarray,
    direct: np.ndarray,
    light: np.ndarray,
    camera_pass: str | None,
) -> None:
    """Add ``light`` (n, 3), reaching the samples ``sample`` along paths of ``path_class``,
    to the Glossy and Transmission passes, or on the camera's path to ``camera_pass``. On a
    path not yet bounced, the ``direct`` part of it (emission and world, one step from the
    first surface) is direct light and the rest indirect; after a bounce, all is indirect."""
    camera = np.flatnonzero(path_class == aovs.CAMERA_PATH)
    if camera_pass in out and camera.size:
        _scatter_add(out[camera_pass], sample[camera], rows(light, camera))
    for lobe, name in ((aovs.GLOSSY_PATH, "glossy"), (aovs.TRANSMISSION_PATH, "transmission")):
        first = np.flatnonzero(path_class == lobe)
        if first.size and f"{name}_direct" in out:
            _scatter_add(out[f"{name}_direct"], sample[first], rows(direct, first))
        if first.size and f"{name}_indirect" in out:
            rest = rows(light, first) - rows(direct, first)
            _scatter_add(out[f"{name}_indirect"], sample[first], rest)
        later = np.flatnonzero(path_class == lobe | aovs.BOUNCED)
        if later.size and f"{name}_indirect" in out:
            _scatter_add(out[f"{name}_indirect"], sample[later], rows(light, later))


def _lift_above(d: np.ndarray, ng: np.ndarray) -> np.ndarray:
    """Bend directions so they leave at least MIN_GRAZING_COS above the geometric surface.

    Shading normals can send a mirror ray below the real (flat) surface; like
    Cycles' ``ensure_valid_specular_reflection`` the ray is tilted back up.
    """
    c = dot(d, ng)
    low = np.flatnonzero(c < MIN_GRAZING_COS)
    if low.size == 0:
        return d
    lifted = d.copy()
    lifted[low] = normalize(d[low] + scale(ng[low], (MIN_GRAZING_COS - c[low]) * 1.0001))
    return lifted
