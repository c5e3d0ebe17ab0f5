"""Plain-data scene model of the tracer: numpy arrays only, no Blender types.

All positions, directions and transforms are float64 in world space (metres).
Re-centring on the camera and the conversion to float32 happen later, in
:mod:`engine.tracer.accel`, so the data here keeps full precision.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np

from .irradiance import AmbientByNormal
from .lobes import lobe_width
from .panorama import Panorama
from .textures import Texture


class FresnelMode(enum.IntEnum):
    """How a transmissive surface splits light between reflection and refraction."""

    CONSTANT = 0  # foreground*alpha + background*(1-alpha), as the classic slides
    EXACT = 1  # unpolarised dielectric Fresnel equations
    SCHLICK = 2  # Schlick with Lazanyi's error term, cosine on the less dense side


class DisplacementMethod(enum.IntEnum):
    """How a material's displacement shows, as Blender's Material > Settings > Displacement."""

    BUMP = 0  # Bump Only: the shading normal is bent, the mesh stays
    TRUE = 1  # Displacement Only: the mesh's vertices move, their normals follow
    BOTH = 2  # Displacement and Bump: the vertices move, the normal is bent as by BUMP


class LightType(enum.IntEnum):
    POINT = 0
    SPOT = 1
    SUN = 2
    AREA = 3
    MESH = 4  # emissive triangles (Cycles' mesh lights)
    SPHERE = 5  # an emissive analytic sphere: radius_m, radiance color * power_w


# Lights that are surfaces rays can meet (a mirror ray sees them)
SURFACE_LIGHTS = (LightType.MESH, LightType.SPHERE)


class AreaShape(enum.IntEnum):
    SQUARE = 0
    RECTANGLE = 1
    DISK = 2
    ELLIPSE = 3


class Projection(enum.IntEnum):
    PERSPECTIVE = 0
    ORTHOGRAPHIC = 1
    PANORAMIC = 2  # Camera.panorama says which


class SensorFit(enum.IntEnum):
    AUTO = 0
    HORIZONTAL = 1
    VERTICAL = 2


# Mix Shaders by a texture nested deeper than this shade as their own row (a mix at the
# factor's mean): at most 2^3 rows per hit, each tracing its own rays
MAX_MIX_DEPTH = 3


@dataclass
class Materials:
    """Materials table, one row per material (struct of arrays).

    Colours are linear RGB, shape (n, 3). The response of a surface is
    ``emission + alpha * (local + mirror * L_reflected) + (1 - alpha) * transmitted``,
    where ``local`` is ambient + Lambert + Blinn-Phong and ``transmitted`` is
    ``reflection_tint * F * L_reflected + transmission * (1 - F) * L_refracted``, the split
    by ``fresnel``; emission is added whatever the opacity (a glowing glass still glows).
    ``transmission`` tints the light at every crossing, so a ray through a glass slab of
    colour C leaves with C^2, and shadow rays through it too. A material with a
    ``texture`` (an index into ``Scene.textures``; -1 for none) multiplies its Kd, and the
    diffuse share of its Ka (``min(Ka, Kd)``), by the texture's colour where a ray hits it.
    """

    ka: np.ndarray  # ambient reflectance, multiplies the world's ambient radiance
    kd: np.ndarray  # diffuse albedo (the BRDF is kd/pi)
    ks: np.ndarray  # specular reflectance of the Blinn-Phong highlight
    shininess: np.ndarray  # Blinn-Phong exponent e >= 0, shape (n,)
    mirror: np.ndarray  # mirror reflectance of the opaque part
    alpha: np.ndarray  # opacity in [0, 1]; 1 - alpha is refracted, shape (n,)
    ior: np.ndarray  # index of refraction of the material's interior, shape (n,)
    fresnel: np.ndarray  # FresnelMode per material, int8, shape (n,)
    emission: np.ndarray  # emitted radiance, W/(m^2 sr) per channel
    # (n, 3) per-channel factor on light refracted or passed through, at each crossing
    transmission: np.ndarray | None = None
    # (n, 3) per-channel factor on the Fresnel-reflected share of the transmissive part
    reflection_tint: np.ndarray | None = None
    texture: np.ndarray | None = None  # (n,) int32 texture per material, -1 for none
    # (n,) int32 tangent-space normal map (a texture index) per material, -1 for none, and
    # its strength (n,): see engine.tracer.normal_maps
    normal_texture: np.ndarray | None = None
    normal_strength: np.ndarray | None = None
    # (n,) int32 texture whose luminance is a GGX roughness r at hits, -1 for none: the
    # highlight takes the exponent of r and keeps its albedo (see engine.tracer.lobes)
    roughness_texture: np.ndarray | None = None
    # (n,) int32 texture whose luminance multiplies ``alpha`` at hits (a cut-out mask: leaves,
    # decals), -1 for none
    alpha_texture: np.ndarray | None = None
    # (n,) int32 height texture (its luminance) of a bump map, -1 for none, with its
    # strength and distance (n,; negative distance: inverted), see engine.tracer.bump
    bump_texture: np.ndarray | None = None
    bump_strength: np.ndarray | None = None
    bump_distance: np.ndarray | None = None
    # (n,) int32 height texture (its luminance) of the material's displacement, -1 for none:
    # Blender's Material Output > Displacement from a Displacement node, which moves the
    # vertices of its meshes along their normals by (height - midlevel) x scale and/or bends
    # the shading normal by a bump of distance ``displacement_scale``, strength 1, before
    # the shaders' own normal and bump maps, which start from it (``displacement_method``,
    # int8 DisplacementMethod); (n,) its scale, metres per unit of height, and midlevel;
    # (n,) bool whether the scale is in object space (then it grows with the object's scale
    # along the normal, Triangles.normal_scale)
    displacement_texture: np.ndarray | None = None
    displacement_scale: np.ndarray | None = None
    displacement_midlevel: np.ndarray | None = None
    displacement_object: np.ndarray | None = None
    displacement_method: np.ndarray | None = None
    # (n, 3) the mean colour of the colour texture where it also tints the reflection (a
    # metal's textured base colour: its F0), 0 elsewhere: there the highlight, the mirror
    # and all of the world's light the surface reflects (its Ka) take C / mean at hits
    glossy_tint_mean: np.ndarray | None = None
    # (n,) int32 texture of the emission, -1 for none, and its mean colour (n, 3): a hit glows
    # with emission x C / mean (``emission`` is what the surface lights the scene with)
    emission_texture: np.ndarray | None = None
    emission_mean: np.ndarray | None = None
    pass_index: np.ndarray | None = None  # (n,) int32 Blender's material pass index
    crypto: np.ndarray | None = None  # (n,) float32 Cryptomatte id of the name (0: none)
    # (n,) in [0, 1]: the share of the surface that is a holdout (a Holdout shader or a
    # holdout object): seen by the camera it makes the film clear there, as in Cycles
    holdout: np.ndarray | None = None
    # (n,) in [0, 1]: the share of the highlight that is the glint of the lobe the mirror ray
    # traces; emissive surfaces (which mirror rays see) add to the rest only, lamps with a
    # size by the share their glint draws (engine.tracer.lamps), lamps without to all of it
    mirrored_highlight: np.ndarray | None = None
    # (n,) the angular width (radians, the GGX alpha) of the lobes the mirror ray traces,
    # which splits a lamp with a size between their glint and the mirror ray
    # (engine.tracer.lamps.glint_weight); missing: the highlight's own, from its exponent
    mirrored_width: np.ndarray | None = None
    # (n,) in [0, 1]: the share of the mirror reflectance whose lobes also draw the glint
    # (a coat's mirror draws none); what the mirror ray leaves of a lamp with a size to the
    # glint is this times the glint's weight. Missing: all of it
    mirror_glinted: np.ndarray | None = None
    # Fresnel's rise toward grazing views (engine.tracer.grazing): seen at view cosine c, a
    # term X is X + X_rise S(c), S 0 facing the surface and 1 at grazing, shaped by exact
    # Fresnel of index ratio ``grazing_eta`` for the share ``grazing_dielectric`` and by
    # Schlick's (1 - c)^5 for the rest; the highlight's S is taken at each light's V.H.
    # (n, 3) each, 0: the term does not change with the view (the classic Whitted terms).
    mirror_rise: np.ndarray | None = None
    ks_rise: np.ndarray | None = None
    ka_rise: np.ndarray | None = None
    kd_rise: np.ndarray | None = None
    # (n, 3) the share of Ka (and of its rise) that is rough highlight lobes' albedo, which
    # takes the world's light about the lobe (engine.tracer.glossy_world); the rest of Ka
    # takes it about the normal. 0: all of it (the classic ambient term)
    ka_glossy: np.ndarray | None = None
    ka_glossy_rise: np.ndarray | None = None
    # (n,) the exponent of those rough lobes (a mix's smooth lobe aside); missing: shininess
    ka_glossy_shininess: np.ndarray | None = None
    # (n, 3) what the emission gains toward grazing views (a coat's fall: < 0), as the rest
    emission_rise: np.ndarray | None = None
    grazing_eta: np.ndarray | None = None  # (n,) >= 1; 1: no dielectric rise
    grazing_dielectric: np.ndarray | None = None  # (n,) in [0, 1]
    # (n,) the exponent of the lobe whose share of the rise Ka and Kd keep (a mix's rough
    # lobe; lobes.grazing_damping_rows); the mirror's rise is never damped
    grazing_shininess: np.ndarray | None = None
    # (n,) bool: a shadow catcher's row (Blender's Object > Visibility > Shadow Catcher):
    # seen by the camera it shows only the shadows on it, as clear film darkened by the share
    # of its light the shadows take; other rays see the material itself
    shadow_catcher: np.ndarray | None = None
    # (n,) int32 texture whose luminance (clamped to [0, 1]) is the factor of a Mix Shader
    # that varies per hit, -1 for none, and (n, 2) int32 the rows it mixes: a hit on such a
    # row shades as the first row with weight 1 - f plus the second with weight f (rows
    # may mix further rows); the row's own terms (a mix at the socket's factor) serve shadow
    # rays, passes and the light it emits
    mix_texture: np.ndarray | None = None
    mix_rows: np.ndarray | None = None
    names: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        rows = self.kd.shape[0]
        if self.transmission is None:
            self.transmission = np.ones((rows, 3))
        if self.reflection_tint is None:
            self.reflection_tint = np.ones((rows, 3))
        if self.texture is None:
            self.texture = np.full(rows, -1, np.int32)
        if self.normal_texture is None:
            self.normal_texture = np.full(rows, -1, np.int32)
        if self.normal_strength is None:
            self.normal_strength = np.ones(rows)
        if self.roughness_texture is None:
            self.roughness_texture = np.full(rows, -1, np.int32)
        if self.alpha_texture is None:
            self.alpha_texture = np.full(rows, -1, np.int32)
        if self.bump_texture is None:
            self.bump_texture = np.full(rows, -1, np.int32)
        if self.emission_texture is None:
            self.emission_texture = np.full(rows, -1, np.int32)
        if self.emission_mean is None:
            self.emission_mean = np.ones((rows, 3))
        if self.glossy_tint_mean is None:
            self.glossy_tint_mean = np.zeros((rows, 3))
        if self.bump_strength is None:
            self.bump_strength = np.ones(rows)
        if self.bump_distance is None:
            self.bump_distance = np.ones(rows)
        if self.displacement_texture is None:
            self.displacement_texture = np.full(rows, -1, np.int32)
        if self.displacement_scale is None:
            self.displacement_scale = np.zeros(rows)
        if self.displacement_object is None:
            self.displacement_object = np.zeros(rows, bool)
        if self.displacement_midlevel is None:
            self.displacement_midlevel = np.zeros(rows)
        if self.displacement_method is None:
            self.displacement_method = np.full(rows, DisplacementMethod.BUMP, np.int8)
        if self.pass_index is None:
            self.pass_index = np.zeros(rows, np.int32)
        if self.mirrored_highlight is None:
            self.mirrored_highlight = np.zeros(rows)
        if self.ka_glossy_shininess is None:
            self.ka_glossy_shininess = np.asarray(self.shininess, np.float64).copy()
        if self.mirror_glinted is None:
            self.mirror_glinted = np.ones(rows)
        if self.mirrored_width is None:
            self.mirrored_width = lobe_width(self.shininess)
        if self.crypto is None:
            self.crypto = np.zeros(rows, np.float32)
        if self.holdout is None:
            self.holdout = np.zeros(rows)
        for rise in (
            "mirror_rise",
            "ks_rise",
            "ka_rise",
            "kd_rise",
            "emission_rise",
            "ka_glossy",
            "ka_glossy_rise",
        ):
            if getattr(self, rise) is None:
                setattr(self, rise, np.zeros((rows, 3)))
        if self.grazing_eta is None:
            self.grazing_eta = np.ones(rows)
        if self.grazing_dielectric is None:
            self.grazing_dielectric = np.zeros(rows)
        if self.grazing_shininess is None:
            self.grazing_shininess = np.asarray(self.shininess, np.float64).copy()
        if self.shadow_catcher is None:
            self.shadow_catcher = np.zeros(rows, bool)
        if self.mix_texture is None:
            self.mix_texture = np.full(rows, -1, np.int32)
        if self.mix_rows is None:
            self.mix_rows = np.repeat(np.arange(rows, dtype=np.int32)[:, None], 2, axis=1)

    def __len__(self) -> int:
        return int(self.kd.shape[0])

    @property
    def rises(self) -> np.ndarray:
        """(n,) bool: some term of the material changes toward grazing views."""
        columns = (self.mirror_rise, self.ks_rise, self.ka_rise, self.kd_rise, self.emission_rise)
        return np.any([np.abs(c).max(axis=1) > 0.0 for c in columns], axis=0)

    def texture_columns(self) -> tuple[np.ndarray, ...]:
        """The (n,) texture-index columns: colour, normal map, roughness, alpha mask, bump,
        displacement, emission, mix factor."""
        return (
            self.texture,
            self.normal_texture,
            self.roughness_texture,
            self.alpha_texture,
            self.bump_texture,
            self.displacement_texture,
            self.emission_texture,
            self.mix_texture,
        )

    def with_mixed(self, rows: np.ndarray) -> np.ndarray:
        """``rows`` and every row their per-hit Mix Shaders mix, however deep."""
        found = np.unique(np.asarray(rows, np.int64))
        for _ in range(MAX_MIX_DEPTH):
            mixed = found[self.mix_texture[found] >= 0]
            grown = np.union1d(found, self.mix_rows[mixed].ravel())
            if grown.size == found.size:
                break
            found = grown
        return found

    @property
    def glossy_tinted(self) -> np.ndarray:
        """(n,) bool: the colour texture tints the reflection too (``glossy_tint_mean``)."""
        return (np.asarray(self.texture) >= 0) & (np.asarray(self.glossy_tint_mean) > 0.0).all(1)

    @property
    def moves_vertices(self) -> np.ndarray:
        """(n,) bool: the material's displacement moves its meshes' vertices."""
        method = np.asarray(self.displacement_method)
        return (np.asarray(self.displacement_texture) >= 0) & (method != DisplacementMethod.BUMP)

    @property
    def bends_by_displacement(self) -> np.ndarray:
        """(n,) bool: the material's displacement bends the shading normal (a bump)."""
        method = np.asarray(self.displacement_method)
        return (np.asarray(self.displacement_texture) >= 0) & (method != DisplacementMethod.TRUE)

    @property
    def straight(self) -> np.ndarray:
        """(n,) bool: what passes the material goes straight on (ior 1, constant split), as
        through a cut-out or a Transparent BSDF."""
        return (np.asarray(self.ior) == 1.0) & (np.asarray(self.fresnel) == FresnelMode.CONSTANT)

    @property
    def transmits(self) -> np.ndarray:
        """(n,) bool: the material lets light through somewhere (alpha < 1, or a mask)."""
        return (np.asarray(self.alpha) < 1.0) | (np.asarray(self.alpha_texture) >= 0)

    @classmethod
    def from_rows(cls, rows: list[dict]) -> Materials:
        """Build the table from dicts with the field names above (missing = default)."""
        defaults = default_material()
        get = [{**defaults, **row} for row in rows] or [defaults]

        def col(key: str, dtype=np.float64) -> np.ndarray:
            return np.array([r[key] for r in get], dtype=dtype)

        return cls(
            ka=col("ka").reshape(-1, 3),
            kd=col("kd").reshape(-1, 3),
            ks=col("ks").reshape(-1, 3),
            shininess=col("shininess"),
            mirror=col("mirror").reshape(-1, 3),
            alpha=col("alpha"),
            ior=col("ior"),
            fresnel=col("fresnel", np.int8),
            emission=col("emission").reshape(-1, 3),
            transmission=col("transmission").reshape(-1, 3),
            reflection_tint=col("reflection_tint").reshape(-1, 3),
            texture=col("texture", np.int32),
            normal_texture=col("normal_texture", np.int32),
            normal_strength=col("normal_strength"),
            roughness_texture=col("roughness_texture", np.int32),
            alpha_texture=col("alpha_texture", np.int32),
            bump_texture=col("bump_texture", np.int32),
            bump_strength=col("bump_strength"),
            bump_distance=col("bump_distance"),
            displacement_texture=col("displacement_texture", np.int32),
            displacement_scale=col("displacement_scale"),
            displacement_object=col("displacement_object", bool),
            displacement_midlevel=col("displacement_midlevel"),
            displacement_method=col("displacement_method", np.int8),
            emission_texture=col("emission_texture", np.int32),
            emission_mean=col("emission_mean").reshape(-1, 3),
            glossy_tint_mean=col("glossy_tint_mean").reshape(-1, 3),
            pass_index=col("pass_index", np.int32),
            mirrored_highlight=col("mirrored_highlight"),
            mirror_glinted=np.array([r.get("mirror_glinted", 1.0) for r in get], np.float64),
            mirrored_width=np.array(
                [r.get("mirrored_width", lobe_width(r["shininess"])) for r in get],
                np.float64,
            ),
            holdout=col("holdout"),
            mirror_rise=col("mirror_rise").reshape(-1, 3),
            ks_rise=col("ks_rise").reshape(-1, 3),
            ka_rise=col("ka_rise").reshape(-1, 3),
            ka_glossy=col("ka_glossy").reshape(-1, 3),
            ka_glossy_rise=col("ka_glossy_rise").reshape(-1, 3),
            ka_glossy_shininess=np.array(
                [r.get("ka_glossy_shininess", r["shininess"]) for r in get], np.float64
            ),
            kd_rise=col("kd_rise").reshape(-1, 3),
            emission_rise=col("emission_rise").reshape(-1, 3),
            grazing_eta=col("grazing_eta"),
            grazing_dielectric=col("grazing_dielectric"),
            grazing_shininess=np.array(
                [r.get("grazing_shininess", r["shininess"]) for r in get], np.float64
            ),
            shadow_catcher=col("shadow_catcher", bool),
            mix_texture=col("mix_texture", np.int32),
            mix_rows=np.array(
                [r.get("mix_rows", (i, i)) for i, r in enumerate(get)], np.int32
            ).reshape(-1, 2),
            names=[str(r.get("name", f"material{i}")) for i, r in enumerate(get)],
        )


def default_material() -> dict:
    """The material used where none is assigned: Blender's default grey, diffuse."""
    return {
        "name": "default",
        "ka": (0.8, 0.8, 0.8),
        "kd": (0.8, 0.8, 0.8),
        "ks": (0.0, 0.0, 0.0),
        "shininess": 50.0,
        "mirror": (0.0, 0.0, 0.0),
        "alpha": 1.0,
        "ior": 1.5,
        "fresnel": int(FresnelMode.EXACT),
        "emission": (0.0, 0.0, 0.0),
        "transmission": (1.0, 1.0, 1.0),
        "reflection_tint": (1.0, 1.0, 1.0),
        "texture": -1,
        "normal_texture": -1,
        "normal_strength": 1.0,
        "roughness_texture": -1,
        "alpha_texture": -1,
        "bump_texture": -1,
        "bump_strength": 1.0,
        "bump_distance": 1.0,
        "displacement_texture": -1,
        "displacement_scale": 0.0,
        "displacement_object": False,
        "displacement_midlevel": 0.0,
        "displacement_method": int(DisplacementMethod.BUMP),
        "emission_texture": -1,
        "emission_mean": (1.0, 1.0, 1.0),
        "glossy_tint_mean": (0.0, 0.0, 0.0),
        "pass_index": 0,
        "mirrored_highlight": 0.0,
        "holdout": 0.0,
        "mirror_rise": (0.0, 0.0, 0.0),
        "ks_rise": (0.0, 0.0, 0.0),
        "ka_rise": (0.0, 0.0, 0.0),
        "ka_glossy": (0.0, 0.0, 0.0),
        "ka_glossy_rise": (0.0, 0.0, 0.0),
        "kd_rise": (0.0, 0.0, 0.0),
        "emission_rise": (0.0, 0.0, 0.0),
        "grazing_eta": 1.0,
        "grazing_dielectric": 0.0,
        "shadow_catcher": False,
        "mix_texture": -1,
    }


@dataclass
class Mesh:
    """A triangle mesh in object space with one or more instances.

    ``corner_normals`` (m, 3, 3) holds one unit normal per triangle corner for
    smooth shading; ``None`` means flat shading everywhere. Each instance is a
    4x4 object-to-world matrix; the mesh data is stored once.
    """

    vertices: np.ndarray  # (n, 3) float64, object space
    triangles: np.ndarray  # (m, 3) int32 indices into vertices
    material_ids: np.ndarray  # (m,) int32 rows of the materials table
    corner_normals: np.ndarray | None = None  # (m, 3, 3) float64, object space
    # (m,) bool the triangle is shaded smooth (Blender's face flag; a flat face's corner
    # normals are its face normal), read by true displacement, which recomputes smooth
    # normals; None: every triangle is smooth where ``corner_normals`` is given
    smooth: np.ndarray | None = None
    # the corner normals are split per face corner (sharp edges, custom normals: Blender's
    # Corner domain), not one per vertex; true displacement moves them by the change of
    # the vertex normals, as Cycles does
    split_normals: bool = False
    corner_uvs: np.ndarray | None = None  # (m, 3, 2) UV map per triangle corner
    # (m, 3, 3) linear RGB of the render colour attribute per triangle corner
    corner_colors: np.ndarray | None = None
    # (m, 3, 4) per corner of a hair tube: its strand's Hair Info, the intercept, length,
    # thickness and random number (TextureCoordinates.HAIR_*); None: not hair
    corner_hair: np.ndarray | None = None
    # (m, 3, 4) per corner: the UV map's unit tangent (object space) and the bitangent's
    # sign, as Blender's MikkTSpace gives them; read by tangent-space normal maps
    corner_tangents: np.ndarray | None = None
    # Texture space (location, half size), object space: generated coordinates map
    # location - size .. location + size to [0, 1]; None: the vertices' bounding box.
    texture_space: tuple[np.ndarray, np.ndarray] | None = None
    # (n, 3) vertex positions before deformation (shape keys, armatures), object space:
    # what generated coordinates are made from; None: ``vertices``
    undeformed: np.ndarray | None = None
    instances: np.ndarray = field(default_factory=lambda: np.eye(4)[None])  # (k, 4, 4)
    # (k,) int32 light-linking object of each instance (see Light.receivers); None: none
    instance_objects: np.ndarray | None = None
    # (k,) int32 each instance's object pass index (Blender's Object Index pass); None: 0
    instance_pass_index: np.ndarray | None = None
    # (k, 2) float32 each instance's Cryptomatte object and asset ids; None: 0
    instance_crypto: np.ndarray | None = None
    # (k, 4) each instance's Object Info: random number in [0, 1], object colour (linear
    # RGB); None: 0 and white
    instance_info: np.ndarray | None = None
    name: str = "mesh"
    visible_to_camera: bool = True
    casts_shadows: bool = True
    visible_to_glossy: bool = True  # seen by mirror reflection rays
    visible_to_transmission: bool = True  # seen by refraction rays


@dataclass
class Spheres:
    """Analytic spheres in world space, with per-sphere ray visibility (None = visible)."""

    centers: np.ndarray  # (s, 3) float64
    radii: np.ndarray  # (s,) float64, > 0
    material_ids: np.ndarray  # (s,) int32
    visible_to_camera: np.ndarray | None = None  # (s,) bool
    casts_shadows: np.ndarray | None = None  # (s,) bool
    visible_to_glossy: np.ndarray | None = None  # (s,) bool, seen by mirror reflection rays
    visible_to_transmission: np.ndarray | None = None  # (s,) bool, seen by refraction rays
    # Texture coordinates: each sphere's object-to-world matrix (object coordinates are the
    # hit point mapped back by it; None: the centre, scaled by the radius) and its object's
    # texture space (location, half size) for generated coordinates (None: the unit cube).
    object_matrices: np.ndarray | None = None  # (s, 4, 4), or (f, 4, 4) with frame_index
    texture_spaces: np.ndarray | None = None  # (s, 2, 3), or (f, 2, 3) with frame_index
    # (s,) int32: the row of object_matrices and texture_spaces each sphere takes, so the
    # points of a point cloud share their object's; None: a row per sphere
    frame_index: np.ndarray | None = None
    objects: np.ndarray | None = None  # (s,) int32 light-linking object (see Light.receivers)
    pass_index: np.ndarray | None = None  # (s,) int32 object pass index; None: 0
    crypto: np.ndarray | None = None  # (s, 2) float32 Cryptomatte object, asset ids; None: 0
    info: np.ndarray | None = None  # (s, 4) Object Info: random number, colour; None: 0, white

    def __len__(self) -> int:
        return int(self.radii.shape[0])

    @classmethod
    def empty(cls) -> Spheres:
        return cls(np.zeros((0, 3)), np.zeros(0), np.zeros(0, np.int32))


@dataclass
class Light:
    """One light in Blender's terms and units.

    ``power_w`` is Blender's Power for point, spot and area lights (watts) and
    Strength for the sun (irradiance, W/m^2). ``color`` multiplies it per
    channel (Blender's colour x 2^exposure). ``matrix`` is the light's
    object-to-world transform: it emits along its local -Z (spot, sun, area).
    A MESH light is the world-space ``triangles`` of emissive surfaces, each side of
    each triangle emitting radiance ``color * power_w`` (W/(m^2 sr)) times its row of
    ``triangle_radiance`` when given, as in Cycles.
    """

    type: LightType
    color: tuple[float, float, float]
    power_w: float
    matrix: np.ndarray  # (4, 4) float64
    radius_m: float = 0.0  # point / spot: soft size
    angle_rad: float = 0.0  # sun: angular diameter
    spot_size_rad: float = np.pi / 4  # spot: full cone angle
    spot_blend: float = 0.15
    shape: AreaShape = AreaShape.SQUARE
    size_x_m: float = 1.0  # area: size (or diameter) along local X
    size_y_m: float = 1.0  # area: along local Y (RECTANGLE, ELLIPSE)
    spread_rad: float = np.pi  # area: Blender's Spread, the soft box's full opening angle
    casts_shadows: bool = True
    # Ray Visibility, as in Cycles: a lamp with a size is seen by camera, mirror (glossy)
    # and refraction (transmission) rays (engine.tracer.lamps); a light not visible to
    # diffuse (glossy) lights no diffuse part (no highlight)
    visible_to_camera: bool = True
    visible_to_diffuse: bool = True
    visible_to_glossy: bool = True
    visible_to_transmission: bool = True
    name: str = "light"
    triangles: np.ndarray | None = None  # MESH: (k, 3, 3) float64, world space
    triangle_radiance: np.ndarray | None = None  # MESH: (k, 3) per-triangle factor, >= 0
    # MESH: (k,) the materials row each triangle came from; SPHERE: (1,) its sphere's row
    triangle_material: np.ndarray | None = None
    # (objects,) bool: which light-linking objects (Mesh.instance_objects, Spheres.objects)
    # receive this light, Blender's light linking; None: every surface does
    receivers: np.ndarray | None = None
    # (objects,) bool: which of them cast its shadows, Blender's shadow linking; None: all
    blockers: np.ndarray | None = None
    # the world's sun (World.sun: a Sky Texture's disc or an HDRI's sun): rays see it as
    # they see the world, not through transparent film, and it goes to the Environment
    # pass, not Emission
    of_world: bool = False

    @property
    def position(self) -> np.ndarray:
        return np.asarray(self.matrix, np.float64)[:3, 3]

    @property
    def direction(self) -> np.ndarray:
        """Unit emission axis (local -Z) in world space."""
        z = -np.asarray(self.matrix, np.float64)[:3, 2]
        return z / max(np.linalg.norm(z), 1e-300)

    @property
    def is_soft(self) -> bool:
        """Whether the light has a size, so its shadows take several samples."""
        if self.type in (LightType.POINT, LightType.SPOT, LightType.SPHERE):
            return self.radius_m > 0.0
        if self.type == LightType.SUN:
            return self.angle_rad > 0.0
        return True  # area and mesh lights


@dataclass(frozen=True)
class DepthOfField:
    """A thin lens in Cycles' terms: rays leave a point of the aperture and meet the
    pinhole ray on the plane of focus, so only that plane is sharp.

    The aperture lies in the camera's XY plane, centred on the camera: a disk of
    ``radius`` (metres; Blender's ``lens / (2 * f-stop)``, lens in metres, or
    ``1 / (2 * f-stop)`` for an orthographic camera) or, with 3 or more ``blades``,
    the regular polygon inscribed in that disk, turned by ``rotation`` (radians). The
    aperture's X extent is divided by ``ratio`` (anamorphic bokeh).
    """

    radius: float
    focus_distance: float  # metres along the view axis to the plane of focus
    blades: int = 0  # 0 (or fewer than 3): round aperture
    rotation: float = 0.0
    ratio: float = 1.0


@dataclass
class Camera:
    """A Blender camera: looks down its local -Z with +Y up.

    Lengths in millimetres are Blender's lens/sensor values; ``matrix`` is the
    camera's object-to-world transform (scale is ignored).
    """

    matrix: np.ndarray  # (4, 4) float64
    projection: Projection = Projection.PERSPECTIVE
    lens_mm: float = 50.0
    sensor_width_mm: float = 36.0
    sensor_height_mm: float = 24.0
    sensor_fit: SensorFit = SensorFit.AUTO
    ortho_scale: float = 6.0
    shift_x: float = 0.0
    shift_y: float = 0.0
    clip_start: float = 0.1
    clip_end: float = 1000.0
    # Indices of refraction of the media around the camera, outermost first (air below
    # them); None: the closed transmissive objects that enclose the camera, found by
    # engine.tracer.camera_media.
    media: tuple[float, ...] | None = None
    depth_of_field: DepthOfField | None = None  # None: a pinhole camera
    panorama: Panorama | None = None  # a PANORAMIC camera's projection

    @property
    def aperture(self) -> DepthOfField | None:
        """The depth of field when its aperture is open (radius > 0), else None: a pinhole."""
        dof = self.depth_of_field
        return dof if dof is not None and dof.radius > 0.0 else None


@dataclass
class World:
    """What rays see when they escape, and the ambient light on surfaces.

    With a ``background_texture`` (an equirectangular map, or a texture graph read along
    the direction, see :func:`engine.tracer.textures.environment`) an escaped ray sees
    ``background`` times its colour in its direction; the ambient term is ``ambient``
    (the mean over directions) times ``ambient_by_normal``'s ratio at each normal.
    """

    background: tuple[float, float, float] = (0.05, 0.05, 0.05)  # radiance, or map factor
    ambient: tuple[float, float, float] = (0.05, 0.05, 0.05)  # Ia, radiance
    camera_sees_background: bool = True  # False for film transparent
    background_texture: Texture | None = None
    # The mist pass (engine.tracer.aovs.mist_factor): start and depth (m) and falloff exponent
    mist: tuple[float, float, float] = (5.0, 25.0, 2.0)
    # The Ambient Occlusion pass: what lies nearer than this (m) occludes a point
    ao_distance: float = 10.0
    # The sun of a Sky Texture (its disc) or of an HDRI, lit and seen as a sun light
    sun: Light | None = None
    # the ambient light by the normal over its mean (engine.tracer.irradiance: nine
    # harmonics and a map's sun); None: the same from every direction
    ambient_by_normal: AmbientByNormal | None = None


@dataclass
class Scene:
    camera: Camera
    materials: Materials
    meshes: list[Mesh] = field(default_factory=list)
    spheres: Spheres = field(default_factory=Spheres.empty)
    lights: list[Light] = field(default_factory=list)
    world: World = field(default_factory=World)
    textures: list[Texture] = field(default_factory=list)  # see Materials.texture
    # The camera the depth and mist passes measure from: the frame's at every instant of a
    # blurred shutter, as Cycles measures them; None: ``camera``
    pass_camera: Camera | None = None

    @property
    def every_light(self) -> list[Light]:
        """The scene's lights and, last, the world's sun (World.sun) if it has one."""
        return self.lights if self.world.sun is None else [*self.lights, self.world.sun]
