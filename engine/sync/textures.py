"""Texture nodes -> tracer textures: an Image, Checker, Noise, Voronoi, Gradient, Wave,
Brick or Magic Texture or a Color Attribute feeding a colour input, or an opacity (an alpha
mask: an image's Alpha, a checker's Fac, a noise's Factor, a Voronoi's Distance, or a
texture's colour read as its luminance), and graphs of colour and value nodes over them
(``COLOR_NODES``; every input may be a texture).

The texture's Vector input may come, through Mapping nodes, from a Texture Coordinate
node (UV, Generated, Object) or a UV Map node; unlinked, an image reads the UV map and
a checker the generated coordinates, as in Cycles. Anything else is noted and read as
the default. Image pixels are read once per image and render (``ImageCache``).
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import NamedTuple

import numpy as np

from ..tracer import color_nodes, sky
from ..tracer.color_nodes import COLOR_INPUTS, ColorNode
from ..tracer.preetham import preetham_table
from ..tracer.textures import (
    AttributeTexture,
    BrickTexture,
    CheckerTexture,
    ColorOp,
    CoordinateTexture,
    Extension,
    GradientTexture,
    ImageTexture,
    Interpolation,
    MagicTexture,
    NoiseTexture,
    SkyTexture,
    Texture,
    TextureCoordinates,
    VoronoiTexture,
    WaveTexture,
    image_leaves,
)
from .node_specs import COLOR_NODES, OUTPUTS, reads_output
from .shader_values import Groups, group_key, input_value, socket_value, upstream

# procedural textures whose Color and value outputs are one grey: one texture serves both
ONE_GREY = {"ShaderNodeTexGradient", "ShaderNodeTexWave"}
MAX_COLOR_NODES = 32  # deeper graphs of colour nodes are cut off
COORDINATE_OUTPUTS = {
    "UV": TextureCoordinates.UV,
    "Generated": TextureCoordinates.GENERATED,
    "Object": TextureCoordinates.OBJECT,
}
INTERPOLATION = {"Closest": Interpolation.CLOSEST, "Linear": Interpolation.LINEAR}
EXTENSION = {
    "REPEAT": Extension.REPEAT,
    "EXTEND": Extension.EXTEND,
    "CLIP": Extension.CLIP,
    "MIRROR": Extension.MIRROR,
}
# Byte images in these colour spaces hold linear values (no transfer curve to undo); the
# gamut of those other than Rec.709 is not converted (noted).
REC709_LINEAR_SPACES = {"Non-Color", "Linear Rec.709", "scene_linear"}
OTHER_LINEAR_SPACES = ("Linear ", "ACEScg", "ACES2065-1")
MISSING_IMAGE = (1.0, 0.0, 1.0)  # Cycles' colour for an image it cannot load
ALPHA_KEY = -1  # appended to a texture node's key for the texture of its Alpha output
FACTOR_KEY = -2  # appended to a procedural texture's key for the texture of its value
ATTRIBUTE_OUTPUTS = {"Color", "Vector", "Factor"}  # an Attribute node's outputs read
# nodes whose outputs are per-hit values (engine.tracer.textures.CoordinateTexture): the
# kind each output gives (the UV Map node's one output: UV)
COORDINATE_NODES = {
    "ShaderNodeTexCoord": {
        "UV": TextureCoordinates.UV,
        "Generated": TextureCoordinates.GENERATED,
        "Object": TextureCoordinates.OBJECT,
    },
    "ShaderNodeUVMap": {"UV": TextureCoordinates.UV},
    "ShaderNodeObjectInfo": {
        "Random": TextureCoordinates.RANDOM,
        "Color": TextureCoordinates.OBJECT_COLOR,
        "Location": TextureCoordinates.LOCATION,
    },
    "ShaderNodeLightPath": {
        "Is Camera Ray": TextureCoordinates.IS_CAMERA_RAY,
        "Is Shadow Ray": TextureCoordinates.IS_SHADOW_RAY,
        "Is Diffuse Ray": TextureCoordinates.IS_DIFFUSE_RAY,
        "Is Volume Scatter Ray": TextureCoordinates.IS_DIFFUSE_RAY,  # none traced: 0 too
        "Is Glossy Ray": TextureCoordinates.IS_REFLECTION_RAY,
        "Is Reflection Ray": TextureCoordinates.IS_REFLECTION_RAY,
        "Is Transmission Ray": TextureCoordinates.IS_TRANSMISSION_RAY,
        "Is Singular Ray": TextureCoordinates.IS_SINGULAR_RAY,
        "Ray Length": TextureCoordinates.RAY_LENGTH,
        "Ray Depth": TextureCoordinates.RAY_DEPTH,
    },
    "ShaderNodeHairInfo": {
        "Intercept": TextureCoordinates.HAIR_INTERCEPT,
        "Length": TextureCoordinates.HAIR_LENGTH,
        "Thickness": TextureCoordinates.HAIR_THICKNESS,
        "Random": TextureCoordinates.HAIR_RANDOM,
        "Is Strand": TextureCoordinates.HAIR_IS_STRAND,
    },
    "ShaderNodeNewGeometry": {
        "Position": TextureCoordinates.POSITION,
        "Normal": TextureCoordinates.NORMAL,
        "True Normal": TextureCoordinates.TRUE_NORMAL,
        "Incoming": TextureCoordinates.INCOMING,
        "Backfacing": TextureCoordinates.BACKFACING,
    },
}


class TextureRef(NamedTuple):
    """A resolved texture and the key (its node) that tells textures apart."""

    key: tuple  # shader_values.group_key of its node, and what of it is read
    texture: Texture


class NormalMapRef(NamedTuple):
    """A tangent-space normal map: its texture and the Normal Map node's strength."""

    texture: TextureRef
    strength: float


class BumpRef(NamedTuple):
    """A Bump node: its height texture (luminance), strength and distance (negative when
    inverted)."""

    texture: TextureRef
    strength: float
    distance: float


class ImageCache:
    """Pixels per image (see :func:`image_pixels`), read once per render and shared by the
    textures (and shutter instants) that show the image."""

    def __init__(self) -> None:
        self.pixels: dict[tuple, tuple[np.ndarray, bool]] = {}
        # what a world derives from an environment map (engine.sync.world), kept with its
        # pixels so a viewport's world syncs do not derive it again
        self.derived: dict[tuple, tuple] = {}

    def of(
        self, image, notes: list[str], premultiply: bool = True, alpha: bool = False
    ) -> tuple[np.ndarray, bool]:
        """The image's pixels (h, w, 3), or its alpha channel in all three, and whether
        they are sRGB-encoded (see :func:`image_pixels`)."""
        space = image.colorspace_settings.name
        key = (image.as_pointer(), space, tuple(image.size), premultiply, alpha)
        if key not in self.pixels:
            self.pixels[key] = image_pixels(image, notes, premultiply, alpha)
        return self.pixels[key]


class NoPixels(ImageCache):
    """Resolves textures without reading any image (one black texel each): for panels,
    which redraw often and only show what drives a material."""

    def of(
        self, image, notes: list[str], premultiply: bool = True, alpha: bool = False
    ) -> tuple[np.ndarray, bool]:
        return np.zeros((1, 1, 3), np.float32), False


def image_pixels(
    image, notes: list[str], premultiply: bool = True, alpha: bool = False
) -> tuple[np.ndarray, bool]:
    """An image's pixels (h, w, 3), bottom row first (uint8 for 8-bit images, float32 for
    float ones), and whether they are sRGB-encoded. With ``alpha``, its alpha channel (1
    without one) in all three channels, linear, as Cycles' Alpha output gives it.

    With ``premultiply`` (a texture whose Alpha output is unused), colours of an 8-bit image
    with alpha are multiplied by it (the encoded values), as Cycles' Color output is; float
    images come premultiplied from Blender.

    Float images are scene-linear. Byte images hold their colour space's encoding: the
    linear spaces are used as they are, sRGB (and, noted, other spaces) stays encoded and
    is decoded after interpolation, as Cycles does with 8-bit sRGB images. An image
    without data shows Cycles' magenta.
    """
    owner = f"image '{image.name}'"
    width, height = image.size
    if not image.has_data and width * height > 0:
        _ = len(image.pixels)  # loads the file
    width, height = image.size
    channels = image.channels
    if width * height == 0 or channels == 0:
        notes.append(f"{owner}: no pixels (missing file?), shown magenta as Cycles does")
        return np.array([[(1.0, 1.0, 1.0) if alpha else MISSING_IMAGE]], np.float32), False
    flat = np.empty(width * height * channels, np.float32)
    image.pixels.foreach_get(flat)
    values = flat.reshape(height, width, channels)
    if alpha:
        opacity = values[..., 3:4] if channels == 4 else np.ones((height, width, 1), np.float32)
        return _stored(np.repeat(opacity, 3, axis=2), image, notes, owner), False
    rgb = values[..., :3] if channels >= 3 else np.repeat(values[..., :1], 3, axis=2)
    # Blender's float buffers are premultiplied already; 8-bit pixels read straight, also
    # for Premultiplied images (Blender divides them by alpha), which Cycles uses as stored.
    straight = channels == 4 and not image.is_float and image.alpha_mode in {"STRAIGHT", "PREMUL"}
    if premultiply and straight:
        rgb = rgb * values[..., 3:4]
    space = image.colorspace_settings.name
    linear = space in REC709_LINEAR_SPACES or space.startswith(OTHER_LINEAR_SPACES)
    encoded = not image.is_float and not linear
    if encoded and space != "sRGB":
        notes.append(f"{owner}: colour space {space} decoded as sRGB")
    if not image.is_float and linear and space not in REC709_LINEAR_SPACES:
        notes.append(f"{owner}: colour space {space} read as linear Rec.709")
    if image.source not in {"FILE", "GENERATED"}:
        notes.append(f"{owner}: {image.source} image, only its current frame or first tile")
    return _stored(rgb, image, notes, owner), encoded


def _stored(values: np.ndarray, image, notes: list[str], owner: str) -> np.ndarray:
    """Texel values as kept for lookups: uint8 for 8-bit images (a quarter of the memory),
    float32 with non-finite values made 0 (noted) for float ones."""
    if not image.is_float:
        return np.round(np.clip(values, 0.0, 1.0) * 255.0).astype(np.uint8)
    finite = np.isfinite(values)
    if not finite.all():
        notes.append(f"{owner}: {int((~finite).sum())} non-finite values shown as 0")
        values = np.where(finite, values, 0.0)
    return np.ascontiguousarray(values, np.float32)


def color_texture(node, name: str, ctx: TextureContext, groups: Groups = ()) -> TextureRef | None:
    """The texture feeding colour input ``name`` of ``node`` (inside ``groups``), keyed by
    its node and the groups around it, or None when that input is not driven by a
    texture's colour (directly or through colour nodes)."""
    return _texture_at(node.inputs[name], ctx, groups)


def mask_texture(node, name: str, ctx: TextureContext, groups: Groups = ()) -> TextureRef | None:
    """The texture feeding scalar input ``name`` of ``node`` (an opacity, a mix factor),
    whose luminance at a hit is that input's value: an Image Texture's Alpha (its alpha
    channel), a Checker's Fac (1 in Color1's cells), or a colour (converted to a scalar as
    Blender does, by luminance). None when no texture drives the input."""
    return _value_texture_at(node.inputs[name], ctx, groups)


class TextureContext(NamedTuple):
    """What reading a material's (or world's) textures needs: where notes go and whom they
    name, the image cache, and ``reached``, the node outputs the material uses
    (shader_values.reached_outputs): an image's colour is premultiplied unless its Alpha
    output is one of them (without it: unless the output is linked)."""

    notes: list[str]
    owner: str
    images: ImageCache
    reached: frozenset | None = None
    # key -> (depth, TextureRef) read before (a node feeding several inputs)
    made: dict | None = None

    def premultiplies(self, node, groups: Groups) -> bool:
        """Whether an image node's colour is premultiplied: its Alpha output unused."""
        if self.reached is None:
            return not node.outputs["Alpha"].is_linked
        return (group_key(node, groups), "Alpha") not in self.reached


def _texture_at(socket, ctx: TextureContext, groups: Groups, depth: int = 0) -> TextureRef | None:
    """The texture whose colour feeds ``socket``: a texture node, or a colour node applied
    to textures. A node reached again (feeding several inputs) gives the same texture."""
    up = upstream(socket, groups)
    source = up.node
    if source is None or not _read_output(source, up.output):
        return None
    key = _output_key(source, up)
    if ctx.made is not None and key in ctx.made and ctx.made[key][0] <= depth:
        return ctx.made[key][1]  # read before with at least as much depth left
    ref = _new_texture_at(up, key, ctx, depth)
    if ctx.made is not None:
        ctx.made[key] = (depth, ref)
    return ref


OUTPUT_KEYED = {*COLOR_NODES, *COORDINATE_NODES, "ShaderNodeAttribute"}  # keyed per output


def _read_output(node, output) -> bool:
    """Whether ``output`` of ``node`` is one a texture is read from."""
    if node.bl_idname == "ShaderNodeAttribute":
        return output.name in ATTRIBUTE_OUTPUTS
    if node.bl_idname in COORDINATE_NODES:
        return output.name in COORDINATE_NODES[node.bl_idname]
    if node.bl_idname in COLOR_NODES:
        return reads_output(node, output)
    return output.name in OUTPUTS or _grey_output(node, output)


def _output_key(node, up) -> tuple:
    """The key of the texture ``node``'s output (upstream ``up``) gives."""
    key = group_key(node, up.groups)
    if node.bl_idname in OUTPUT_KEYED:
        return (*key, up.output.identifier)  # its outputs differ (channels, coordinates)
    if _grey_output(node, up.output) and node.bl_idname not in ONE_GREY:
        return (*key, FACTOR_KEY)
    return key


def _new_texture_at(up, key: tuple, ctx: TextureContext, depth: int) -> TextureRef | None:
    """The texture the output ``up`` gives (see :func:`_texture_at`), keyed ``key``, read
    afresh."""
    source = up.node
    if source.mute:  # a muted colour node passes its input on; a muted texture gives nothing
        through = [link for link in source.internal_links if link.to_socket == up.output]
        if not through or source.bl_idname in TEXTURE_NODES or depth >= MAX_COLOR_NODES:
            return None
        return _texture_at(through[0].from_socket, ctx, up.groups, depth + 1)
    if source.bl_idname in COORDINATE_NODES:
        kind = _coordinate_kind(source, up.output, ctx.notes, ctx.owner)
        return TextureRef(key, CoordinateTexture(kind, name=source.name))
    if source.bl_idname == "ShaderNodeTexChecker":
        return TextureRef(key, _checker(source, ctx, up.groups))
    if source.bl_idname == "ShaderNodeVertexColor":
        return TextureRef(key, AttributeTexture(source.layer_name, name=source.name))
    if source.bl_idname == "ShaderNodeAttribute":
        return _attribute_node(source, up.output, ctx, key)
    if source.bl_idname in PROCEDURAL_NODES:
        grey = _grey_output(source, up.output) and source.bl_idname not in ONE_GREY
        read = PROCEDURAL_NODES[source.bl_idname][1]
        return TextureRef(key, read(source, ctx, up.groups, grey))
    if source.bl_idname == "ShaderNodeTexSky":
        return TextureRef(key, sky_texture(source, ctx, up.groups))
    if source.bl_idname == "ShaderNodeTexImage":
        premultiply = ctx.premultiplies(source, up.groups)
        image = _image(source, ctx, up.groups, premultiply)
        return TextureRef(key, image)
    if source.bl_idname in COLOR_NODES and depth < MAX_COLOR_NODES:
        op = _color_node(source, up.output, ctx, up.groups, depth + 1)
        return None if op is None else TextureRef(key, op)
    return None


def _attribute_node(node, output, ctx: TextureContext, key: tuple) -> TextureRef | None:
    """An Attribute node of a mesh attribute (Geometry type): its Color and Vector (a colour,
    vector, float as a grey, 2D vector as (x, y, 0)), or its Factor, their mean; other types
    and an empty name are noted and read as the socket value."""
    if node.attribute_type != "GEOMETRY" or not node.attribute_name:
        ctx.notes.append(
            f"{ctx.owner}: {node.name}'s {node.attribute_type.lower()} attribute "
            f"'{node.attribute_name}' is not read"
        )
        return None
    attribute = AttributeTexture(node.attribute_name, name=f"attribute {node.attribute_name}")
    if output.name != "Factor":
        return TextureRef(key, attribute)
    mean = ColorOp(
        ColorNode.VECTOR_MATH,
        (attribute, (1.0 / 3.0,) * 3, (0.0,) * 3, 1.0),
        blend="DOT_PRODUCT",
        name=f"{node.name}'s factor",
    )  # Cycles' Fac: the mean of the attribute's three components
    return TextureRef(key, mean)


def _value_texture_at(socket, ctx: TextureContext, groups: Groups, depth: int = 0):
    """The texture whose luminance feeds scalar ``socket`` (see :func:`mask_texture`)."""
    up = upstream(socket, groups)
    source = up.node
    if source is None or (source.mute and source.bl_idname in TEXTURE_NODES):
        return None
    procedural = source.bl_idname in PROCEDURAL_NODES  # either output, through _texture_at
    if source.bl_idname not in TEXTURE_NODES or up.output.name in OUTPUTS or procedural:
        return _texture_at(socket, ctx, groups, depth)
    if source.bl_idname == "ShaderNodeVertexColor":  # its Alpha: not read
        ctx.notes.append(f"{ctx.owner}: {source.name}'s Alpha is not read")
        return None
    key = (*group_key(source, up.groups), ALPHA_KEY)
    if source.bl_idname == "ShaderNodeTexChecker":  # its Fac
        checker = _checker(source, ctx, up.groups)
        return TextureRef(key, replace(checker, color1=(1.0, 1.0, 1.0), color2=(0.0, 0.0, 0.0)))
    image = _image(source, ctx, up.groups, False, alpha=True)
    return TextureRef(key, image)


def _color_node(node, output, ctx: TextureContext, groups: Groups, depth: int) -> ColorOp | None:
    """The colour node ``node`` (its ``output`` read) over the textures on its inputs (the
    others take their socket values); None when no texture feeds it, or when it is set up
    in a way not evaluated (noted): its output then takes its socket value."""
    spec = COLOR_NODES[node.bl_idname](node, output, ctx.notes, ctx.owner)
    if spec is None:
        return None
    inputs = []
    for index, (socket, is_colour) in enumerate(
        zip(spec.sockets, COLOR_INPUTS[spec.kind], strict=True)
    ):
        if isinstance(socket, Texture):  # what the hit gives (the view)
            inputs.append(socket)
            continue
        read = _texture_at if is_colour else _value_texture_at
        ref = read(socket, ctx, groups, depth)
        if ref is None and spec.defaults and index in spec.defaults:
            source = upstream(socket, groups).node
            if source is not None:  # a Bump, a Normal Map: not followed
                ctx.notes.append(
                    f"{ctx.owner}: the {socket.name} of {node.name} from {source.name} "
                    "read as the shading normal before bumps"
                )
            inputs.append(spec.defaults[index])
            continue
        inputs.append(
            socket_value(socket, ctx.notes, ctx.owner, groups) if ref is None else ref.texture
        )
    textured = [x for x in inputs if isinstance(x, Texture)]
    if not textured:
        return None
    names = dict.fromkeys(leaf.name for x in textured for leaf in image_leaves(x))
    name = f"{node.name} of {' and '.join(names)}"  # named by its textures, not its nodes
    return ColorOp(spec.kind, tuple(inputs), spec.params, spec.blend, spec.table, name)


def environment_texture(
    node, name: str, ctx: TextureContext, groups: Groups = ()
) -> ImageTexture | None:
    """The Environment Texture feeding colour input ``name`` of a world's ``node``, or None.

    Its Vector input, unlinked or Generated coordinates through Mapping nodes, is the
    view direction; a Mirror Ball projection is noted and read as equirectangular."""
    notes, owner = ctx.notes, ctx.owner
    up = upstream(node.inputs[name], groups)
    source = up.node
    if source is None or source.bl_idname != "ShaderNodeTexEnvironment":
        return None
    if up.output.name != "Color":
        return None
    kind, mapping, vector = _coordinates(source, TextureCoordinates.GENERATED, ctx, up.groups)
    if kind != TextureCoordinates.GENERATED or vector is not None:
        notes.append(f"{owner}: {source.name}'s {kind.name} coordinates read as the direction")
    if source.projection != "EQUIRECTANGULAR":
        notes.append(
            f"{owner}: {source.name}'s {source.projection} projection read as equirectangular"
        )
    pixels, encoded, name = _pixels(source, notes, owner, ctx.images, premultiply=True)
    return ImageTexture(
        pixels,
        INTERPOLATION.get(source.interpolation, Interpolation.LINEAR),
        Extension.REPEAT,
        TextureCoordinates.GENERATED,
        mapping,
        name,
        srgb_encoded=encoded,
        projection="EQUIRECTANGULAR",
    )


def normal_map(node, ctx: TextureContext, groups: Groups = ()) -> NormalMapRef | None:
    """The tangent-space normal map feeding ``node``'s Normal input (a Normal Map node whose
    Color comes from an Image Texture; ``node`` inside ``groups``), or None; other normal
    inputs are noted."""
    if node.inputs.get("Normal") is None:
        return None
    notes, owner = ctx.notes, ctx.owner
    up = upstream(node.inputs["Normal"], groups)
    if _is_bump(up.node):  # the normal the bump starts from
        up = upstream(up.node.inputs["Normal"], up.groups)
    source = up.node
    if source is None:
        return None
    if source.bl_idname != "ShaderNodeNormalMap":
        notes.append(f"{owner}: {source.bl_idname} on the Normal of {node.name} is ignored")
        return None
    if source.space != "TANGENT":
        notes.append(f"{owner}: {source.name}'s {source.space} space is ignored (tangent only)")
        return None
    if source.uv_map:
        notes.append(f"{owner}: {source.name}'s UV map '{source.uv_map}' read as the render map")
    texture = color_texture(source, "Color", ctx, up.groups)
    if texture is None:
        return None
    strength = input_value(source, "Strength", notes, owner, up.groups)
    return NormalMapRef(texture, float(strength))


def bump_map(node, ctx: TextureContext, groups: Groups = ()) -> BumpRef | None:
    """The Bump node on ``node``'s Normal input (inside ``groups``) with a texture on its
    Height, or None (a height without a texture is flat)."""
    if node.inputs.get("Normal") is None:
        return None
    up = upstream(node.inputs["Normal"], groups)
    if not _is_bump(up.node):
        return None
    bump, notes, owner = up.node, ctx.notes, ctx.owner
    height = _value_texture_at(bump.inputs["Height"], ctx, up.groups)
    if height is None:
        if bump.inputs["Height"].is_linked:
            notes.append(f"{owner}: the Height of {bump.name} is not a texture read here; ignored")
        return None
    strength = float(socket_value(bump.inputs["Strength"], notes, owner, up.groups))
    distance = float(socket_value(bump.inputs["Distance"], notes, owner, up.groups))
    return BumpRef(height, strength, -distance if bump.invert else distance)


def _is_bump(node) -> bool:
    return node is not None and node.bl_idname == "ShaderNodeBump" and not node.mute


def _checker(node, ctx: TextureContext, groups: Groups) -> CheckerTexture:
    kind, mapping, vector = _coordinates(node, TextureCoordinates.GENERATED, ctx, groups)
    notes, owner = ctx.notes, ctx.owner
    return CheckerTexture(
        input_value(node, "Color1", notes, owner, groups),
        input_value(node, "Color2", notes, owner, groups),
        input_value(node, "Scale", notes, owner, groups),
        kind,
        mapping,
        node.name,
        vector,
    )


def _grey_output(node, output) -> bool:
    """Whether ``output`` is a procedural texture's value (a Noise's Factor, a Voronoi's
    Distance: a grey colour where a colour is read)."""
    return PROCEDURAL_NODES.get(node.bl_idname, ("",))[0] == output.identifier


def _procedural(texture_type, node, ctx: TextureContext, groups: Groups, inputs: dict, **fields):
    """A procedural texture of ``texture_type`` made of ``fields`` and of the values of
    ``node``'s inputs (``inputs``: field -> input name; floats, colours as RGB tuples). It
    is read at the coordinates, through the mappings, that feed ``node``'s Vector input
    (generated coordinates when unlinked)."""
    kind, mapping, vector = _coordinates(node, TextureCoordinates.GENERATED, ctx, groups)
    for field, name in inputs.items():
        value = input_value(node, name, ctx.notes, ctx.owner, groups)
        fields[field] = tuple(value) if isinstance(value, tuple) else float(value)
    return texture_type(**fields, coordinates=kind, mapping=mapping, vector=vector, name=node.name)


def _gradient(node, ctx: TextureContext, groups: Groups, _grey: bool) -> GradientTexture:
    """A Gradient Texture node's grey (its Color and Factor alike)."""
    return _procedural(GradientTexture, node, ctx, groups, {}, kind=node.gradient_type)


def _magic(node, ctx: TextureContext, groups: Groups, factor: bool) -> MagicTexture:
    return _procedural(
        MagicTexture,
        node,
        ctx,
        groups,
        {"scale": "Scale", "distortion": "Distortion"},
        depth=int(node.turbulence_depth),
        factor=factor,
    )


def _brick(node, ctx: TextureContext, groups: Groups, factor: bool) -> BrickTexture:
    """A Brick Texture node's Color, or with ``factor`` its mortar Factor; textures on its
    colour inputs take their socket values (noted)."""
    return _procedural(
        BrickTexture,
        node,
        ctx,
        groups,
        {
            "color1": "Color1",
            "color2": "Color2",
            "mortar": "Mortar",
            "scale": "Scale",
            "mortar_size": "Mortar Size",
            "mortar_smooth": "Mortar Smooth",
            "bias": "Bias",
            "brick_width": "Brick Width",
            "row_height": "Row Height",
        },
        offset=float(node.offset),
        offset_frequency=int(node.offset_frequency),
        squash=float(node.squash),
        squash_frequency=int(node.squash_frequency),
        factor=factor,
    )


def _wave(node, ctx: TextureContext, groups: Groups, _grey: bool) -> WaveTexture:
    """A Wave Texture node's grey (its Color and Factor alike)."""
    bands = node.wave_type == "BANDS"
    return _procedural(
        WaveTexture,
        node,
        ctx,
        groups,
        {
            "scale": "Scale",
            "phase": "Phase Offset",
            "distortion": "Distortion",
            "detail": "Detail",
            "detail_scale": "Detail Scale",
            "detail_roughness": "Detail Roughness",
        },
        kind=node.wave_type,
        direction=node.bands_direction if bands else node.rings_direction,
        profile=node.wave_profile,
    )


def _voronoi(node, ctx: TextureContext, groups: Groups, distance: bool) -> VoronoiTexture:
    """A Voronoi Texture node's Color, or with ``distance`` its Distance; other dimensions,
    features, metrics, a Detail above 0 or Normalize are read as 3D F1 Euclidean (noted)."""
    notes, owner = ctx.notes, ctx.owner
    detail = float(input_value(node, "Detail", notes, owner, groups))
    kind = (node.voronoi_dimensions, node.feature, node.distance)
    if kind != ("3D", "F1", "EUCLIDEAN") or detail > 0.0 or node.normalize:
        notes.append(
            f"{owner}: {node.name}'s {' '.join(kind)} Voronoi (Detail {detail:g}"
            f"{', normalized' if node.normalize else ''}) read as 3D F1 Euclidean of Detail 0"
        )
    return _procedural(
        VoronoiTexture,
        node,
        ctx,
        groups,
        {"scale": "Scale", "randomness": "Randomness"},
        distance=distance,
    )


def _noise(node, ctx: TextureContext, groups: Groups, factor: bool) -> NoiseTexture:
    """A Noise Texture node's Color, or with ``factor`` its Factor; other dimensions and
    types than 3D fBm are read as 3D fBm (noted)."""
    if node.noise_dimensions != "3D" or node.noise_type != "FBM":
        ctx.notes.append(
            f"{ctx.owner}: {node.name}'s {node.noise_dimensions} {node.noise_type} noise read as 3D fBm"
        )
    return _procedural(
        NoiseTexture,
        node,
        ctx,
        groups,
        {
            "scale": "Scale",
            "detail": "Detail",
            "roughness": "Roughness",
            "lacunarity": "Lacunarity",
            "distortion": "Distortion",
        },
        normalize=bool(node.normalize),
        factor=factor,
    )


# each procedural texture node: the output read as a grey colour (and as a value for
# masks), and its reader (node, context, groups, that output asked for) -> texture
PROCEDURAL_NODES = {
    "ShaderNodeTexNoise": ("Fac", _noise),
    "ShaderNodeTexVoronoi": ("Distance", _voronoi),
    "ShaderNodeTexGradient": ("Fac", _gradient),
    "ShaderNodeTexWave": ("Fac", _wave),
    "ShaderNodeTexBrick": ("Fac", _brick),
    "ShaderNodeTexMagic": ("Fac", _magic),
}
TEXTURE_NODES = {
    "ShaderNodeTexImage",
    "ShaderNodeTexSky",
    "ShaderNodeTexChecker",
    "ShaderNodeVertexColor",
    *PROCEDURAL_NODES,
}


# The Sky Texture's physical models, which engine.tracer.sky computes (with a sun disc)
PHYSICAL_SKIES = ("SINGLE_SCATTERING", "MULTIPLE_SCATTERING")


def _sky_placement(node) -> tuple[bool, float, float]:
    """Whether a Sky Texture node is read as Single Scattering, and its Sun Elevation and
    Sun Rotation (radians); Preetham and Hosek-Wilkie place the sun along their Sun
    Direction."""
    if node.sky_type in PHYSICAL_SKIES:
        return node.sky_type == "SINGLE_SCATTERING", node.sun_elevation, node.sun_rotation
    x, y, z = (float(c) for c in node.sun_direction)
    size = math.sqrt(x * x + y * y + z * z)
    elevation = math.asin(max(-1.0, min(1.0, z / size))) if size > 0.0 else 0.5 * math.pi
    return False, elevation, 0.5 * math.pi - math.atan2(y, x)


def sky_texture(node, ctx: TextureContext, groups: Groups) -> SkyTexture:
    """A Sky Texture node's colour (see engine.tracer.sky); its sun's disc is not in it."""
    physical = node.sky_type in PHYSICAL_SKIES
    if node.sky_type == "HOSEK_WILKIE":
        ctx.notes.append(
            f"{ctx.owner}: {node.name}'s Hosek-Wilkie sky read as Multiple Scattering "
            "with the sun along its Sun Direction"
        )
    single, elevation, rotation = _sky_placement(node)
    if node.sky_type == "PREETHAM":
        table = preetham_table(*sky.placed_sun(elevation, rotation), float(node.turbidity))
    else:
        table = sky.sky_table(
            single,
            float(elevation),
            float(rotation),
            float(node.altitude),
            float(node.air_density),
            float(node.aerosol_density),
            float(node.ozone_density),
        )
    disc = None
    if physical and node.sun_disc:  # Preetham and Hosek-Wilkie draw no disc
        disc = sky.SunDisc(
            max(float(node.sun_size), sky.MIN_SUN_DIAMETER), float(node.sun_intensity)
        )
    vector = node.inputs.get("Vector")
    if vector is None or not vector.enabled:  # a physical sky with Sun Disc on: the view
        return SkyTexture(table, name=node.name, sun=disc)
    kind, mapping, vector = _coordinates(node, TextureCoordinates.GENERATED, ctx, groups)
    return SkyTexture(table, kind, mapping, node.name, vector, disc)


def _image(
    node, ctx: TextureContext, groups: Groups, premultiply: bool, alpha: bool = False
) -> ImageTexture:
    """The texture of ``node``'s Color output (``premultiply``: by its alpha), or with
    ``alpha`` of its Alpha output."""
    kind, mapping, vector = _coordinates(node, TextureCoordinates.UV, ctx, groups)
    notes, owner = ctx.notes, ctx.owner
    pixels, encoded, name = _pixels(node, notes, owner, ctx.images, premultiply, alpha)
    interpolation = INTERPOLATION.get(node.interpolation)
    if interpolation is None:
        notes.append(f"{owner}: {node.name}'s {node.interpolation} interpolation read as Linear")
        interpolation = Interpolation.LINEAR
    projection = node.projection
    if projection not in ("FLAT", "SPHERE", "TUBE", "BOX"):
        notes.append(f"{owner}: {node.name}'s {projection} projection read as Flat")
        projection = "FLAT"
    box_normal = None
    if projection == "BOX":
        box_normal = CoordinateTexture(TextureCoordinates.OBJECT_NORMAL, name=f"{node.name} normal")
    return ImageTexture(
        pixels,
        interpolation,
        EXTENSION.get(node.extension, Extension.REPEAT),
        kind,
        mapping,
        name,
        srgb_encoded=encoded,
        vector=vector,
        projection=projection,
        box_blend=float(node.projection_blend),
        box_normal=box_normal,
    )


def _pixels(
    node, notes: list[str], owner: str, images: ImageCache, premultiply: bool, alpha: bool = False
) -> tuple[np.ndarray, bool, str]:
    """An image node's pixels (or its alpha, see :func:`image_pixels`), whether they are
    sRGB-encoded, and the texture's name (the image's); without an image, as Cycles 5.3:
    one magenta texel, opaque for the alpha (noted)."""
    if node.image is None:
        notes.append(f"{owner}: {node.name} has no image, shown magenta as Cycles does")
        texel = (1.0, 1.0, 1.0) if alpha else MISSING_IMAGE
        return np.array([[texel]], np.float32), False, node.name
    pixels, encoded = images.of(node.image, notes, premultiply, alpha)
    return pixels, encoded, node.image.name + (" alpha" if alpha else "")


class Coordinates(NamedTuple):
    """Where a texture node reads its point: a coordinate kind through a mapping (texture
    space <- coordinates), or, where a graph of nodes drives its Vector input, that
    graph's output through the mapping."""

    kind: TextureCoordinates
    mapping: np.ndarray
    vector: Texture | None = None


def _coordinates(
    node, default: TextureCoordinates, ctx: TextureContext, groups: Groups
) -> Coordinates:
    """Where ``node`` (inside ``groups``) reads its point: the coordinate kind feeding its
    Vector input, with the Mapping nodes on the way composed into one matrix, or the graph
    of nodes (a texture's colour, Vector Math, ...) that drives it after them."""
    notes, owner = ctx.notes, ctx.owner
    mapping = np.eye(4)
    socket = node.inputs.get("Vector")
    if socket is None or not socket.enabled:  # a 1D noise or Voronoi reads W alone
        notes.append(f"{owner}: {node.name} has no Vector input here: read at {default.name}")
        return Coordinates(default, mapping)
    mapped = False
    while True:
        up = upstream(socket, groups)
        source, from_socket = up.node, up.output
        if source is None:
            if mapped:
                notes.append(f"{owner}: an unlinked Mapping vector read as {default.name}")
            return Coordinates(default, mapping)
        if source.bl_idname == "ShaderNodeMapping" and _fixed_mapping(source, ctx, up.groups):
            mapped = True
            mapping = mapping @ _mapping_matrix(source, notes, owner, up.groups)
            socket, groups = source.inputs["Vector"], up.groups
            continue
        kind = _coordinate_kind(source, from_socket, notes, owner)
        if kind is not None:
            return Coordinates(kind, mapping)
        graph = _texture_at(socket, ctx, groups)
        if graph is not None:
            return Coordinates(default, mapping, graph.texture)
        notes.append(
            f"{owner}: {source.bl_idname} {from_socket.name} coordinates read as {default.name}"
        )
        return Coordinates(default, mapping)


def _fixed_mapping(node, ctx: TextureContext, groups: Groups) -> bool:
    """Whether a Mapping node is one affine map for every hit (composed into a texture's
    matrix): not muted, not a Normal mapping, no texture on its Location, Rotation or
    Scale. Otherwise it is evaluated per hit, as a node of the texture's vector graph."""
    if node.mute or node.vector_type == "NORMAL":
        return False
    names = ("Location", "Rotation", "Scale")
    sockets = [s for s in node.inputs if s.identifier in names and s.enabled]
    return all(_texture_at(socket, ctx, groups) is None for socket in sockets)


def _coordinate_kind(source, output, notes: list[str], owner: str) -> TextureCoordinates | None:
    """The per-hit kind ``output`` of a coordinate node (``COORDINATE_NODES``) gives;
    None for other nodes and outputs."""
    kind = COORDINATE_NODES.get(source.bl_idname, {}).get(output.name)
    if source.bl_idname == "ShaderNodeUVMap" and source.uv_map:
        notes.append(f"{owner}: UV Map '{source.uv_map}' read as the render UV map")
    if kind == TextureCoordinates.OBJECT and source.object is not None:
        notes.append(f"{owner}: Object coordinates of '{source.object.name}' read as own")
    return kind


def _mapping_matrix(node, notes: list[str], owner: str, groups: Groups) -> np.ndarray:
    """A Point, Texture or Vector Mapping node's transform as a 4x4, as Cycles applies it
    (engine.tracer.color_nodes.mapping, affine in the vector)."""
    kind = node.vector_type

    def vector(name: str, fallback: tuple) -> np.ndarray:
        has = node.inputs.get(name) is not None and node.inputs[name].enabled
        return np.array(input_value(node, name, notes, owner, groups) if has else fallback)

    location = vector("Location", (0.0, 0.0, 0.0))
    rotation = vector("Rotation", (0.0, 0.0, 0.0))
    scale = vector("Scale", (1.0, 1.0, 1.0))
    points = np.vstack([np.zeros(3), np.eye(3)])  # the origin and the three axes
    moved = color_nodes.mapping(points, location, rotation, scale, kind)
    m = np.eye(4)
    m[:3, :3] = (moved[1:] - moved[0]).T
    m[:3, 3] = moved[0]
    return m
