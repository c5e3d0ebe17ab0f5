"""Local illumination: ambient + Lambert + normalised Blinn-Phong, with shadow rays.

For a hit with shading normal N, view vector V and a light sample of
irradiance E (at normal incidence) from direction L, visibility S in [0, 1] (per channel
behind coloured glass):

    L_o = Le + alpha * (Ka + (C - 1) min(Ka, Kd)) * Ia
        + sum_lights sum_samples [alpha * C Kd/pi + Ks r(e, N.V) * (e + 2)/(8 pi) * max(0, N.H)^e
                                  * G1(L)/N.L * G1(V)/N.V] * E * max(0, N.L) * S,
                                                               H = unit(L + V)

where C is the colour of the material's texture at the hit (1 without one): it tints Kd and
the diffuse share of Ka, min(Ka, Kd) per channel (all of Ka when Ka <= Kd; for a Principled
material, whose Ka is Kd plus the highlight lobe's albedo, just the Kd part).

The highlight is the Blinn-Phong distribution D = (e + 2)/(2 pi) (N.H)^e as a microfacet
lobe D G1(L) G1(V) / (4 N.L N.V), G1 Smith's shadowing of the matching Beckmann surface
(engine.tracer.lobes). D keeps the highlight's energy as e changes (raising e makes it
narrower and brighter, not darker); the microfacet form keeps it as the view turns away
from the normal, where the lobe (e + 8)/(8 pi) (N.H)^e of "normalized Blinn-Phong"
(Real-Time Rendering) reflects only about cos^2 of the view angle of it (measured: 0.55
of the light at 45 degrees, e = 50), and the shadowing darkens grazing light and view as
Cycles' GGX does. How the view changes the lobe's albedo (less for sharp lobes, which
shadowing darkens; more for rough ones, see engine.tracer.lobes) is divided out per point
by r(e, N.V) (``engine.tracer.lobes.view_albedo_ratio``), so Ks rho(e) is reflected from
every view. ``N.H`` is clamped to [0, 1]
before the power and the lobe is at most ``lobes.MAX_LOBE``, so even e = 1e300 stays finite. The highlight is a surface coat, not scaled by ``alpha``. Where a material has an
alpha mask of opacity factor M at the hit (a cut-out), the whole L_o is scaled by M, and
points with M = 0 sample no light. The share of a highlight that is the glint of the lobe
the material's mirror ray traces (``Materials.mirrored_highlight``: smooth Principled and
Glossy lobes) leaves out what that mirror ray sees where one goes on: emissive surfaces
entirely, which would otherwise show twice, the second time as sparse samples of a
needle-sharp lobe; lamps with a size by their share that the mirror rays draw
(engine.tracer.lamps.glint_weight); lamps without size not at all.

Materials with Fresnel's rise toward grazing views (``Materials.ka_rise`` and the others,
engine.tracer.grazing) shade with Ka + Ka_rise R, Kd + Kd_rise R, where R is the point's
rise (:func:`view_rise`: the shape at N.V times the share the lobe keeps), and with
Ks + Ks_rise S(V.H) per light sample: Fresnel of the microfacet the light reflects from.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, fields, replace

import numpy as np

from . import lamps
from .grazing import SHAPE_NODES, shape_rows
from .lamps import mirrors_see
from .lights import Emitter, SurfacePlane, sample_count, sample_light
from .lobes import (
    TABLE_COSINES,
    blinn_phong_albedo,
    grazing_damping_rows,
    shadowing_over_cosine,
    shininess_from_roughness,
    view_albedo_ratio,
    view_ratio_of_rows,
    view_ratio_rows,
)
from .lobes import lobe as highlight_lobe
from .sampling import LIGHT_DIMENSION_BASE, stratified_2d
from .scene import Light, LightType, Materials
from .shadows import ShadowTester, linked_to
from .spawn import SHADOW_EPSILON, offset_origin
from .stats import Stats
from .vec import components, dot_components, length, normalize, norms, of_rows, rows, scale

SAMPLES_PER_RUN = 1 << 16  # light samples shaded together: (k, n) arrays of 512 KB
# A shadow ray keeps its sampled direction while its origin offset stays below this fraction
# of the distance by which it stops short of the light.
MAX_ORIGIN_SHIFT = 0.1


@dataclass
class ShadingPoints:
    """Hits to shade, camera-relative, float64."""

    p: np.ndarray  # (n, 3) hit points
    shadow_base: np.ndarray  # (n, 3) where shadow rays start (terminator-lifted p)
    p_error: np.ndarray  # (n, 3) error bound used for ray offsets
    ng: np.ndarray  # (n, 3) unit geometric normal on the viewer's side
    ns: np.ndarray  # (n, 3) unit shading normal on the viewer's side
    view: np.ndarray  # (n, 3) unit vector toward the viewer
    material: np.ndarray  # (n,) material rows
    sphere: np.ndarray  # (n,) analytic sphere the point lies on, -1 for triangles
    pixel: np.ndarray  # (n,) global pixel index (sample keys)
    sample: np.ndarray  # (n,) sample index within the pixel
    depth: int  # bounce depth of the rays that made these hits
    tint: np.ndarray | None = None  # (n, 3) texture colour C; None: no point is textured
    # (n, 3) the shading normals before normal maps bent them (viewer's side), for
    # _bump_shadowing; None: no point is normal-mapped
    unbent: np.ndarray | None = None
    # (n,) GGX roughness from the material's roughness texture, NaN where it has none;
    # None: no point has one
    roughness: np.ndarray | None = None
    # (n, 3) normals of the glossy lobes (Cycles' bump map correction of bent normals);
    # None: the shading normals
    glossy_normal: np.ndarray | None = None
    # (n,) opacity factor of the material's alpha mask (the whole response scales by it,
    # and points it makes fully clear sample no light); None: no point has a mask
    coverage: np.ndarray | None = None
    # (n,) int32 light-linking object the point lies on (-1: none); None: no light is linked
    objects: np.ndarray | None = None
    # (n,) Fresnel's rise toward grazing views at the points (:func:`view_rise`); None: no
    # point's material has one
    rise: np.ndarray | None = None
    # mirror rays go on from these points (all, none, or (n,) bool: past the depth limit
    # and below Min Contribution they do not): what they see of a light is left out of the
    # glints of smooth lobes there (Materials.mirrored_highlight), and only there
    mirrors_traced: bool | np.ndarray = True
    # (n,) the hit each point shades (the points of one hit, the shaders of a per-hit Mix
    # Shader, share its shadow rays); None: every point is its own hit
    hit: np.ndarray | None = None
    # (n, 3) what a textured metal's rise toward grazing views takes at the points, (1 - C)
    # / (1 - mean) for its texture's colour C (its reflectance rises from C to white), 1
    # elsewhere; None: no point is a textured metal (Materials.glossy_tint_mean)
    rise_tint: np.ndarray | None = None
    # (n, 3) the world's ambient light at each point's shading normal over its mean
    # (engine.tracer.irradiance); None: the same from every direction
    sky: np.ndarray | None = None
    # (n, 3) the share of the world's ambient light that reaches each point past the
    # scene's occluders (the ambient occlusion rays, engine.tracer.integrator); None: all
    open_sky: np.ndarray | None = None
    # (n, 3) the world's light the points' rough highlight lobes gather over its mean
    # (about each lobe's direction, engine.tracer.irradiance.lobe_ratio); None: ``sky``
    glossy_sky: np.ndarray | None = None

    @property
    def lit_glossy_sky(self) -> np.ndarray | None:
        """(n, 3) ``glossy_sky`` times the share of the world's light reaching each point
        (``open_sky``); None: the lobes take ``lit_sky``."""
        if self.glossy_sky is None or self.open_sky is None:
            return self.glossy_sky
        return self.glossy_sky * self.open_sky

    @property
    def lit_sky(self) -> np.ndarray | None:
        """(n, 3) what the world's mean ambient light is multiplied by at each point: its
        ratio by the normal (``sky``) times the share reaching it (``open_sky``); None: 1."""
        if self.open_sky is None:
            return self.sky
        return self.open_sky if self.sky is None else self.sky * self.open_sky

    def part(self, run: slice) -> ShadingPoints:
        """The points ``run`` (views, no copies)."""
        arrays = {
            f.name: getattr(self, f.name)[run]
            for f in fields(self)
            if isinstance(getattr(self, f.name), np.ndarray)
        }
        return replace(self, **arrays)


@dataclass(frozen=True)
class MaterialTerms:
    """The per-material factors of the formula above, one row per material."""

    constant: np.ndarray  # (M, 3) alpha * Ka * Ia + Le, W/(m^2 sr)
    ambient: np.ndarray  # (M, 3) alpha * min(Ka, Kd) * Ia: the part of ``constant`` a texture tints
    diffuse: np.ndarray  # (M, 3) alpha * Kd / pi, per steradian
    specular: np.ndarray  # (M, 3) Ks
    shininess: np.ndarray  # (M,) e
    has_highlight: np.ndarray  # (M,) bool: Ks > 0 in a channel
    mirrored_share: np.ndarray  # (M,) share of the highlight its mirror ray traces
    mirrored_width: np.ndarray  # (M,) radians, the width of the lobes the mirror ray traces
    mirror_glinted: np.ndarray  # (M,) the share of the mirror whose lobes draw the glint
    view_ratios: np.ndarray  # (M, cosines) the lobe's view albedo ratios (lobes.view_ratio_rows)
    responds: np.ndarray  # (M,) bool: reflects light directly (diffuse or highlight)
    # Fresnel's rise toward grazing views (engine.tracer.grazing), the terms above gain
    # X_rise S at a point of rise S (:func:`view_rise`):
    rises: np.ndarray  # (M,) bool: the material has a rise
    # (M, 3) each, alpha * (Ka_rise, Ka, Kd, Kd_rise) * Ia: a risen point's ``constant`` (with
    # the emission's rise, ``constant_rise``), and its textured share ``ambient``, min(Ka,
    # Kd), taken of its risen Ka and Kd
    constant_rise: np.ndarray
    ka_world_rise: np.ndarray
    ka_world: np.ndarray
    kd_world: np.ndarray
    kd_world_rise: np.ndarray
    diffuse_rise: np.ndarray  # (M, 3) alpha * Kd_rise / pi
    specular_rise: np.ndarray  # (M, 3) Ks_rise, times S at each light's V.H
    grazing_shapes: np.ndarray  # (M, nodes) the rise's shape (grazing.shape_rows), 0 without
    # (M, nodes) the same times the share of it the material's rough lobe keeps at each
    # cosine (lobes.grazing_damping_rows), for Ka and Kd
    damped_shapes: np.ndarray
    # (M,) bool: the texture tints the reflection too (Materials.glossy_tinted): the highlight,
    # and all of ``constant``'s world light is ``ambient``
    glossy_tinted: np.ndarray | None = None
    # (M, 3) each: the emission Le and its rise, the part of ``constant`` and
    # ``constant_rise`` that is not the world's light
    emission: np.ndarray | None = None
    emission_rise: np.ndarray | None = None
    # (M, 3) each: alpha * (Ka_glossy, Ka_glossy_rise) * Ia, the rough lobes' share of the
    # world's light in ``constant`` and ``constant_rise`` (Materials.ka_glossy)
    glossy_world: np.ndarray | None = None
    glossy_world_rise: np.ndarray | None = None

    @classmethod
    def of(cls, materials: Materials, ambient: np.ndarray) -> MaterialTerms:
        """Terms of ``materials`` under the world's ambient radiance ``ambient`` (3,)."""
        alpha = materials.alpha[:, None]
        diffuse = materials.kd * alpha / np.pi
        has_highlight = materials.ks.max(axis=1) > 0.0
        e = materials.shininess
        # only highlights look their ratios up: no quadrature table for a scene without one
        view_ratios = np.ones((e.shape[0], TABLE_COSINES))
        if has_highlight.any():
            view_ratios[has_highlight] = view_ratio_rows(e[has_highlight])
        rises = materials.rises
        shapes = np.zeros((e.shape[0], SHAPE_NODES))
        damped = np.zeros((e.shape[0], SHAPE_NODES))
        if rises.any():
            shapes[rises] = shape_rows(
                materials.grazing_eta[rises], materials.grazing_dielectric[rises]
            )
            kept = grazing_damping_rows(materials.grazing_shininess[rises])
            nodes = np.linspace(0.0, 1.0, SHAPE_NODES)
            which = np.repeat(np.arange(kept.shape[0]), SHAPE_NODES)
            at_nodes = of_rows(kept, which, np.tile(nodes, kept.shape[0]))
            damped[rises] = shapes[rises] * at_nodes.reshape(-1, SHAPE_NODES)
        glossy_tinted = materials.glossy_tinted
        textured_ka = np.where(
            glossy_tinted[:, None], materials.ka, np.minimum(materials.ka, materials.kd)
        )
        return cls(
            alpha * materials.ka * ambient + materials.emission,
            alpha * textured_ka * ambient,
            diffuse,
            materials.ks,
            e,
            has_highlight,
            np.clip(np.asarray(materials.mirrored_highlight, np.float64), 0.0, 1.0),
            np.asarray(materials.mirrored_width, np.float64),
            # a highlight with no glint of the mirror's lobes leaves the mirror all of a lamp
            np.where(
                np.asarray(materials.mirrored_highlight, np.float64) > 0.0,
                np.clip(np.asarray(materials.mirror_glinted, np.float64), 0.0, 1.0),
                0.0,
            ),
            view_ratios,
            has_highlight | (diffuse.max(axis=1) > 0.0),
            rises,
            alpha * materials.ka_rise * ambient + materials.emission_rise,
            *(alpha * k * ambient for k in (materials.ka_rise, materials.ka, materials.kd)),
            alpha * materials.kd_rise * ambient,
            materials.kd_rise * alpha / np.pi,
            materials.ks_rise,
            shapes,
            damped,
            glossy_tinted,
            materials.emission,
            materials.emission_rise,
            alpha * materials.ka_glossy * ambient,
            alpha * materials.ka_glossy_rise * ambient,
        )


def view_rise(
    terms: MaterialTerms, material: np.ndarray, cos_view: np.ndarray, damped: bool = True
) -> np.ndarray | None:
    """(n,) the rise S toward grazing views at points of materials ``material`` seen at
    ``cos_view`` (N.V): Fresnel's shape (engine.tracer.grazing), with ``damped`` times the
    share of it the material's rough lobe keeps at that view (for Ka and Kd; a mirror's is
    undamped); 0 for materials without a rise, None when no point has one."""
    if not terms.rises[material].any():
        return None
    shapes = terms.damped_shapes if damped else terms.grazing_shapes  # rows of 0 without
    return of_rows(shapes, material, cos_view)


def world_light(
    terms: MaterialTerms,
    material: np.ndarray,
    rise: np.ndarray | None,
    sky: np.ndarray | None = None,
    glossy_sky: np.ndarray | None = None,
) -> np.ndarray:
    """(n, 3) ``terms.constant`` of the points' materials at their rise ``rise``
    (:func:`view_rise`; None: none), its world light times ``sky``, the ambient light's
    ratio at the points' normals (None: 1); its rough lobes' share
    (:func:`glossy_world_light`) times ``glossy_sky`` when given."""
    constant = rows(terms.constant, material)
    if rise is not None:
        constant += rows(terms.constant_rise, material) * rise[:, None]
    if sky is None and glossy_sky is None:
        return constant
    glow = emitted_light(terms, material, rise)
    world = constant - glow
    if glossy_sky is None:
        return glow + world * sky
    glossy = glossy_world_light(terms, material, rise)
    return glow + (world - glossy) * (1.0 if sky is None else sky) + glossy * glossy_sky


def glossy_world_light(
    terms: MaterialTerms, material: np.ndarray, rise: np.ndarray | None
) -> np.ndarray:
    """(n, 3) the rough lobes' share of the world's light in ``terms.constant`` at the
    points' rise ``rise`` (None: none)."""
    glossy = rows(terms.glossy_world, material)
    if rise is not None:
        glossy += rows(terms.glossy_world_rise, material) * rise[:, None]
    return glossy


def emitted_light(
    terms: MaterialTerms, material: np.ndarray, rise: np.ndarray | None
) -> np.ndarray:
    """(n, 3) the emitted radiance Le of the points' materials at their rise ``rise``."""
    glow = rows(terms.emission, material)
    if rise is not None:
        glow += rows(terms.emission_rise, material) * rise[:, None]
    return glow


def textured_world_light(
    terms: MaterialTerms,
    material: np.ndarray,
    rise: np.ndarray | None,
    sky: np.ndarray | None = None,
    glossy_sky: np.ndarray | None = None,
) -> np.ndarray:
    """(n, 3) ``terms.ambient``, the share of the world's light a texture tints, of the
    points' materials at their rise ``rise`` (None: none): min(Ka, Kd) of the risen terms;
    a textured metal's Ka facing the view (its rise takes the texture its own way, see
    :func:`surface_world_light`); times ``sky``, a textured metal's times ``glossy_sky``
    when given, as in :func:`world_light`."""
    metal = terms.glossy_tinted[material][:, None]
    if rise is None:
        share = rows(terms.ambient, material)
    else:
        r = rise[:, None]
        ka = rows(terms.ka_world, material) + rows(terms.ka_world_rise, material) * r
        kd = rows(terms.kd_world, material) + rows(terms.kd_world_rise, material) * r
        share = np.where(metal, rows(terms.ka_world, material), np.minimum(ka, kd))
    if glossy_sky is not None:
        return share * np.where(metal, glossy_sky, 1.0 if sky is None else sky)
    return share if sky is None else share * sky


def surface_world_light(
    terms: MaterialTerms, points: ShadingPoints, occluded: bool = True
) -> np.ndarray:
    """(n, 3) the world's light (and the emission) the points send toward the viewer:
    :func:`world_light`, its textured share tinted by the points' colour and a textured
    metal's rise by its ``rise_tint``; the world's light past the scene's occluders unless
    ``occluded`` is False."""
    m = points.material
    sky, glossy = (
        (points.lit_sky, points.lit_glossy_sky) if occluded else (points.sky, points.glossy_sky)
    )
    out = world_light(terms, m, points.rise, sky, glossy)
    if points.tint is not None:
        out += textured_world_light(terms, m, points.rise, sky, glossy) * (points.tint - 1.0)
    if points.rise_tint is not None and points.rise is not None:  # a metal's: glossy
        rise = rows(terms.ka_world_rise, m) * points.rise[:, None]
        lobes = glossy if glossy is not None else sky
        out += rise * (points.rise_tint - 1.0) * (1.0 if lobes is None else lobes)
    return out


@dataclass(frozen=True)
class Lighting:
    """Everything shading needs besides the points, fixed for a render."""

    terms: MaterialTerms
    lights: list[Light]  # camera-relative, only those that emit
    shadows: ShadowTester | None  # None: nothing can cast a shadow, so no shadow rays
    shadow_samples: int  # per soft light and hit
    seed: int
    emitters: tuple[Emitter | None, ...] = ()  # per light: a mesh light's prepared triangles


def shade(
    points: ShadingPoints,
    lighting: Lighting,
    stats: Stats,
    highlights: np.ndarray | None = None,
    unshadowed: np.ndarray | None = None,
) -> np.ndarray:
    """Outgoing radiance (n, 3) toward the viewer from local illumination.

    ``stats`` counts the shadow rays cast. Points are shaded in runs of at most
    ``SAMPLES_PER_RUN`` light samples, so the per-sample arrays stay small enough
    for the CPU cache (every point is shaded on its own, so the result does not
    depend on the runs). ``highlights`` (n, 3), when given, receives the Blinn-Phong
    highlights' share of the result (for the light passes); ``unshadowed`` (n, 3) the
    result as it would be with every shadow ray reaching its light (for shadow catchers).
    """
    n = len(points.material)
    counts = (sample_count(light, lighting.shadow_samples) for light in lighting.lights)
    step = max(1, SAMPLES_PER_RUN // max(counts, default=1))
    if n <= step:
        return _shade_run(points, lighting, stats, highlights, unshadowed)
    out = np.empty((n, 3))
    bounds = run_bounds(n, step, points.hit)
    for start, stop in itertools.pairwise(bounds):
        run = slice(start, stop)
        parts = (None if a is None else a[run] for a in (highlights, unshadowed))
        out[run] = _shade_run(points.part(run), lighting, stats, *parts)
    return out


def run_bounds(n: int, step: int, hit: np.ndarray | None) -> list[int]:
    """Where the runs of about ``step`` of the ``n`` points start (and the end): every
    ``step``, moved on to the next hit where the points of one ``hit`` (n,) sit together,
    so a hit's points share a run (and their shadow rays, whatever the tile size)."""
    bounds = np.arange(step, n, step)
    if hit is not None:
        firsts = np.flatnonzero(hit[1:] != hit[:-1]) + 1  # where a new hit's points begin
        at = np.searchsorted(firsts, bounds)
        bounds = np.unique(np.where(at < firsts.size, firsts[np.minimum(at, firsts.size - 1)], n))
        bounds = bounds[bounds < n]
    return [0, *bounds.tolist(), n]


def _shade_run(
    points: ShadingPoints,
    lighting: Lighting,
    stats: Stats,
    highlights: np.ndarray | None,
    unshadowed: np.ndarray | None,
) -> np.ndarray:
    terms, lights, shadows = lighting.terms, lighting.lights, lighting.shadows
    shadow_samples, seed = lighting.shadow_samples, lighting.seed
    m = points.material
    kd = rows(terms.diffuse, m)
    out = surface_world_light(terms, points)
    if points.rise is not None:
        kd += rows(terms.diffuse_rise, m) * points.rise[:, None]
    if points.tint is not None:
        kd *= points.tint
    if unshadowed is not None:  # a shadow catcher catches the ambient's occlusion too
        unshadowed[:] = (
            out if points.open_sky is None else surface_world_light(terms, points, False)
        )
    spec_rows = np.flatnonzero(terms.has_highlight[m])
    ks = rows(terms.specular, m[spec_rows])
    e = terms.shininess[m[spec_rows]]
    mirrored = terms.mirrored_share[m[spec_rows]]
    mirrored_width = terms.mirrored_width[m[spec_rows]]
    traced = points.mirrors_traced
    if np.ndim(traced):  # only where the mirror ray goes on does it take the glint's share
        mirrored = mirrored * traced[spec_rows]
        any_mirrored = bool(mirrored.any())
    else:
        any_mirrored = bool(traced) and bool(mirrored.any())
    textured_lobes, lobe_scale = None, None
    if points.roughness is not None:
        lobe_scale, e, textured_lobes = _rough_lobes(points.roughness[spec_rows], e)
        ks = ks * lobe_scale[:, None]

    # Only hits that reflect light directly sample lights and cast shadow rays.
    responds = terms.responds[m]
    if points.coverage is not None:
        responds = responds & (points.coverage > 0.0)
    n_lights = len(lights)
    n = len(m)
    normal, view = components(points.ns), components(points.view)
    glossy = normal if points.glossy_normal is None else components(points.glossy_normal)
    every_row = spec_rows.size == n  # every point has a highlight: no row picking
    spec_normal = glossy if every_row else glossy[:, spec_rows]
    spec_view = view if every_row else view[:, spec_rows]
    if spec_rows.size:  # the same share of light reflected from every view
        spec_n_dot_v = dot_components(spec_normal, spec_view)
        view_shadowing = shadowing_over_cosine(spec_n_dot_v, e)  # G1(V)/N.V, for every light
        ratio = view_ratio_of_rows(terms.view_ratios, m[spec_rows], spec_n_dot_v)
        if textured_lobes is not None:  # a roughness texture set its own exponent
            at = textured_lobes
            ratio[at] = view_albedo_ratio(e[at], spec_n_dot_v[at])
        ks = ks * ratio[:, None]
    ks_rise = None  # Fresnel's rise of the highlights that have one, at each V.H
    if terms.rises[m[spec_rows]].any():
        ks_rise = rows(terms.specular_rise, m[spec_rows]) * ratio[:, None]
        if lobe_scale is not None:
            ks_rise *= lobe_scale[:, None]
    if points.rise_tint is not None:  # a textured metal's highlight takes its colour
        tinted = terms.glossy_tinted[m[spec_rows]][:, None]
        ks = np.where(tinted, ks * points.tint[spec_rows], ks)
        if ks_rise is not None:
            ks_rise = ks_rise * points.rise_tint[spec_rows]  # 1 off textured metals
    starts = None  # shadow-ray starts, the same for every light: made at the first need
    plane = None  # the points' geometric planes, for mesh lights: made at the first need
    bend = None if points.unbent is None else _bend(points)
    for index, light in enumerate(lights):
        if not (light.visible_to_diffuse or light.visible_to_glossy):
            continue  # its Ray Visibility lets it light nothing (as in Cycles)
        k = sample_count(light, shadow_samples)
        dim = LIGHT_DIMENSION_BASE + 2 * (points.depth * n_lights + index)
        if light.is_soft:
            key = points.sample.astype(np.uint64) * np.uint64(4096) + np.uint64(points.depth)
            u, v = stratified_2d(points.pixel, key, k, dim, seed)
        else:  # a light without size has one exact sample: no random numbers needed
            u = v = np.full((1, n), 0.5)
        emitter = lighting.emitters[index] if lighting.emitters else None
        if light.type == LightType.MESH and plane is None:
            plane = _surface_plane(points)
        ls = sample_light(light, points.p, u, v, points.ns, emitter, plane)
        n_dot_l = dot_components(ls.direction, normal)  # (k, n)
        # Irradiance per unit of the light's colour, receiver cosine applied, (k, n).
        irr = ls.weight * np.maximum(0.0, n_dot_l)
        softening = None  # the diffuse part's shadowing of bent normals (Cycles')
        if bend is not None:
            softening = _bump_shadowing(ls.direction, *bend)
            irr *= softening > 0.0  # no light from below the unbent surface, for any lobe
        lit = (irr > 0.0) & responds
        if light.receivers is not None and points.objects is not None:
            lit &= linked_to(light.receivers, points.objects, n)
        tint = ls.tint  # (3, k, n) colour of each sample's light as it arrives, or None
        if light.casts_shadows and shadows is not None:
            if starts is None:
                starts = _shadow_starts(points)
            linked = index if light.blockers is not None else None
            visible = _visibility(
                points,
                starts,
                ls.direction,
                ls.distance,
                lit,
                shadows,
                stats,
                linked,
                aim_all=light.type == LightType.SPHERE,
            )
            if visible.ndim == 3:  # through coloured glass: the colour joins the tint
                tint = visible if tint is None else tint * visible
                visible_irr = irr
            else:
                visible_irr = irr * visible
        else:
            visible_irr = np.where(lit, irr, 0.0)
        diffuse_irr = visible_irr if softening is None else visible_irr * softening
        open_irr = None  # the irradiance with every shadow ray through, for shadow catchers
        if unshadowed is not None:
            open_irr = np.where(lit, irr, 0.0)
            if light.visible_to_diffuse:
                reached = open_irr if softening is None else open_irr * softening
                unshadowed += kd * _diffuse_light(reached, irr, ls.tint, ls)
        if light.visible_to_diffuse:
            out += kd * _diffuse_light(diffuse_irr, irr, tint, ls)
        if spec_rows.size and light.visible_to_glossy:
            spec_light = ls.direction if every_row else np.take(ls.direction, spec_rows, axis=2)
            if points.glossy_normal is not None:
                n_dot_l = dot_components(spec_light, spec_normal)
            elif not every_row:
                n_dot_l = np.take(n_dot_l, spec_rows, axis=1)
            n_dot_h, l_dot_v = _half_vector_cosine(
                spec_light, spec_normal, spec_view, n_dot_l, spec_n_dot_v
            )
            lobe = highlight_lobe(e, n_dot_h, n_dot_l, view_shadowing=view_shadowing)  # (k, n)
            if any_mirrored and mirrors_see(light):
                # the mirror ray sees that share of the light; of a lamp small against the
                # lobe it draws only what the glint leaves (lamps.glint_weight)
                kept = lamps.glint_weight(light, points.p[spec_rows], mirrored_width)
                lobe *= 1.0 - mirrored * (1.0 - kept)
            shape = None
            if ks_rise is not None:
                # Fresnel at the half vector: V.H = sqrt((1 + L.V) / 2)
                v_dot_h = np.sqrt(np.maximum(0.5 + 0.5 * l_dot_v, 0.0))
                shape = of_rows(terms.grazing_shapes, m[spec_rows], v_dot_h)
            spec = slice(None) if every_row else spec_rows  # the highlighted points
            spec_tint = None if tint is None else tint[:, :, spec]
            lit_lobe = visible_irr[:, spec] * lobe
            highlight = _highlight(lit_lobe, spec_tint, ls.color, ks, ks_rise, shape)
            out[spec] += highlight
            if highlights is not None:
                highlights[spec] += highlight
            if open_irr is not None:
                light_tint = None if ls.tint is None else ls.tint[:, :, spec]
                open_lobe = open_irr[:, spec] * lobe
                unshadowed[spec] += _highlight(open_lobe, light_tint, ls.color, ks, ks_rise, shape)
    if points.coverage is None:
        return out
    for part in (highlights, unshadowed):
        if part is not None:
            part *= points.coverage[:, None]
    return out * points.coverage[:, None]


def _diffuse_light(
    diffuse_irr: np.ndarray, irr: np.ndarray, tint: np.ndarray | None, ls
) -> np.ndarray:
    """(n, 3) one light's irradiance on the diffuse lobe: the visible ``diffuse_irr`` (k, n)
    summed over samples in the light's colour and ``tint``, made exact where the light's
    unshadowed polygon irradiance is known (times the visible share of ``irr``)."""
    if tint is None:
        diffuse = _sum_samples(diffuse_irr)
        if ls.exact_polygon is not None:
            diffuse = _exact_times_visible(ls.exact_polygon, diffuse, _sum_samples(irr))
        return scale(ls.color, diffuse)
    diffuse = _tinted_sum(diffuse_irr, tint, ls.color)
    if ls.exact_polygon is not None:
        total = _tinted_sum(irr, ls.tint, ls.color)
        exact = ls.exact_polygon if ls.tint is not None else ls.exact_polygon[:, None]
        diffuse = _exact_times_visible(exact * ls.color, diffuse, total)
    return diffuse


def _highlight(
    lit_lobe: np.ndarray,
    tint: np.ndarray | None,
    color: np.ndarray,
    ks: np.ndarray,
    ks_rise: np.ndarray | None,
    shape: np.ndarray | None,
) -> np.ndarray:
    """(n, 3) one light's highlight: Ks times the lobe's light ``lit_lobe`` (k, n) summed
    over its samples, plus Ks_rise times it weighted by the rise's shape at each sample."""
    highlight = ks * _tinted_sum(lit_lobe, tint, color)
    if ks_rise is not None:
        highlight += ks_rise * _tinted_sum(lit_lobe * shape, tint, color)
    return highlight


def _exact_times_visible(exact: np.ndarray, visible: np.ndarray, total: np.ndarray) -> np.ndarray:
    """The exact unshadowed irradiance times the sampled visible fraction ``visible /
    total``, where the exact value is known (finite); the sampled ``visible`` elsewhere.
    Per channel ((n, 3) arrays, a light of several colours), a channel no sample reached
    takes the fraction of all channels together."""
    known = np.isfinite(exact)
    ratio = visible / np.where(total > 0.0, total, 1.0)
    if exact.ndim == 2:
        overall = visible.sum(axis=1) / np.maximum(total.sum(axis=1), np.finfo(float).tiny)
        ratio = np.where(total > 0.0, ratio, overall[:, None])
    return np.where(known, np.where(known, exact, 0.0) * ratio, visible)


def _tinted_sum(values: np.ndarray, tint: np.ndarray | None, color: np.ndarray) -> np.ndarray:
    """(n, 3): per channel c, ``color[c] * sum_k values * tint[c]`` for samples of several
    colours (``values`` (k, n), ``tint`` (3, k, n); None: all samples white)."""
    if tint is None:
        return scale(color, _sum_samples(values))
    return np.stack([color[c] * _sum_samples(values * tint[c]) for c in range(3)], axis=1)


def _rough_lobes(
    roughness: np.ndarray, e: np.ndarray
) -> tuple[np.ndarray | None, np.ndarray, np.ndarray | None]:
    """Highlights at points whose roughness texture gave ``roughness`` (NaN: none): the
    factor on Ks (and Ks_rise) that keeps the lobe's albedo, Ks rho(e) = Ks' rho(e') (rho:
    engine.tracer.lobes.blinn_phong_albedo), the exponent of that roughness, and the rows
    of those points (None, e, None: none)."""
    textured = np.isfinite(roughness)
    if not textured.any():
        return None, e, None
    own = shininess_from_roughness(np.where(textured, roughness, 1.0))
    new_e = np.where(textured, own, e)
    ratio = np.where(textured, blinn_phong_albedo(e) / blinn_phong_albedo(new_e), 1.0)
    return ratio, new_e, np.flatnonzero(textured)


def _bend(points: ShadingPoints) -> tuple[np.ndarray, np.ndarray]:
    """The points' unbent normals, component-major (3, n), and the alpha^2 of their bend
    (n,), for :func:`_bump_shadowing`: alpha^2 = tan^2(N0, N) / 8, at most 1."""
    unbent = components(points.unbent)
    cos_d = np.minimum(dot_components(unbent, components(points.ns)), 1.0)
    alpha2 = np.clip(0.125 * (1.0 - cos_d * cos_d) / np.maximum(cos_d * cos_d, 1e-12), 0.0, 1.0)
    return unbent, alpha2


def _bump_shadowing(direction: np.ndarray, unbent: np.ndarray, alpha2: np.ndarray) -> np.ndarray:
    """(k, n) Cycles' shadowing term for bent normals, the microfacet-based one of Conty
    Estevez et al. ("A Microfacet-Based Shadowing Function to Solve the Bump Terminator
    Problem", Ray Tracing Gems, 2019): with N0 the normal before the normal map and N after
    it, alpha^2 = tan^2(N0, N) / 8 (at most 1, see :func:`_bend`) and the light at angle i
    from N0,

        G = 2 / (1 + sqrt(1 + alpha^2 tan^2 i)),   0 for light below N0's plane,

    1 where N = N0. It darkens a bent normal's diffuse light toward the terminator (Cycles
    softens only diffuse lobes; glossy ones only lose light from below N0); checked against
    Cycles 5.3 on a plane tilted 35 degrees by its normal map (0.989, 0.957, 0.846 and 0.498
    of Lambert's value with the sun 40, 60, 75 and 85 degrees from the zenith)."""
    cos_i = dot_components(direction, unbent)
    cos2 = np.maximum(cos_i * cos_i, 1e-12)
    shadowing = 2.0 / (1.0 + np.sqrt(1.0 + alpha2 * (1.0 - cos2) / cos2))
    return np.where(cos_i > 0.0, shadowing, 0.0)


def _surface_plane(points: ShadingPoints) -> SurfacePlane:
    """The points' geometric planes, raised by their error bound along the normal.

    Mesh-light samples must lie above them: an emissive surface's own triangle (and
    coplanar neighbours) would otherwise light it, as a hit point rounded a hair below its
    plane sees that plane fill its sky; samples below the plane (a smooth emitter's
    neighbouring facets) would reach the point only through the surface, and Cycles
    rejects them too."""
    tolerance = (np.abs(points.p_error) * np.abs(points.ng)).sum(axis=1)
    return SurfacePlane(components(points.ng), tolerance)


def _sum_samples(values: np.ndarray) -> np.ndarray:
    """(k, n) -> (n,): each point's samples added one after another, so a point's sum has
    the same bits however many points share the batch (numpy's ``sum`` switches to
    pairwise summation when n is 1)."""
    total = values[0].copy()
    for row in values[1:]:
        total += row
    return total


# Below this L.V the dot-product form of N.H loses digits (|L + V| -> 0 cancels).
OPPOSED_L_DOT_V = -0.5


def _half_vector_cosine(
    light: np.ndarray,
    normal: np.ndarray,
    view: np.ndarray,
    n_dot_l: np.ndarray,
    n_dot_v: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """``N.H`` clamped to [0, 1], (k, n), for ``H = unit(L + V)`` (zero where L = -V), and
    ``L.V`` (k, n).

    ``light`` (3, k, n), ``normal`` and ``view`` (3, n) are unit, component-major, with
    their ``n_dot_l`` (k, n) and ``n_dot_v`` (n,). Mostly from dot products,
    ``N.H = (N.L + N.V) / sqrt(2 + 2 L.V)``; where L and V are nearly opposed
    (L.V < ``OPPOSED_L_DOT_V``) that cancels, so ``L + V`` is formed there.
    """
    l_dot_v = dot_components(light, view)
    sum_length = np.sqrt(np.maximum(2.0 + 2.0 * l_dot_v, 0.0))
    n_dot_sum = n_dot_l + n_dot_v
    opposed = np.nonzero(l_dot_v < OPPOSED_L_DOT_V)
    if opposed[0].size:
        at = opposed[1]
        half = light[:, opposed[0], at] + view[:, at]
        sum_length[opposed] = norms(half)
        n_dot_sum[opposed] = dot_components(half, normal[:, at])
    cosine = n_dot_sum / np.where(sum_length > 0.0, sum_length, 1.0)
    return np.where(sum_length > 0.0, np.clip(cosine, 0.0, 1.0), 0.0), l_dot_v


@dataclass(frozen=True)
class ShadowStarts:
    """Where the points' shadow rays start when they leave above the geometric surface."""

    normal: np.ndarray  # (3, n) geometric normals, component-major, for the side test
    above: np.ndarray  # (n, 3) offset origins above the surface
    shift: np.ndarray  # (n,) distance from each point to its offset origin


def occlusion_visibility(
    points: ShadingPoints,
    direction: np.ndarray,
    distance: np.ndarray,
    cast: np.ndarray,
    shadows: ShadowTester,
    stats: Stats,
    glass_blocks: bool = True,
) -> np.ndarray:
    """(k, n) (or (3, k, n) behind coloured glass) share of rays along ``direction``
    (3, k, n) from the points that nothing stops within ``distance`` (k, n), for the rays
    ``cast`` (k, n) bool, as shadow rays go: stopped by refracting glass with
    ``glass_blocks`` (the Ambient Occlusion pass, as Cycles'), else tinted by it as the
    lamps' shadows are (the ambient term's occlusion)."""
    starts = _shadow_starts(points)
    return _visibility(
        points, starts, direction, distance, cast, shadows, stats, None, glass_blocks
    )


def _shadow_starts(points: ShadingPoints) -> ShadowStarts:
    above = offset_origin(points.shadow_base, points.ng, points.ng, points.p_error)
    return ShadowStarts(components(points.ng), above, length(above - points.p))


def _visibility(
    points: ShadingPoints,
    starts: ShadowStarts,
    direction: np.ndarray,
    distance: np.ndarray,
    lit: np.ndarray,
    shadows: ShadowTester,
    stats: Stats,
    light: int | None = None,
    straight_only: bool = False,
    aim_all: bool = False,
) -> np.ndarray:
    """(k, n) fraction of each light sample reaching its point, per channel (3, k, n) where
    coloured glass casts shadows; only ``lit`` samples cast rays (toward light ``light``'s
    own casters when it has shadow linking; with ``straight_only`` glass blocks them, see
    ShadowTester.transmittance). With ``aim_all`` every ray aims from its offset origin at
    its sample again: samples on a sphere light near its silhouette meet the sphere almost
    tangentially, so a ray kept parallel to the unshifted one would enter the sphere (which
    is in the scene) before its end, however small the shift.

    ``direction`` (3, k, n) and ``distance`` (k, n) are the light samples'; ``starts`` the
    points' shadow-ray origins above the surface (those below are made here, for the rays
    that need them)."""
    k, n = lit.shape
    visible = np.zeros((3, k, n) if shadows.coloured else (k, n))
    flat = np.flatnonzero(lit)  # 1-D indices into the (k, n) samples: cheaper than 2-D
    if flat.size == 0:
        return visible
    every, spread = flat, None
    if points.hit is not None:  # the points of one hit cast one ray per light sample
        key = (flat // n) * (int(points.hit.max()) + 1) + points.hit[flat % n]
        _, first, spread = np.unique(key, return_index=True, return_inverse=True)
        flat = flat[first]
    hit_index = flat % n
    # Offset origins depend on the ray only through the side it leaves: compute them per hit.
    ng, base, error = points.ng, points.shadow_base, points.p_error
    leaves_above = (dot_components(direction, starts.normal) >= 0.0).reshape(-1)[flat]
    d = np.ascontiguousarray(np.take(direction.reshape(3, -1), flat, axis=1).T)
    origin = rows(starts.above, hit_index)
    shift = starts.shift[hit_index]
    under = np.flatnonzero(~leaves_above)  # rays leaving below the geometric surface
    if under.size:
        at = hit_index[under]
        ng_at = rows(ng, at)
        below = offset_origin(rows(base, at), ng_at, -ng_at, rows(error, at))
        origin[under] = below
        shift[under] = length(below - rows(points.p, at))
    # End just short of the light, measured from the offset origin. Where the offset is a
    # noticeable part of that shortening (a light almost on the surface), aim from the offset
    # origin at the sampled light point again.
    target_dist = distance.reshape(-1)[flat]
    tfar = target_dist * (1.0 - SHADOW_EPSILON)
    aim = (
        np.arange(flat.size)
        if aim_all
        else np.flatnonzero(shift > MAX_ORIGIN_SHIFT * SHADOW_EPSILON * target_dist)
    )
    if aim.size:
        to_target = (
            rows(points.p, hit_index[aim]) - origin[aim] + scale(rows(d, aim), target_dist[aim])
        )
        tfar[aim] = length(to_target) * (1.0 - SHADOW_EPSILON)
        d[aim] = normalize(to_target, fallback=rows(d, aim))
    sphere = points.sphere[hit_index]
    arriving = shadows.transmittance(origin, d, tfar, sphere, stats, light, straight_only)
    if spread is not None:
        arriving = arriving[spread]
    if shadows.coloured:
        visible.reshape(3, -1)[:, every] = arriving.T
    else:
        visible.reshape(-1)[every] = arriving
    return visible
