"""Which effects a scene calls for, decided once, with the reason for each."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .geometry import SceneGeometry
from .lamps import CAMERA, GLOSSY, TRANSMISSION, seen_by
from .lights import sample_count
from .scene import Camera, DepthOfField, FresnelMode, Materials, World
from .settings import RenderSettings

ADAPTIVE_FIRST_SAMPLES = 4  # samples every pixel takes before adaptive anti-aliasing decides
# Camera samples spread by a filter at least this wide (pixels) almost never line up with a
# mesh vertex. Narrower filters put many samples on the same few float32 rays (an
# orthographic view of a vertex grid leaked through vertices at 0.01 px), so their camera
# misses are checked as pixel-centre rays are.
MIN_JITTER_PX = 0.5


@dataclass
class Plan:
    reflection: bool
    refraction: bool
    shadows: bool
    transparent_shadows: bool  # shadow rays pass through transmissive casters
    coloured_shadows: bool  # ... and one of them tints them: shadows carry RGB
    soft_shadow_lights: int  # lights that take several shadow samples
    antialiasing: bool
    depth_of_field: bool = False  # camera rays leave from points of the aperture
    textures: bool = False  # a material seen by rays has a texture, looked up at its hits
    normal_maps: bool = False  # a material seen by rays has a normal or bump map, a displacement
    alpha_masks: bool = False  # a material seen by rays has a cut-out mask (alpha texture)
    # a material seen by rays lets light straight through (ior 1, no Fresnel: a Transparent
    # BSDF, an Alpha below 1, a mask): the passes look through it where it is mostly clear,
    # and rays pass it beyond Max Depth (see engine.tracer.integrator.STRAIGHT_LAYERS)
    cut_outs: bool = False
    light_linking: bool = False  # a light reaches only some objects (Blender's light linking)
    holdouts: bool = False  # a material seen by rays is (partly) a holdout
    # a material seen by rays reflects more toward grazing views (Fresnel's rise, see
    # engine.tracer.grazing): its terms are evaluated at each hit's view
    grazing: bool = False
    # a lamp with a size is visible to rays the plan traces (engine.tracer.lamps)
    lamps_seen: bool = False
    # a material seen by rays is a shadow catcher's: camera rays that meet it see the world
    # behind it dimmed by its shadows, and its shading is also summed unshadowed
    shadow_catchers: bool = False
    # camera-ray misses inside the scene's box are re-cast (Accelerator.retry_misses), for
    # rays through or near pixel centres, which can pass exactly through a vertex
    seal_camera_misses: bool = True
    # a material seen by rays mixes two shaders by a texture: its hits shade as both rows
    mixes: bool = False
    # rays find the share of the world's ambient light reaching each hit past the scene
    # (RenderSettings.ambient_occlusion_samples, World.ao_distance)
    ambient_occlusion: bool = False
    reasons: list[str] = field(default_factory=list)

    def summary(self) -> str:
        return "; ".join(self.reasons)


def make_plan(
    geometry: SceneGeometry,
    materials: Materials,
    camera: Camera,
    settings: RenderSettings,
    world: World | None = None,
) -> Plan:
    """Turn on only what the scene uses: no rays for effects nothing shows (``world``: the
    scene's, a default World if None)."""
    world = World() if world is None else world
    hit_rows = np.concatenate([geometry.triangles.material_ids, geometry.spheres.material_ids])
    used = materials.with_mixed(hit_rows)  # and the rows their per-hit Mix Shaders mix
    mixing = int((materials.mix_texture[used] >= 0).sum())
    # a mirror that only Fresnel's rise makes (a black metal) reflects too
    mirrors = np.maximum(
        materials.mirror[used], materials.mirror[used] + materials.mirror_rise[used]
    )
    mirror = mirrors.max(axis=1) if used.size else np.zeros(0)
    transmissive = materials.transmits[used]
    straight = (materials.ior[used] == 1.0) & (materials.fresnel[used] == FresnelMode.CONSTANT)
    cut_outs = bool((transmissive & straight).any())
    fresnel_reflects = transmissive & (materials.fresnel[used] != FresnelMode.CONSTANT)
    reflection = settings.max_depth > 0 and bool((mirror > 0.0).any() or fresnel_reflects.any())
    catchers = int(materials.shadow_catcher[used].sum())
    refraction = (settings.max_depth > 0 or cut_outs) and bool(transmissive.any())
    shadowing = [light for light in geometry.lights if light.casts_shadows]
    has_occluders = bool(
        geometry.triangles.visible["shadow"].any() or geometry.spheres.visible["shadow"].any()
    )
    shadows = bool(shadowing) and has_occluders
    caster_mats = geometry.triangles.material_ids[geometry.triangles.visible["shadow"]]
    sphere_mats = geometry.spheres.material_ids[geometry.spheres.visible["shadow"]]
    casters = np.unique(np.concatenate([caster_mats, sphere_mats]))
    caster_rows = casters.astype(np.int64)
    transmissive_casters = caster_rows[materials.transmits[caster_rows]]
    # the Ambient Occlusion pass casts shadow rays too, also in a scene without lights
    occlusion = "ao" in settings.passes and has_occluders
    ambient = _ambient_occlusion(materials, used, world, settings, has_occluders)
    transparent = (shadows or occlusion or ambient[0]) and transmissive_casters.size > 0
    tints = materials.transmission[transmissive_casters]
    coloured = transparent and bool((tints != tints[:, :1]).any())  # grey tints stay scalar
    soft = sum(1 for light in shadowing if sample_count(light, settings.shadow_samples) > 1)
    reasons = [
        "reflection rays: "
        + ("on, a material reflects" if reflection else "off, no material reflects"),
        "refraction rays: "
        + ("on, a material transmits" if refraction else "off, every material is opaque"),
        "shadow rays: "
        + (
            f"on, {len(shadowing)} light(s) cast shadows"
            if shadows
            else "off, nothing casts shadows"
        ),
        "transparent shadows: "
        + (
            ("on, a shadow caster transmits" + (" and tints them" if coloured else ""))
            if transparent
            else "off, every shadow caster is opaque"
        ),
        f"soft shadows: {soft} light(s) with size take {settings.shadow_samples} samples"
        if soft
        else "soft shadows: off, no light has a size",
        _antialiasing(settings),
        _depth_of_field(camera.aperture),
        ambient[1],
    ]
    textured = np.unique(np.concatenate([column[used] for column in materials.texture_columns()]))
    textured = textured[textured >= 0]
    reasons.append(
        f"textures: {textured.size} looked up where rays hit their materials"
        if textured.size
        else "textures: off, no material has one"
    )
    bent = (
        (materials.normal_texture[used] >= 0)
        | (materials.bump_texture[used] >= 0)
        | materials.bends_by_displacement[used]
    )
    normal_mapped = int(bent.sum())
    reasons.append(
        f"normal maps: on, {normal_mapped} material(s) bend their shading normals"
        if normal_mapped
        else "normal maps: off, no material has one"
    )
    masked = int((materials.alpha_texture[used] >= 0).sum())
    reasons.append(
        f"alpha masks: on, {masked} material(s) cut out by a texture"
        if masked
        else "alpha masks: off, no material has one"
    )
    linked = sum(1 for light in geometry.lights if light.receivers is not None)
    reasons.append(
        f"light linking: {linked} light(s) light only their receivers"
        if linked
        else "light linking: off, every light reaches every surface"
    )
    blocked = sum(1 for light in geometry.lights if light.blockers is not None)
    reasons.append(
        f"shadow linking: {blocked} light(s) shadowed by their own casters (their own BVHs)"
        if blocked
        else "shadow linking: off, every caster shadows every light"
    )
    rising = int(materials.rises[used].sum())
    reasons.append(
        f"grazing Fresnel: on, {rising} material(s) reflect more toward grazing views"
        if rising
        else "grazing Fresnel: off, every material reflects the same from every view"
    )
    reasons.append(
        f"shadow catchers: on, {catchers} material row(s) show only their shadows to the camera"
        if catchers
        else "shadow catchers: off, no object is one"
    )
    reasons.append(
        f"per-hit shader mixes: {mixing} material(s) mix two shaders by a texture"
        if mixing
        else "per-hit shader mixes: off, no Mix Shader's factor varies"
    )
    seen = [
        light
        for light in geometry.lights
        if seen_by(light, CAMERA)
        or (reflection and seen_by(light, GLOSSY))
        or (refraction and seen_by(light, TRANSMISSION))
    ]
    reasons.append(
        f"lamps seen by rays: {len(seen)} lamp(s) with a size show where rays meet them"
        if seen
        else "lamps seen by rays: off, no lamp with a size is visible to the rays traced"
    )
    jittered = settings.pixel_samples > 1 and settings.filter_width_px >= MIN_JITTER_PX
    reasons.append(
        "camera crack checks: at pixel centres only (each pixel's sample 0), jittered "
        "samples almost never line up with a vertex"
        if jittered
        else "camera crack checks: on, rays through (or near) pixel centres can pass exactly "
        "through a vertex"
    )
    return Plan(
        reflection,
        refraction,
        shadows,
        transparent,
        coloured,
        soft,
        settings.pixel_samples > 1,
        depth_of_field=camera.aperture is not None,
        textures=bool(textured.size),
        normal_maps=bool(normal_mapped),
        alpha_masks=bool(masked),
        cut_outs=cut_outs,
        light_linking=bool(linked),
        holdouts=bool((materials.holdout[used] > 0.0).any()),
        grazing=bool(rising),
        shadow_catchers=bool(catchers),
        lamps_seen=bool(seen),
        mixes=bool(mixing),
        ambient_occlusion=ambient[0],
        seal_camera_misses=not jittered,
        reasons=reasons,
    )


def _ambient_occlusion(
    materials: Materials,
    used: np.ndarray,
    world: World,
    settings: RenderSettings,
    has_occluders: bool,
) -> tuple[bool, str]:
    """Whether rays occlude the ambient term, and why: they are asked for, something can
    occlude, the world sends ambient light and a material seen by rays takes it."""
    k = settings.ambient_occlusion_samples
    if k <= 0:
        return False, "ambient occlusion: off, the ambient term is unoccluded (0 rays per hit)"
    if not has_occluders:
        return False, "ambient occlusion: off, nothing occludes"
    if not world.ao_distance > 0.0:
        return False, "ambient occlusion: off, the world's AO distance is 0"
    takes = (materials.ka[used] * materials.alpha[used, None]).max(axis=1) > 0.0
    takes |= np.abs(materials.ka_rise[used]).max(axis=1) > 0.0
    if not (max(world.ambient) > 0.0 and takes.any()):
        return False, "ambient occlusion: off, no surface seen takes the world's ambient light"
    return True, (
        f"ambient occlusion: on, {k} ray(s) per hit within {world.ao_distance:g} m "
        "(counted as shadow rays)"
    )


def _antialiasing(settings: RenderSettings) -> str:
    if settings.pixel_samples <= 1:
        return "anti-aliasing: off, one ray through each pixel centre"
    if settings.adaptive_threshold > 0.0 and settings.pixel_samples > ADAPTIVE_FIRST_SAMPLES:
        return (
            f"anti-aliasing: {ADAPTIVE_FIRST_SAMPLES} samples per pixel, up to "
            f"{settings.pixel_samples} where pixels differ by more than {settings.adaptive_threshold:g}"
        )
    return f"anti-aliasing: {settings.pixel_samples} samples per pixel"


def _depth_of_field(dof: DepthOfField | None) -> str:
    """The plan's line for the camera's open aperture ``dof`` (None: a pinhole)."""
    if dof is None:
        return "depth of field: off, pinhole camera"
    return (
        f"depth of field: on, aperture radius {dof.radius:.4g} m, "
        f"in focus at {dof.focus_distance:.4g} m"
    )
