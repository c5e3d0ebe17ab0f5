"""Colour textures evaluated at hits, in Cycles' conventions: images, checkers, noise,
Voronoi cells, gradients, waves, bricks, magic and colour attributes, and graphs of colour
and value nodes over them (Mix, Invert, Gamma, Brightness/Contrast, Hue/Saturation, Color
Ramp, RGB Curves, Math, Map Range, Clamp, Separate and Combine Color; :class:`ColorOp`,
formulas in :mod:`engine.tracer.color_nodes`).

A base texture maps a texture-space point (x, y, z) to linear RGB. Where the point comes
from is the texture's ``coordinates`` (a mesh's UV map, its generated coordinates or
its object-space position, see :mod:`engine.tracer.texcoords`), moved by ``mapping`` (a
4x4 affine, a Mapping node) before the lookup. A graph's leaves are base textures, each
read at its own coordinates. A material with a texture multiplies its
Kd and the diffuse share of its Ka by the texture's colour (see
:class:`engine.tracer.scene.Materials`).
"""

from __future__ import annotations

import enum
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from . import brick, color_nodes, magic, noise, sky, voronoi, white_noise
from .blackbody import blackbody
from .color_nodes import (
    COLOR_INPUTS,
    LUMINANCE,
    VALUE_OUTPUTS,
    VECTOR_VALUE_OPERATIONS,
    ColorNode,
)
from .vec import apply_point


class TextureCoordinates(enum.IntEnum):
    """Where a texture's lookup point comes from."""

    UV = 0  # the mesh's UV map: (u, v, 0)
    GENERATED = 1  # the mesh's texture space (by default its bounding box) mapped to [0, 1]^3
    OBJECT = 2  # object-space position (metres of the object's own axes)
    COLOR = 3  # the mesh's render colour attribute, linear RGB (black where it has none)
    # per object (instance), constant over its surface: an Object Info node's outputs
    RANDOM = 4  # the object's random number in [0, 1] in every component
    OBJECT_COLOR = 5  # the object's colour (Object Properties > Viewport Display), linear
    LOCATION = 6  # the object's location, world space (metres)
    # per hit, from the ray and the surface (a Geometry node's outputs), world space
    POSITION = 7  # the hit point (metres)
    NORMAL = 8  # the shading normal before normal maps and bumps, facing the viewer
    TRUE_NORMAL = 9  # the geometric normal, facing the viewer
    INCOMING = 10  # unit vector back along the ray, toward where it came from
    BACKFACING = 11  # 1 where the ray hit the back of the surface, else 0, in every component
    # per hit, what kind of ray met it (a Light Path node's outputs): 1 or 0 in every component
    IS_CAMERA_RAY = 12
    IS_SHADOW_RAY = 13
    IS_DIFFUSE_RAY = 14  # always 0: Whitted traces no diffuse bounces
    IS_REFLECTION_RAY = 15  # a mirror's ray: Cycles' glossy and reflection rays
    IS_TRANSMISSION_RAY = 16
    IS_SINGULAR_RAY = 17  # a mirror's or a refraction's ray (every Whitted bounce is sharp)
    RAY_LENGTH = 18  # metres from the ray's start to the hit
    RAY_DEPTH = 19  # bounces before the hit (0 for camera and shadow rays)
    # a hair strand's (a Hair Info node's outputs) in every component, 0 off hair
    HAIR_INTERCEPT = 20  # fraction of the strand's length from its root
    HAIR_LENGTH = 21  # the strand's length (metres, object space)
    HAIR_THICKNESS = 22  # the strand's diameter there (metres, object space)
    HAIR_RANDOM = 23  # the strand's random number in [0, 1)
    HAIR_IS_STRAND = 24  # 1 on hair, 0 elsewhere
    # the smooth shading normal in object space, before normal maps and bumps, facing the
    # viewer (what an Image Texture's Box projection reads)
    OBJECT_NORMAL = 25


# the Hair Info kinds; the first four in the order of Mesh.corner_hair's channels
HAIR_INFO = (
    TextureCoordinates.HAIR_INTERCEPT,
    TextureCoordinates.HAIR_LENGTH,
    TextureCoordinates.HAIR_THICKNESS,
    TextureCoordinates.HAIR_RANDOM,
    TextureCoordinates.HAIR_IS_STRAND,
)
PER_OBJECT = {
    TextureCoordinates.RANDOM,
    TextureCoordinates.OBJECT_COLOR,
    TextureCoordinates.LOCATION,
}
LIGHT_PATH = {
    TextureCoordinates.IS_CAMERA_RAY,
    TextureCoordinates.IS_SHADOW_RAY,
    TextureCoordinates.IS_DIFFUSE_RAY,
    TextureCoordinates.IS_REFLECTION_RAY,
    TextureCoordinates.IS_TRANSMISSION_RAY,
    TextureCoordinates.IS_SINGULAR_RAY,
    TextureCoordinates.RAY_LENGTH,
    TextureCoordinates.RAY_DEPTH,
}
PER_HIT = {
    TextureCoordinates.POSITION,
    TextureCoordinates.NORMAL,
    TextureCoordinates.TRUE_NORMAL,
    TextureCoordinates.INCOMING,
    TextureCoordinates.BACKFACING,
    *LIGHT_PATH,
}
# coordinate kinds that are vectors (read as a value by their mean); the others are colours
VECTOR_COORDINATES = {
    TextureCoordinates.UV,
    TextureCoordinates.GENERATED,
    TextureCoordinates.OBJECT,
    TextureCoordinates.LOCATION,
    TextureCoordinates.POSITION,
    TextureCoordinates.NORMAL,
    TextureCoordinates.TRUE_NORMAL,
    TextureCoordinates.INCOMING,
}


class Interpolation(enum.IntEnum):
    CLOSEST = 0  # the texel the point falls in
    LINEAR = 1  # bilinear between the four nearest texel centres


class Extension(enum.IntEnum):
    """What an image shows outside [0, 1]^2."""

    REPEAT = 0  # tiles
    EXTEND = 1  # the edge texels stretch outward
    CLIP = 2  # black
    MIRROR = 3  # tiles, every other tile flipped


def _identity() -> np.ndarray:
    return np.eye(4)


@dataclass(frozen=True, eq=False)
class ImageTexture:
    """An image, ``pixels`` (h, w, 3) RGB, row 0 at the bottom (as Blender stores images and
    as v = 0 is the bottom of UV space): float32, or uint8 for 8-bit images (value / 255).
    Linear, or with ``srgb_encoded`` the sRGB encoding, decoded after interpolation as
    Cycles does with 8-bit sRGB images."""

    pixels: np.ndarray
    interpolation: Interpolation = Interpolation.LINEAR
    extension: Extension = Extension.REPEAT
    coordinates: TextureCoordinates = TextureCoordinates.UV
    mapping: np.ndarray = field(default_factory=_identity)  # (4, 4), texture space <- coords
    name: str = "image"
    srgb_encoded: bool = False
    vector: Texture | None = None  # a graph giving the lookup point, else ``coordinates``
    # how the point becomes (u, v): FLAT (its x, y), or wrapped from the centre of the unit
    # cube onto a SPHERE (longitude, latitude) or a TUBE (longitude, height), as Cycles; or
    # BOX: the image projected along the object's three axes, blended by ``box_blend`` by
    # the object-space normals ``box_normal`` gives (see box_weights); EQUIRECTANGULAR: an
    # Environment Texture, read along the view direction (see environment)
    projection: str = "FLAT"
    box_blend: float = 0.0
    box_normal: Texture | None = None


@dataclass(frozen=True, eq=False)
class CheckerTexture:
    """Cycles' Checker Texture: cubes of edge ``1 / scale`` alternate between two colours."""

    color1: tuple[float, float, float]
    color2: tuple[float, float, float]
    scale: float = 5.0
    coordinates: TextureCoordinates = TextureCoordinates.GENERATED
    mapping: np.ndarray = field(default_factory=_identity)
    name: str = "checker"
    vector: Texture | None = None  # a graph giving the lookup point, else ``coordinates``


@dataclass(frozen=True, eq=False)
class NoiseTexture:
    """Cycles' Noise Texture, 3D fBm (:func:`engine.tracer.noise.noise_texture`): its Color,
    or with ``factor`` its Factor in all three channels, at the point times ``scale``."""

    scale: float = 5.0
    detail: float = 2.0
    roughness: float = 0.5
    lacunarity: float = 2.0
    distortion: float = 0.0
    normalize: bool = True
    factor: bool = False
    coordinates: TextureCoordinates = TextureCoordinates.GENERATED
    mapping: np.ndarray = field(default_factory=_identity)
    name: str = "noise"
    vector: Texture | None = None  # a graph giving the lookup point, else ``coordinates``


@dataclass(frozen=True, eq=False)
class VoronoiTexture:
    """Cycles' Voronoi Texture, 3D F1 Euclidean (:func:`engine.tracer.voronoi.voronoi_f1`):
    its Color, or with ``distance`` its Distance in all three channels, at the point times
    ``scale``."""

    scale: float = 5.0
    randomness: float = 1.0
    distance: bool = False
    coordinates: TextureCoordinates = TextureCoordinates.GENERATED
    mapping: np.ndarray = field(default_factory=_identity)
    name: str = "voronoi"
    vector: Texture | None = None  # a graph giving the lookup point, else ``coordinates``


@dataclass(frozen=True, eq=False)
class GradientTexture:
    """Cycles' Gradient Texture: a grey ramp of the point, ``kind`` one of GRADIENT_KINDS,
    clamped to [0, 1] (:func:`gradient`)."""

    kind: str = "LINEAR"
    coordinates: TextureCoordinates = TextureCoordinates.GENERATED
    mapping: np.ndarray = field(default_factory=_identity)
    name: str = "gradient"
    vector: Texture | None = None  # a graph giving the lookup point, else ``coordinates``


@dataclass(frozen=True, eq=False)
class WaveTexture:
    """Cycles' Wave Texture (:func:`engine.tracer.noise.wave`): a grey of bands or rings,
    its Color and Factor alike, at the point times ``scale``."""

    scale: float = 5.0
    kind: str = "BANDS"  # or RINGS
    direction: str = "X"  # X, Y, Z, DIAGONAL (bands); X, Y, Z, SPHERICAL (rings)
    profile: str = "SIN"  # SIN, SAW, TRI
    phase: float = 0.0
    distortion: float = 0.0
    detail: float = 2.0
    detail_scale: float = 1.0
    detail_roughness: float = 0.5
    coordinates: TextureCoordinates = TextureCoordinates.GENERATED
    mapping: np.ndarray = field(default_factory=_identity)
    name: str = "wave"
    vector: Texture | None = None  # a graph giving the lookup point, else ``coordinates``


@dataclass(frozen=True, eq=False)
class BrickTexture:
    """Cycles' Brick Texture (:func:`engine.tracer.brick.brick`): bricks tinted between
    ``color1`` and ``color2``, mixed into ``mortar`` by the mortar factor; with ``factor``
    that factor in all three channels. At the point times ``scale``."""

    color1: tuple[float, float, float] = (0.8, 0.8, 0.8)
    color2: tuple[float, float, float] = (0.2, 0.2, 0.2)
    mortar: tuple[float, float, float] = (0.0, 0.0, 0.0)
    scale: float = 5.0
    mortar_size: float = 0.02
    mortar_smooth: float = 0.1
    bias: float = 0.0
    brick_width: float = 0.5
    row_height: float = 0.25
    offset: float = 0.5
    offset_frequency: int = 2
    squash: float = 1.0
    squash_frequency: int = 2
    factor: bool = False
    coordinates: TextureCoordinates = TextureCoordinates.GENERATED
    mapping: np.ndarray = field(default_factory=_identity)
    name: str = "brick"
    vector: Texture | None = None  # a graph giving the lookup point, else ``coordinates``


@dataclass(frozen=True, eq=False)
class MagicTexture:
    """Cycles' Magic Texture (:func:`engine.tracer.magic.magic`): its Color, or with
    ``factor`` its Factor (the mean of the colour) in all three channels, at the point
    times ``scale``."""

    scale: float = 5.0
    depth: int = 2
    distortion: float = 1.0
    factor: bool = False
    coordinates: TextureCoordinates = TextureCoordinates.GENERATED
    mapping: np.ndarray = field(default_factory=_identity)
    name: str = "magic"
    vector: Texture | None = None  # a graph giving the lookup point, else ``coordinates``


@dataclass(frozen=True, eq=False)
class AttributeTexture:
    """A mesh's colour attribute (a Color Attribute node): the colour interpolated from
    the hit triangle's corners; ``layer`` names the attribute ("": the render one)."""

    layer: str = ""
    coordinates: TextureCoordinates = TextureCoordinates.COLOR
    mapping: np.ndarray = field(default_factory=_identity)
    name: str = "colour attribute"


@dataclass(frozen=True, eq=False)
class CoordinateTexture:
    """A Texture Coordinate, UV Map or Object Info node's output: the hit's coordinates of
    kind ``coordinates``, moved by ``mapping``."""

    coordinates: TextureCoordinates = TextureCoordinates.GENERATED
    mapping: np.ndarray = field(default_factory=_identity)
    name: str = "texture coordinates"


@dataclass(frozen=True, eq=False)
class SkyTexture:
    """Blender's Sky Texture: the sky's radiance along the direction its point gives (a
    world's view direction when unlinked), the sun's disc left out (engine.tracer.sky)."""

    table: sky.SkyTable
    coordinates: TextureCoordinates = TextureCoordinates.GENERATED
    mapping: np.ndarray = field(default_factory=_identity)
    name: str = "sky"
    vector: Texture | None = None
    sun: sky.SunDisc | None = None  # its sun's disc (a world's sun light); None: none


BaseTexture = (
    ImageTexture
    | CheckerTexture
    | NoiseTexture
    | VoronoiTexture
    | GradientTexture
    | WaveTexture
    | BrickTexture
    | MagicTexture
    | SkyTexture
    | AttributeTexture
    | CoordinateTexture
)


@dataclass(frozen=True, eq=False)
class ColorOp:
    """A colour or value node evaluated at each hit. ``inputs`` are its inputs in the order
    :class:`engine.tracer.color_nodes.ColorNode` lists for its kind, each a texture (a
    base texture or another node, evaluated at the hit) or a constant: a float for a value
    input, an RGB tuple for a colour input. A texture on a value input is read by its
    luminance, as Blender converts a colour. ``params`` holds the node's settings,
    ``blend`` its blend, operation or mode, ``table`` a Color Ramp's or RGB Curves' baked
    (size, 3) table."""

    kind: ColorNode
    inputs: tuple[Texture | float | tuple[float, float, float], ...]
    params: tuple[float, ...] = ()
    blend: str = "MIX"
    table: np.ndarray | None = None
    name: str = "colour node"

    def apply(self, x: list) -> np.ndarray:
        """The node's output for evaluated inputs ``x`` (colours (n, 3) or (3,), values (n,)
        or floats): a colour, or a value (kinds in ``VALUE_OUTPUTS``)."""
        p, kind = self.params, self.kind
        column = color_nodes.column
        if kind == ColorNode.MIX:
            t = np.clip(x[0], 0.0, 1.0) if p[0] else x[0]
            out = color_nodes.mix(x[1], x[2], column(t), self.blend)
            return np.clip(out, 0.0, 1.0) if p[1] else out
        if kind == ColorNode.MIX_VALUE:
            t = np.clip(x[0], 0.0, 1.0) if p[0] else x[0]
            return (1.0 - t) * x[1] + t * x[2]
        if kind == ColorNode.INVERT:
            return color_nodes.invert(x[1], column(x[0]))
        if kind == ColorNode.GAMMA:
            return color_nodes.gamma(x[0], column(x[1]))
        if kind == ColorNode.BRIGHT_CONTRAST:
            return color_nodes.bright_contrast(x[0], column(x[1]), column(x[2]))
        if kind == ColorNode.HUE_SATURATION:
            return color_nodes.hue_saturation(x[4], *x[:4])
        if kind == ColorNode.RAMP:
            return color_nodes.ramp(x[0], np.asarray(self.table, np.float64), bool(p[0]))
        if kind in (ColorNode.CURVES, ColorNode.VECTOR_CURVES):
            table = np.asarray(self.table, np.float64)
            return color_nodes.curves(x[1], x[0], table, p[0], p[1], bool(p[2]))
        if kind == ColorNode.MATH:
            out = color_nodes.math(*(np.asarray(v, np.float64) for v in x), self.blend)
            return np.clip(out, 0.0, 1.0) if p[0] else out
        if kind == ColorNode.MAP_RANGE:
            return color_nodes.map_range(*x, bool(p[0]), self.blend)
        if kind == ColorNode.CLAMP:
            return color_nodes.clamp(*x, self.blend)
        if kind == ColorNode.SEPARATE:
            c = np.atleast_2d(np.asarray(x[0], np.float64))
            return color_nodes.separate(c, self.blend)[:, int(p[0])]
        if kind == ColorNode.VECTOR_MATH:
            return color_nodes.vector_math(*x, self.blend)
        if kind == ColorNode.MAPPING:
            return color_nodes.mapping(*x, self.blend)
        if kind == ColorNode.MIX_VECTOR:
            t = np.clip(x[0], 0.0, 1.0) if p[0] else x[0]
            return (1.0 - column(t)) * x[1] + column(t) * x[2]
        if kind == ColorNode.LAYER_WEIGHT:
            return color_nodes.layer_weight(*x, self.blend)
        if kind == ColorNode.FRESNEL:
            return color_nodes.fresnel(*x)
        if kind == ColorNode.WHITE_NOISE:
            point = np.atleast_2d(np.asarray(x[0], np.float64))
            return white_noise.white_noise(point, x[1], int(p[0]), self.blend == "COLOR")
        if kind == ColorNode.GREY:
            return np.asarray(x[0], np.float64) @ color_nodes.LUMINANCE
        if kind == ColorNode.FLOAT_CURVE:
            grey = np.repeat(np.asarray(x[1], np.float64)[..., None], 3, axis=-1)
            table = np.asarray(self.table, np.float64)
            return color_nodes.curves(grey, x[0], table, p[0], p[1], bool(p[2]))[..., 0]
        if kind == ColorNode.VECTOR_ROTATE:
            return color_nodes.vector_rotate(*x, self.blend, bool(p[0]))
        if kind == ColorNode.BLACKBODY:
            return blackbody(x[0])
        return color_nodes.combine(*x, self.blend)

    @property
    def value_output(self) -> bool:
        """Whether the node gives a value (a grey where a colour or vector is read)."""
        if self.kind == ColorNode.VECTOR_MATH:
            return self.blend in VECTOR_VALUE_OPERATIONS
        if self.kind == ColorNode.WHITE_NOISE:
            return self.blend == "VALUE"
        return self.kind in VALUE_OUTPUTS


VECTOR_KINDS = {
    ColorNode.VECTOR_MATH,
    ColorNode.MAPPING,
    ColorNode.MIX_VECTOR,
    ColorNode.VECTOR_ROTATE,
    ColorNode.VECTOR_CURVES,
}


def is_vector(texture: Texture) -> bool:
    """Whether a texture's output is a vector (read as a value by the mean of its
    components, as Blender converts a vector; a colour by its luminance)."""
    if isinstance(texture, CoordinateTexture):
        return texture.coordinates in VECTOR_COORDINATES
    if not isinstance(texture, ColorOp) or texture.value_output:
        return False
    return texture.kind in VECTOR_KINDS or (
        texture.kind == ColorNode.COMBINE and texture.blend == "XYZ"
    )


Texture = BaseTexture | ColorOp
CoordinateSource = np.ndarray | Callable[[TextureCoordinates], np.ndarray]
MEAN_POINTS = 4096  # points a procedural texture's mean is taken over
ATTRIBUTE_MEAN = 0.5  # the grey a colour attribute stands for before the meshes are read


def nodes(texture: Texture) -> list[Texture]:
    """Every node of a texture graph (colour nodes, base textures and the graphs giving
    base textures their points), each once, in the order first reached."""
    found: list[Texture] = []
    seen: set[int] = set()
    pending = [texture]
    while pending:
        node = pending.pop()
        if id(node) in seen:
            continue
        seen.add(id(node))
        found.append(node)
        if isinstance(node, ColorOp):
            pending += [x for x in reversed(node.inputs) if isinstance(x, Texture)]
        elif getattr(node, "vector", None) is not None:
            pending.append(node.vector)
        if getattr(node, "box_normal", None) is not None:
            pending.append(node.box_normal)
    return found


def leaves(texture: Texture) -> list[BaseTexture]:
    """The base textures a texture graph reads, each once, in the order first reached."""
    return [node for node in nodes(texture) if not isinstance(node, ColorOp)]


def image_leaves(texture: Texture) -> list[BaseTexture]:
    """The leaves of a texture graph without the normals Box projected images read."""
    found = leaves(texture)
    normals = {id(leaf.box_normal) for leaf in found if getattr(leaf, "box_normal", None)}
    return [leaf for leaf in found if id(leaf) not in normals]


def coordinate_kinds(texture: Texture) -> frozenset[TextureCoordinates]:
    """The coordinate kinds a texture graph reads (base textures whose point comes from a
    vector graph read none of their own)."""
    return frozenset(
        leaf.coordinates for leaf in leaves(texture) if getattr(leaf, "vector", None) is None
    )


# Cycles nudges checker coordinates so faces lying exactly on a cell border (a unit cube's
# generated coordinates) fall on one side: p -> (p + 1e-6) * 0.999999.
CHECKER_NUDGE = 1e-6


def shows_attribute(texture: Texture) -> bool:
    """Whether a texture shows a mesh's colour attribute and nothing else (through its
    colour nodes): its colour at a hit follows from the attribute's alone."""
    found = leaves(texture)
    return len(found) == 1 and isinstance(found[0], AttributeTexture)


def evaluate(texture: Texture, coords: CoordinateSource) -> np.ndarray:
    """Linear RGB (n, 3) float64 of ``texture`` at texture coordinates ``coords``: (n, 3)
    for every leaf, or a function giving the (n, 3) coordinates of each kind."""
    coords_of = coords if callable(coords) else (lambda _kind: coords)
    return _graph(texture, lambda leaf, normals: _base(leaf, coords_of(leaf.coordinates), normals))


def _graph(texture: Texture, leaf: Callable[..., np.ndarray]) -> np.ndarray:
    """(n, 3) of a texture graph whose leaves show ``leaf(base texture, normals)`` (n, 3),
    ``normals`` what a Box projected image's normal graph gives (else None); every node
    and leaf is evaluated once however many inputs it feeds. Black where a node's result
    is not finite (a huge power)."""
    done: dict[int, np.ndarray] = {}
    # a leaf reading its own coordinates: its rows are the hits'
    first = next(n for n in leaves(texture) if getattr(n, "vector", None) is None)

    def colour(node: Texture) -> np.ndarray:
        if id(node) not in done:
            normals = None
            if getattr(node, "box_normal", None) is not None:
                normals = np.atleast_2d(colour(node.box_normal))
            if isinstance(node, ColorOp):
                done[id(node)] = _output(node, colour)
            elif getattr(node, "vector", None) is not None:
                points = np.broadcast_to(colour(node.vector), (rows(), 3))
                done[id(node)] = _base(node, np.asarray(points, np.float64), normals)
            else:
                done[id(node)] = leaf(node, normals)
        return done[id(node)]

    def rows() -> int:
        return colour(first).shape[0]

    with np.errstate(invalid="ignore", over="ignore"):
        out = np.array(np.broadcast_to(colour(texture), (rows(), 3)), np.float64)
    return np.where(np.isfinite(out).all(axis=1)[:, None], out, 0.0)


def _output(node: ColorOp, colour: Callable[[Texture], np.ndarray]) -> np.ndarray:
    """A node's output as a colour ((n, 3) or (3,); a value as a grey), its texture inputs
    read through ``colour`` (texture -> (n, 3)), colours by their luminance where the
    input is a value."""

    def read(x, is_colour: bool):
        if isinstance(x, Texture):
            c = colour(x)
            if is_colour:
                return c
            return c.mean(axis=-1) if is_vector(x) else c @ LUMINANCE
        if is_colour:
            return np.broadcast_to(np.asarray(x, np.float64), (3,))
        return float(x)

    out = node.apply(
        [read(x, c) for x, c in zip(node.inputs, COLOR_INPUTS[node.kind], strict=True)]
    )
    if node.value_output:
        return np.asarray(out, np.float64)[..., None] * np.ones(3)
    return np.asarray(out, np.float64)


def constant_color(node: ColorOp) -> np.ndarray:
    """The output (3,) of a node whose inputs are all constants (a value as a grey), finite
    or not (a node fed by it may still give a number, as an infinity compared is)."""

    def no_texture(texture: Texture) -> np.ndarray:
        raise ValueError(f"'{node.name}' reads the texture '{texture.name}'")

    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        return np.array(np.broadcast_to(_output(node, no_texture), (1, 3))[0])


def _base(
    texture: BaseTexture, coords: np.ndarray, normals: np.ndarray | None = None
) -> np.ndarray:
    """Linear RGB (n, 3) float64 of a base texture at its coordinates ``coords`` (n, 3)
    (``normals`` (n, 3): the object-space normals a Box projected image reads)."""
    if isinstance(texture, AttributeTexture):  # the coordinates are the colour
        return np.where(np.isfinite(coords), coords, 0.0)
    with np.errstate(invalid="ignore"):  # non-finite coordinates (broken UVs) give NaN
        point = apply_point(np.asarray(texture.mapping, np.float64), coords)
    if isinstance(texture, CoordinateTexture):
        return point
    if isinstance(texture, CheckerTexture):
        return _checker(texture, point)
    if isinstance(texture, ImageTexture):
        if texture.projection == "BOX":
            return _box(texture, point, normals)
        return _image(texture, *_projected(texture.projection, point))
    return _procedural(texture, point)


def box_weights(normals: np.ndarray, blend: float) -> np.ndarray:
    """(n, 3) weights of the X, Y and Z projections of a Box projected image at object-space
    normals (n, 3), Cycles' svm_node_tex_image_box: with |N| / sum |N| as barycentric
    coordinates of a triangle whose corners are the three faces, the corners (beyond
    (1 + blend) / 2 of a pair's sum) take one face, the edges between a ramp of two over
    ``blend``, the middle all three; blend 0 picks one face (X where none is larger)."""
    n = np.abs(np.nan_to_num(normals))
    total = n.sum(axis=1, keepdims=True)
    n = np.where(total > 0.0, n / np.where(total > 0.0, total, 1.0), [1.0, 0.0, 0.0])
    nx, ny, nz = n[:, 0], n[:, 1], n[:, 2]
    limit = 0.5 * (1.0 + blend)
    weight = np.zeros_like(n)
    x = (nx > limit * (nx + ny)) & (nx > limit * (nx + nz))
    y = ~x & (ny > limit * (nx + ny)) & (ny > limit * (ny + nz))
    z = ~x & ~y & (nz > limit * (nx + nz)) & (nz > limit * (ny + nz))
    weight[x, 0], weight[y, 1], weight[z, 2] = 1.0, 1.0, 1.0
    rest = ~(x | y | z)
    if blend <= 0.0:
        weight[rest, 0] = 1.0  # no valid choice: one side, as Cycles
        return weight

    def ramp(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        share = np.divide(a, a + b, out=np.full_like(a, 0.5), where=(a + b) > 0.0)
        return np.clip((share - 0.5 * (1.0 - blend)) / blend, 0.0, 1.0)

    xy = rest & (nz < (1.0 - limit) * (ny + nx))
    yz = rest & ~xy & (nx < (1.0 - limit) * (ny + nz))
    xz = rest & ~xy & ~yz & (ny < (1.0 - limit) * (nx + nz))
    middle = rest & ~xy & ~yz & ~xz
    weight[xy, 0] = ramp(nx, ny)[xy]
    weight[xy, 1] = 1.0 - weight[xy, 0]
    weight[yz, 1] = ramp(ny, nz)[yz]
    weight[yz, 2] = 1.0 - weight[yz, 1]
    weight[xz, 0] = ramp(nx, nz)[xz]
    weight[xz, 2] = 1.0 - weight[xz, 0]
    weight[middle] = ((2.0 - limit) * n[middle] + (limit - 1.0)) / (2.0 * limit - 1.0)
    return weight


def _box(texture: ImageTexture, point: np.ndarray, normals: np.ndarray | None) -> np.ndarray:
    """A Box projected image at mapped points (n, 3): the X projection reads (y, z), Y (x, z)
    and Z (y, x), each mirrored on the side where Cycles mirrors it so that no face shows
    its image flipped, weighted by :func:`box_weights`."""
    if normals is None:
        normals = np.tile([1.0, 0.0, 0.0], (point.shape[0], 1))
    weight = box_weights(normals, texture.box_blend)
    x, y, z = point[:, 0], point[:, 1], point[:, 2]
    sides = (
        (np.where(normals[:, 0] < 0.0, 1.0 - y, y), z),
        (np.where(normals[:, 1] > 0.0, 1.0 - x, x), z),
        (np.where(normals[:, 2] > 0.0, 1.0 - y, y), x),
    )
    out = np.zeros((point.shape[0], 3))
    for axis, (u, v) in enumerate(sides):
        seen = np.flatnonzero(weight[:, axis] > 0.0)
        if seen.size:
            out[seen] += weight[seen, axis, None] * _image(texture, u[seen], v[seen])
    return out


def _projected(projection: str, point: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(u, v) of points (n, 3) by an Image Texture's projection (Cycles' map_to_sphere and
    map_to_tube of the point moved from [0, 1]^3 to [-1, 1]^3; 0 at the centre or axis)."""
    if projection == "FLAT":
        return point[:, 0], point[:, 1]
    x, y, z = ((point[:, k] - 0.5) * 2.0 for k in range(3))
    turn = np.arctan2(x, y)
    if projection == "SPHERE":
        size = np.sqrt(x * x + y * y + z * z)
        on_axis = (x == 0.0) & (y == 0.0)
        u = np.where(on_axis, 0.0, 0.5 - turn / (2.0 * np.pi))
        cosine = np.clip(z / np.where(size > 0.0, size, 1.0), -1.0, 1.0)
        v = 1.0 - np.arccos(cosine) / np.pi
        return np.where(size > 0.0, u, 0.0), np.where(size > 0.0, v, 0.0)
    around = np.hypot(x, y) > 0.0
    u = (1.0 - turn / np.pi) * 0.5
    return np.where(around, u, 0.0), np.where(around, (z + 1.0) * 0.5, 0.0)


def _procedural(texture: BaseTexture, point: np.ndarray) -> np.ndarray:
    """(n, 3) of a procedural texture at mapped points ``point`` (n, 3): its kernel's
    colour, or its value as a grey, at the points times the texture's Scale (a gradient
    has none); black where a point or the result is not finite."""
    finite = np.isfinite(point).all(axis=1)
    scale = getattr(texture, "scale", 1.0)
    out = _KERNELS[type(texture)](texture, np.where(finite[:, None], point, 0.0) * scale)
    if out.ndim == 1:
        out = np.repeat(out[:, None], 3, axis=1)
    return np.where((finite & np.isfinite(out).all(axis=1))[:, None], out, 0.0)


GRADIENT_KINDS = (
    "LINEAR",
    "QUADRATIC",
    "EASING",
    "DIAGONAL",
    "SPHERICAL",
    "QUADRATIC_SPHERE",
    "RADIAL",
)
SPHERE_BIAS = 0.999999  # Cycles' radius bias: exactly 0 on a unit sphere


def gradient(point: np.ndarray, kind: str) -> np.ndarray:
    """Cycles' ``gradient_texture`` (n,) of points (n, 3), before the clamp: linear x,
    quadratic max(x, 0)^2, easing 3r^2 - 2r^3 of r = x in [0, 1], diagonal (x + y) / 2,
    radial atan2(y, x) / 2 pi + 1/2, spherical r = max(0.999999 - |p|, 0) (or r^2)."""
    x, y, z = point[:, 0], point[:, 1], point[:, 2]
    if kind == "LINEAR":
        return x
    if kind == "QUADRATIC":
        return np.maximum(x, 0.0) ** 2
    if kind == "EASING":
        r = np.clip(x, 0.0, 1.0)
        return 3.0 * r * r - 2.0 * r * r * r
    if kind == "DIAGONAL":
        return (x + y) * 0.5
    if kind == "RADIAL":
        return np.arctan2(y, x) / (2.0 * np.pi) + 0.5
    r = np.maximum(SPHERE_BIAS - np.sqrt(x * x + y * y + z * z), 0.0)
    return r * r if kind == "QUADRATIC_SPHERE" else r


def _magic(t: MagicTexture, p: np.ndarray) -> np.ndarray:
    color = magic.magic(p, t.depth, t.distortion)
    return color.mean(axis=1) if t.factor else color


def _brick(t: BrickTexture, p: np.ndarray) -> np.ndarray:
    tint, mortar = brick.brick(
        p,
        t.mortar_size,
        t.mortar_smooth,
        t.bias,
        t.brick_width,
        t.row_height,
        t.offset,
        t.offset_frequency,
        t.squash,
        t.squash_frequency,
    )
    if t.factor:
        return mortar
    color1, color2 = np.asarray(t.color1, np.float64), np.asarray(t.color2, np.float64)
    bricks = color1 + tint[:, None] * (color2 - color1)
    return bricks + mortar[:, None] * (np.asarray(t.mortar, np.float64) - bricks)


def _wave(t: WaveTexture, p: np.ndarray) -> np.ndarray:
    # a Detail below 0 has no octave: NaN, shown black as Cycles shows it
    return noise.wave(
        p,
        t.kind,
        t.direction,
        t.profile,
        t.phase,
        t.distortion,
        t.detail,
        t.detail_scale,
        t.detail_roughness,
    )


def _voronoi(t: VoronoiTexture, p: np.ndarray) -> np.ndarray:
    distance, color = voronoi.voronoi_f1(p, t.randomness)
    return distance if t.distance else color


def _noise(t: NoiseTexture, p: np.ndarray) -> np.ndarray:
    return noise.noise_texture(
        p, t.detail, t.roughness, t.lacunarity, t.distortion, t.normalize, not t.factor
    )


def _gradient(t: GradientTexture, p: np.ndarray) -> np.ndarray:
    return np.clip(gradient(p, t.kind), 0.0, 1.0)


def _sky(t: SkyTexture, p: np.ndarray) -> np.ndarray:
    return sky.sky_radiance(t.table, p)


# each procedural texture's kernel: (texture, scaled points (n, 3)) -> (n, 3) or a grey (n,)
_KERNELS = {
    NoiseTexture: _noise,
    VoronoiTexture: _voronoi,
    GradientTexture: _gradient,
    WaveTexture: _wave,
    BrickTexture: _brick,
    MagicTexture: _magic,
    SkyTexture: _sky,
}


def environment(texture: Texture, directions: np.ndarray) -> np.ndarray:
    """Linear RGB (n, 3) of the world seen along world ``directions`` (n, 3, unit): an
    equirectangular map (an ImageTexture, Cycles' Environment Texture) moved by its
    mapping first, u = 1/2 - atan2(y, x) / (2 pi) (+X at the centre, +Y a quarter to the
    left), v = 1/2 + atan2(z, |(x, y)|) / pi (+Z at the top); or a texture graph, whose
    coordinates of every kind are the direction, as a world shader's are in Cycles."""
    if not is_environment_map(texture):
        return evaluate(texture, _world_coordinates(directions))
    d = apply_point(np.asarray(texture.mapping, np.float64), directions)
    u = 0.5 - np.arctan2(d[:, 1], d[:, 0]) / (2.0 * np.pi)
    v = 0.5 + np.arctan2(d[:, 2], np.hypot(d[:, 0], d[:, 1])) / np.pi
    return _image(texture, u, v)


def is_environment_map(texture: Texture | None) -> bool:
    """Whether a world's texture is an Environment Texture (an equirectangular map), not a
    graph (an Image Texture in the world is one)."""
    return isinstance(texture, ImageTexture) and texture.projection == "EQUIRECTANGULAR"


def _world_coordinates(directions: np.ndarray) -> Callable[[TextureCoordinates], np.ndarray]:
    """A world graph's coordinates: the view direction for every kind, and its reverse for
    the normal (Cycles' background shading point faces the ray: N = -D)."""
    reverse = -directions
    return lambda kind: reverse if kind == TextureCoordinates.OBJECT_NORMAL else directions


def sphere_lattice(count: int) -> np.ndarray:
    """(count, 3) unit directions spread evenly over the sphere (a Fibonacci lattice), each
    standing for 4 pi / count steradians."""
    i = np.arange(count) + 0.5
    z = 1.0 - 2.0 * i / count
    angle = np.pi * (3.0 - np.sqrt(5.0)) * i
    ring = np.sqrt(1.0 - z * z)
    return np.stack([ring * np.cos(angle), ring * np.sin(angle), z], axis=1)


def environment_mean(texture: Texture) -> np.ndarray:
    """The mean linear RGB (3,) of the world over all directions: of an equirectangular map,
    its rows weighted by the solid angle they cover (cos of their latitude), mapping
    ignored; of a graph, over directions spread evenly on the sphere (a Fibonacci lattice
    of ``MEAN_POINTS``)."""
    if not is_environment_map(texture):
        return evaluate(texture, _world_coordinates(sphere_lattice(MEAN_POINTS))).mean(axis=0)
    rows = _row_means(texture)
    h = rows.shape[0]
    weights = np.cos(((np.arange(h) + 0.5) / h - 0.5) * np.pi)
    return (rows * weights[:, None]).sum(axis=0) / weights.sum()


def texture_mean(texture: Texture) -> np.ndarray:
    """The mean linear RGB (3,) of a texture: with one leaf, over that leaf's image (a
    checker: of its colours; a colour attribute: grey 0.5) with the nodes applied to every
    texel before the mean; otherwise (a procedural leaf, or several leaves) over points
    spread across the unit cube of each leaf's coordinates ([-1, 1]^3 for object
    coordinates and positions, a grey 0.5 for colour attributes; for normals and the view,
    a ball seen from afar: the view +Z, the normals uniform over its disk, half the points
    seen from behind), mapping included. A Box projected image counts as one leaf: its
    faces' weights sum to 1, so its mean is its image's."""
    found = image_leaves(texture)
    base = found[0]
    if len(found) == 1 and isinstance(base, CheckerTexture):
        colors = np.array([base.color1, base.color2], np.float64)
        return through_nodes(texture, colors).mean(axis=0)
    if len(found) == 1 and isinstance(base, AttributeTexture):  # unknown before the meshes
        return through_nodes(texture, np.full((1, 3), ATTRIBUTE_MEAN)).mean(axis=0)
    if len(found) == 1 and isinstance(base, ImageTexture):
        return _row_means(base, lambda linear: through_nodes(texture, linear)).mean(axis=0)
    points = np.random.default_rng(0).uniform(0.0, 1.0, (MEAN_POINTS, 3))

    def spread(kind: TextureCoordinates) -> np.ndarray:
        if kind in {TextureCoordinates.OBJECT, TextureCoordinates.POSITION}:
            return 2.0 * points - 1.0
        if kind == TextureCoordinates.COLOR:
            return np.full_like(points, ATTRIBUTE_MEAN)
        if kind == TextureCoordinates.BACKFACING:  # half the surfaces seen from behind
            return np.repeat((points[:, 2:] < 0.5).astype(np.float64), 3, axis=1)
        if kind in LIGHT_PATH:  # as the light a surface sends others is reached: not by
            return np.zeros_like(points)  # the camera, no bounce, no length
        if kind == TextureCoordinates.INCOMING:
            return np.broadcast_to(np.array([0.0, 0.0, 1.0]), points.shape)
        if kind in PER_HIT:  # the normals of a ball seen from +Z: uniform over its disk
            radius, angle = np.sqrt(points[:, 0]), 2.0 * np.pi * points[:, 1]
            rim = np.sqrt(1.0 - radius * radius)
            return np.stack([radius * np.cos(angle), radius * np.sin(angle), rim], axis=1)
        return points

    return evaluate(texture, spread).mean(axis=0)


def value_mean(texture: Texture) -> float:
    """The mean of a texture read as a value (a mask, a roughness): its mean colour's
    luminance, or for a vector the mean of its components."""
    mean = texture_mean(texture)
    return float(mean.mean() if is_vector(texture) else mean @ LUMINANCE)


def through_nodes(texture: Texture, colors: np.ndarray) -> np.ndarray:
    """The colour (n, 3) a texture shows where its leaves show ``colors`` (n, 3) (meant for
    a texture of one leaf: its nodes applied to that leaf's colours)."""
    return _graph(texture, lambda _leaf, _normals: colors)


ROWS_PER_BLOCK = 64  # image rows decoded at once by _row_means (bounded memory)


def image_row_blocks(texture: ImageTexture):
    """(first row, linear RGB (rows, w, 3) float64) of the image, a block of rows at a time
    (an 8-bit image through a 256-entry table), so an 8K map needs no full-size float copy."""
    pixels = texture.pixels
    table = None
    if pixels.dtype == np.uint8:
        table = np.arange(256) / 255.0
        table = srgb_to_linear(table) if texture.srgb_encoded else table
    for start in range(0, pixels.shape[0], ROWS_PER_BLOCK):
        block = pixels[start : start + ROWS_PER_BLOCK]
        if table is not None:
            yield start, table[block]
        else:
            linear = np.asarray(block, np.float64)
            yield start, srgb_to_linear(linear) if texture.srgb_encoded else linear


def _row_means(texture: ImageTexture, through=None) -> np.ndarray:
    """Mean linear RGB of each image row (h, 3); each block's texels (n, 3) first go
    ``through`` a function when given."""
    means = np.empty((texture.pixels.shape[0], 3))
    for start, linear in image_row_blocks(texture):
        if through is not None:
            linear = through(linear.reshape(-1, 3)).reshape(linear.shape)
        means[start : start + linear.shape[0]] = linear.mean(axis=1)
    return means


def image_column_blocks(texture: ImageTexture, columns: int):
    """(first row, linear RGB (rows, c, 3), the runs' column edges (c + 1,)) of the image,
    a block of rows at a time, each row averaged down to c = min(width, ``columns``) runs
    of neighbouring texels (of unequal lengths where the width is not a multiple of c)."""
    width = texture.pixels.shape[1]
    c = min(width, columns)
    edges = np.linspace(0, width, c + 1).astype(np.int64)
    counts = np.diff(edges)[None, :, None]
    for start, linear in image_row_blocks(texture):
        if c == width:
            yield start, linear, edges
        else:
            yield start, np.add.reduceat(linear, edges[:-1], axis=1) / counts, edges


def _checker(texture: CheckerTexture, point: np.ndarray) -> np.ndarray:
    """Cycles' ``svm_checker``: colour 1 where the parities of the cell indices |floor(p)|
    satisfy (x even == y even) == z odd, colour 2 elsewhere."""
    p = (point * texture.scale + CHECKER_NUDGE) * (1.0 - CHECKER_NUDGE)
    cell = np.floor(p)
    odd = cell != 2.0 * np.floor(0.5 * cell)  # |cell| odd; several times cheaper than %
    first = (odd[:, 0] == odd[:, 1]) == odd[:, 2]
    return np.where(
        first[:, None],
        np.asarray(texture.color1, np.float64),
        np.asarray(texture.color2, np.float64),
    )


def srgb_to_linear(c: np.ndarray) -> np.ndarray:
    """The sRGB transfer function's inverse (IEC 61966-2-1), per channel."""
    return np.where(c <= 0.04045, c / 12.92, ((np.maximum(c, 0.04045) + 0.055) / 1.055) ** 2.4)


def _texel_index(i: np.ndarray, size: int, extension: Extension) -> np.ndarray:
    """Integer texel indices ``i`` brought into [0, size) by the extension mode (CLIP clamps
    here; :func:`_inside` then drops what lies outside)."""
    if extension == Extension.REPEAT:
        return np.mod(i, size)
    if extension == Extension.MIRROR:
        period = np.mod(i, 2 * size)
        return np.where(period < size, period, 2 * size - 1 - period)
    return np.clip(i, 0, size - 1)


def _inside(i: np.ndarray, size: int, extension: Extension) -> np.ndarray:
    """(n, 1) weight 1 for texels that exist, 0 for CLIP's texels outside the image."""
    if extension != Extension.CLIP:
        return np.ones((i.shape[0], 1))
    return ((i >= 0) & (i < size)).astype(np.float64)[:, None]


def _reduced(u: np.ndarray, extension: Extension) -> np.ndarray:
    """Coordinates brought into one period of the extension ([0, 1) repeating, [0, 2)
    mirrored, [-1, 2] otherwise, which shows the same texels), so texel indices of huge
    coordinates stay exact integers."""
    if extension == Extension.REPEAT:
        return u - np.floor(u)
    if extension == Extension.MIRROR:
        return u - 2.0 * np.floor(0.5 * u)
    return np.clip(u, -1.0, 2.0)


def _unit(pixels: np.ndarray) -> float:
    """What one step of the pixels' type is worth: 1/255 for 8-bit images, else 1."""
    return 1.0 / 255.0 if pixels.dtype == np.uint8 else 1.0


def _image(texture: ImageTexture, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Image lookup at (u, v): texel (i, j) covers [i/w, (i+1)/w) x [j/h, (j+1)/h), its
    centre at ((i + 0.5)/w, (j + 0.5)/h), as Cycles' image kernel. CLIP shows black
    outside the image; with Linear interpolation the texels beyond the border count as
    black, so the image fades out over half a texel."""
    pixels = texture.pixels
    h, w = pixels.shape[:2]
    finite = np.isfinite(u) & np.isfinite(v)
    ext = texture.extension
    u, v = _reduced(np.where(finite, u, 0.0), ext), _reduced(np.where(finite, v, 0.0), ext)
    if texture.interpolation == Interpolation.CLOSEST:
        i, j = np.floor(u * w).astype(np.int64), np.floor(v * h).astype(np.int64)
        weight = _inside(i, w, ext) * _inside(j, h, ext)
        color = pixels[_texel_index(j, h, ext), _texel_index(i, w, ext)] * (weight * _unit(pixels))
    else:
        x, y = u * w - 0.5, v * h - 0.5
        x0, y0 = np.floor(x), np.floor(y)
        fx, fy = (x - x0)[:, None], (y - y0)[:, None]
        i0, j0 = x0.astype(np.int64), y0.astype(np.int64)
        color = np.zeros((u.shape[0], 3))
        unit = _unit(pixels)
        # the two texel columns and rows the point lies between: (index, exists, weight)
        columns = [
            (_texel_index(i0 + d, w, ext), _inside(i0 + d, w, ext), f)
            for d, f in ((0, 1.0 - fx), (1, fx))
        ]
        rows = [
            (_texel_index(j0 + d, h, ext), _inside(j0 + d, h, ext), f)
            for d, f in ((0, 1.0 - fy), (1, fy))
        ]
        for i, i_in, wx in columns:
            for j, j_in, wy in rows:
                color += pixels[j, i] * ((wx * wy * unit) * i_in * j_in)
    if texture.srgb_encoded:
        color = srgb_to_linear(color)
    return np.where(finite[:, None], color, 0.0)
