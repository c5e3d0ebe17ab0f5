"""Whitted's settings stored in .blend files: ``scene.whitted``, ``material.whitted``,
``object.whitted``. Each group attaches itself to its ID type in ``register``."""

from __future__ import annotations

import bpy
from bpy.props import (
    BoolProperty,
    EnumProperty,
    FloatProperty,
    FloatVectorProperty,
    IntProperty,
    PointerProperty,
)

PIXEL_FILTERS = [
    ("BOX", "Box", "Every sample inside the pixel counts equally"),
    ("BLACKMAN_HARRIS", "Blackman-Harris", "Smooth filter, as Cycles uses by default"),
]
WORKER_KINDS = [
    (
        "AUTO",
        "Automatic",
        (
            "Worker processes for renders of 4 million camera samples or more (1080p at 2 "
            "samples, 1000 x 1000 at 4), threads for smaller ones"
        ),
    ),
    (
        "THREADS",
        "Threads",
        (
            "Threads in Blender's process: no start-up time and no extra memory, but "
            "Python's global lock keeps them from using many cores"
        ),
    ),
    (
        "PROCESSES",
        "Processes",
        (
            "One Python process per thread, each with its own copy of the scene: all "
            "cores work, for about 0.2 s of start-up and the memory of one scene and its "
            "BVH per worker"
        ),
    ),
]
FRESNEL_MODES = [
    (
        "CONSTANT",
        "Constant",
        "Transmitted light is all refracted: alpha blends surface and refraction",
    ),
    ("EXACT", "Exact", "Unpolarised dielectric Fresnel equations split reflection and refraction"),
    (
        "SCHLICK",
        "Schlick",
        "Schlick's approximation of the Fresnel split (with Lazanyi's error term)",
    ),
]
MATERIAL_SOURCES = [
    ("NODES", "Nodes", "Read the shader connected to the Material Output, as Cycles renders it"),
    ("CUSTOM", "Custom", "Set the Whitted coefficients directly"),
]


class WhittedSceneSettings(bpy.types.PropertyGroup):
    """Render settings of the Whitted engine (quality knobs and tiling)."""

    samples: IntProperty(
        name="Samples",
        description="Anti-aliasing samples per pixel",
        default=4,
        min=1,
        max=4096,
        soft_max=64,
    )
    viewport_samples: IntProperty(
        name="Viewport Samples",
        description="Anti-aliasing samples per pixel the viewport's Rendered shading "
        "refines to (coarse blocks first, then pass after pass)",
        default=16,
        min=1,
        max=4096,
        soft_max=256,
    )
    adaptive_threshold: FloatProperty(
        name="Adaptive Threshold",
        description="Pixels whose first 4 samples differ by less than this (displayed colour, "
        "0-1) from each other and from their neighbours stop there; 0 takes every sample "
        "everywhere",
        default=0.03,
        min=0.0,
        max=1.0,
        precision=3,
    )
    max_depth: IntProperty(
        name="Max Depth",
        description="Reflection and refraction bounces after the camera ray",
        default=8,
        min=0,
        max=64,
    )
    min_contribution: FloatProperty(
        name="Min Contribution",
        description="A ray ends when its weight on the pixel falls below this",
        default=1e-3,
        min=0.0,
        max=1.0,
        precision=4,
    )
    shadow_samples: IntProperty(
        name="Shadow Samples",
        description="Shadow rays per soft light (lights with a size) per hit; hard lights take one",
        default=16,
        min=1,
        max=1024,
    )
    ambient_occlusion_samples: IntProperty(
        name="Ambient Occlusion",
        description=(
            "Rays per hit that find how much of the world's ambient light reaches it past "
            "the scene within the World's Ambient Occlusion Distance; 0 leaves the ambient "
            "term unoccluded, as in the classic model"
        ),
        default=0,
        min=0,
        soft_max=64,
        max=1024,
    )
    hair_sides: IntProperty(
        name="Sides",
        description=(
            "Vertices around each hair strand: the polygon of its tube, which has the round "
            "strand's perimeter. More sides shade closer to a round strand and cost two "
            "triangles per side per piece; odd counts look about as wide from every side"
        ),
        default=5,
        min=3,
        max=16,
    )
    hair_subdivisions: IntProperty(
        name="Subdivisions",
        description=(
            "Most pieces per interval between two points of a smooth hair curve, along the "
            "Catmull-Rom spline through them: an interval is cut until no piece bends more "
            "than 10 degrees (poly curves stay straight)"
        ),
        default=4,
        min=1,
        max=8,
    )
    pixel_filter: EnumProperty(
        name="Pixel Filter",
        items=PIXEL_FILTERS,
        default="BLACKMAN_HARRIS",
        description="Reconstruction filter that weights samples into pixels",
    )
    filter_width: FloatProperty(
        name="Filter Width",
        description="Pixel filter width, in pixels",
        default=1.5,
        min=0.01,
        max=10.0,
        subtype="PIXEL",
    )
    shutter_instants: IntProperty(
        name="Shutter Instants",
        description="Motion blur: moments of the shutter interval the scene is evaluated at "
        "(each anti-aliasing sample sees one); more follow fast motion smoothly, each costs "
        "one scene sync and BVH",
        default=8,
        min=2,
        max=64,
    )
    threads: IntProperty(
        name="Threads",
        description="Worker threads; 0 uses Blender's thread setting (one per core by default)",
        default=0,
        min=0,
        max=1024,
    )
    workers: EnumProperty(
        name="Workers",
        description="What renders the tiles when there is more than one thread",
        items=WORKER_KINDS,
        default="AUTO",
    )
    tile_size: IntProperty(
        name="Tile Size",
        description="Edge of the square tiles, in pixels",
        default=64,
        min=8,
        max=4096,
        subtype="PIXEL",
    )
    ambient_factor: FloatProperty(
        name="Ambient",
        description="Scale of the ambient term (the world's light on unoccluded surfaces)",
        default=1.0,
        min=0.0,
        soft_max=2.0,
        max=100.0,
    )
    seed: IntProperty(
        name="Seed",
        description="Seed of the deterministic sample pattern",
        default=0,
        min=0,
    )

    @classmethod
    def register(cls) -> None:
        bpy.types.Scene.whitted = PointerProperty(type=cls, name="Whitted")

    @classmethod
    def unregister(cls) -> None:
        del bpy.types.Scene.whitted


class WhittedMaterialSettings(bpy.types.PropertyGroup):
    """Per-material Whitted coefficients (used when ``source`` is CUSTOM)."""

    source: EnumProperty(name="Source", items=MATERIAL_SOURCES, default="NODES")
    ka: FloatVectorProperty(
        name="Ambient",
        description="Ambient reflectance Ka (multiplies the world's light)",
        subtype="COLOR",
        size=3,
        default=(0.8, 0.8, 0.8),
        min=0.0,
        soft_max=1.0,
    )
    kd: FloatVectorProperty(
        name="Diffuse",
        description="Lambert albedo Kd (the BRDF is Kd/pi)",
        subtype="COLOR",
        size=3,
        default=(0.8, 0.8, 0.8),
        min=0.0,
        soft_max=1.0,
    )
    ks: FloatVectorProperty(
        name="Specular",
        description="Blinn-Phong highlight reflectance Ks",
        subtype="COLOR",
        size=3,
        default=(0.04, 0.04, 0.04),
        min=0.0,
        soft_max=1.0,
    )
    shininess: FloatProperty(
        name="Shininess",
        description="Blinn-Phong exponent of the highlight",
        default=50.0,
        min=0.0,
        max=100000.0,
        soft_max=1000.0,
    )
    mirror: FloatVectorProperty(
        name="Mirror",
        description="Mirror reflectance Kr of the opaque part",
        subtype="COLOR",
        size=3,
        default=(0.0, 0.0, 0.0),
        min=0.0,
        max=1.0,
    )
    alpha: FloatProperty(
        name="Alpha",
        description="Opacity: 1 - alpha of the light is transmitted",
        default=1.0,
        min=0.0,
        max=1.0,
        subtype="FACTOR",
    )
    transmission: FloatVectorProperty(
        name="Transmission",
        description="Colour Kt of the transmitted light, applied at every crossing of the "
        "surface (camera, mirror and shadow rays)",
        subtype="COLOR",
        size=3,
        default=(1.0, 1.0, 1.0),
        min=0.0,
        max=1.0,
    )
    ior: FloatProperty(
        name="IOR",
        description="Index of refraction of the interior (1 = no bending)",
        default=1.5,
        min=1.0,
        max=10.0,
    )
    fresnel: EnumProperty(name="Fresnel", items=FRESNEL_MODES, default="EXACT")
    emission: FloatVectorProperty(
        name="Emission",
        description="Emitted radiance, W/(m^2 sr) per channel",
        subtype="COLOR",
        size=3,
        default=(0.0, 0.0, 0.0),
        min=0.0,
        soft_max=1.0,
    )

    @classmethod
    def register(cls) -> None:
        bpy.types.Material.whitted = PointerProperty(type=cls, name="Whitted")

    @classmethod
    def unregister(cls) -> None:
        del bpy.types.Material.whitted


class WhittedObjectSettings(bpy.types.PropertyGroup):
    """Per-object Whitted options."""

    analytic_sphere: BoolProperty(
        name="Render as Analytic Sphere",
        description="Trace this mesh as an exact sphere: centre at the object origin, radius "
        "from the farthest vertex times the largest scale",
        default=False,
    )

    @classmethod
    def register(cls) -> None:
        bpy.types.Object.whitted = PointerProperty(type=cls, name="Whitted")

    @classmethod
    def unregister(cls) -> None:
        del bpy.types.Object.whitted


CLASSES = (WhittedSceneSettings, WhittedMaterialSettings, WhittedObjectSettings)


def register() -> None:
    for cls in CLASSES:
        bpy.utils.register_class(cls)


def unregister() -> None:
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
