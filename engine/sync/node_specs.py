"""How Blender's colour and value nodes are read for the tracer: for each node type, its
kind (engine.tracer.color_nodes.ColorNode), its input sockets in the kind's order, its
settings and operation (``COLOR_NODES``). Setups not evaluated are noted and give None.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..tracer.color_nodes import (
    BLENDS,
    MAP_RANGE_MODES,
    MATH_OPERATIONS,
    VECTOR_OPERATIONS,
    ColorNode,
)
from ..tracer.textures import CoordinateTexture, TextureCoordinates

RAMP_SIZE = 257  # entries of a Color Ramp's or RGB Curves' table, at i / 256, as Cycles bakes it
# the channel each output of a Separate Color or Separate XYZ node gives
CHANNEL_OUTPUTS = {"Red": 0, "Green": 1, "Blue": 2, "X": 0, "Y": 1, "Z": 2}
SEPARATE_NODES = {"ShaderNodeSeparateColor", "ShaderNodeSeparateXYZ"}
OUTPUTS = {"Color", "Result", "Value", "Vector"}  # the outputs of colour nodes read
# nodes whose other outputs are read, and those outputs
OTHER_OUTPUTS = {
    "ShaderNodeSeparateColor": set(CHANNEL_OUTPUTS),
    "ShaderNodeSeparateXYZ": set(CHANNEL_OUTPUTS),
    "ShaderNodeLayerWeight": {"Fresnel", "Facing"},
    "ShaderNodeFresnel": {"Factor"},
    "ShaderNodeRGBToBW": {"Val"},
}
# what the hit shows a Layer Weight or Fresnel node besides its own inputs
INCOMING = CoordinateTexture(TextureCoordinates.INCOMING, name="incoming")
BACKFACING = CoordinateTexture(TextureCoordinates.BACKFACING, name="backfacing")
SHADING_NORMAL = CoordinateTexture(TextureCoordinates.NORMAL, name="normal")


def reads_output(node, output) -> bool:
    """Whether ``output`` of the colour node ``node`` is one the tracer evaluates."""
    return output.name in OTHER_OUTPUTS.get(node.bl_idname, OUTPUTS)


class NodeSpec(NamedTuple):
    """How a colour node is read: its kind, its inputs in the kind's order (input sockets,
    or textures the hit gives, such as the view), its settings and operation. ``defaults``
    stand for inputs left unlinked (input index -> texture: a Normal input reads the
    shading normal)."""

    kind: ColorNode
    sockets: tuple
    params: tuple[float, ...] = ()
    blend: str = "MIX"
    table: np.ndarray | None = None
    defaults: dict | None = None


def _by_identifier(node) -> dict:
    return {s.identifier: s for s in node.inputs}


def _mix_spec(node, _output, notes: list[str], owner: str) -> NodeSpec | None:
    """A Mix node of colours, values or vectors (by one factor; a factor per component is
    noted), or a legacy MixRGB node."""
    if node.bl_idname == "ShaderNodeMixRGB":
        sockets = (node.inputs["Fac"], node.inputs["Color1"], node.inputs["Color2"])
        clamp, clamp_factor = node.use_clamp, True
    elif node.data_type == "FLOAT":
        s = _by_identifier(node)
        sockets = (s["Factor_Float"], s["A_Float"], s["B_Float"])
        return NodeSpec(ColorNode.MIX_VALUE, sockets, (float(node.clamp_factor),))
    elif node.data_type == "VECTOR" and node.factor_mode == "UNIFORM":
        s = _by_identifier(node)
        sockets = (s["Factor_Float"], s["A_Vector"], s["B_Vector"])
        return NodeSpec(ColorNode.MIX_VECTOR, sockets, (float(node.clamp_factor),))
    elif node.data_type == "RGBA":
        s = _by_identifier(node)
        sockets = (s["Factor_Float"], s["A_Color"], s["B_Color"])
        clamp, clamp_factor = node.clamp_result, node.clamp_factor
    else:
        mode = f" {node.factor_mode.lower()}" if node.data_type == "VECTOR" else ""
        notes.append(f"{owner}: {node.name}'s{mode} {node.data_type} mix is not evaluated")
        return None
    blend = node.blend_type
    if blend not in BLENDS:
        notes.append(f"{owner}: {node.name}'s {blend} blend read as Mix")
        blend = "MIX"
    return NodeSpec(ColorNode.MIX, sockets, (float(clamp_factor), float(clamp)), blend)


def _math_spec(node, _output, notes: list[str], owner: str) -> NodeSpec | None:
    if node.operation not in MATH_OPERATIONS:
        notes.append(f"{owner}: {node.name}'s {node.operation} is not evaluated")
        return None
    sockets = tuple(node.inputs[i] for i in range(3))
    return NodeSpec(ColorNode.MATH, sockets, (float(node.use_clamp),), node.operation)


def _map_range_spec(node, _output, notes: list[str], owner: str) -> NodeSpec | None:
    if node.data_type != "FLOAT" or node.interpolation_type not in MAP_RANGE_MODES:
        notes.append(f"{owner}: {node.name}'s {node.data_type} mapping is not evaluated")
        return None
    s = _by_identifier(node)  # Steps is hidden unless Stepped
    names = ("Value", "From Min", "From Max", "To Min", "To Max", "Steps")
    sockets = tuple(s[name] for name in names)
    return NodeSpec(ColorNode.MAP_RANGE, sockets, (float(node.clamp),), node.interpolation_type)


def _ramp_spec(node, _output, _notes: list[str], _owner: str) -> NodeSpec:
    ramp = node.color_ramp
    table = np.array([ramp.evaluate(i / (RAMP_SIZE - 1))[:3] for i in range(RAMP_SIZE)])
    interpolate = float(ramp.interpolation != "CONSTANT")
    return NodeSpec(ColorNode.RAMP, (node.inputs["Fac"],), (interpolate,), table=table)


def _curves_spec(node, _output, _notes: list[str], _owner: str) -> NodeSpec:
    """RGB Curves baked as Cycles bakes them (``curvemapping_color_to_array``): 257 entries
    over the x range of all four curves, each channel's curve of the combined curve."""
    mapping = node.mapping
    mapping.update()
    low = min(curve.points[0].location[0] for curve in mapping.curves)
    high = max(curve.points[-1].location[0] for curve in mapping.curves)
    combined = mapping.curves[3]
    table = np.empty((RAMP_SIZE, 3))
    for i in range(RAMP_SIZE):
        x = mapping.evaluate(combined, low + i / (RAMP_SIZE - 1) * (high - low))
        table[i] = [mapping.evaluate(mapping.curves[c], x) for c in range(3)]
    extrapolate = float(mapping.extend == "EXTRAPOLATED")
    sockets = (node.inputs["Fac"], node.inputs["Color"])
    return NodeSpec(ColorNode.CURVES, sockets, (low, high, extrapolate), table=table)


def _vector_curves_spec(node, _output, _notes: list[str], _owner: str) -> NodeSpec:
    """Vector Curves baked as Cycles bakes them: 257 entries over the x range of its three
    curves, each component's own curve (no combined one)."""
    mapping = node.mapping
    mapping.update()
    low = min(curve.points[0].location[0] for curve in mapping.curves)
    high = max(curve.points[-1].location[0] for curve in mapping.curves)
    xs = low + np.arange(RAMP_SIZE) / (RAMP_SIZE - 1) * (high - low)
    table = np.array([[mapping.evaluate(curve, x) for curve in mapping.curves] for x in xs])
    extrapolate = float(mapping.extend == "EXTRAPOLATED")
    s = _by_identifier(node)
    sockets = (s["Fac"], s["Vector"])
    return NodeSpec(ColorNode.VECTOR_CURVES, sockets, (low, high, extrapolate), table=table)


def _clamp_spec(node, _output, _notes: list[str], _owner: str) -> NodeSpec:
    sockets = (node.inputs["Value"], node.inputs["Min"], node.inputs["Max"])
    return NodeSpec(ColorNode.CLAMP, sockets, blend=node.clamp_type)


def _separate_spec(node, output, _notes: list[str], _owner: str) -> NodeSpec:
    """A Separate Color (its mode) or Separate XYZ (a colour read as a vector is the same
    three numbers) node, one channel per output."""
    mode = node.mode if node.bl_idname == "ShaderNodeSeparateColor" else "RGB"
    channel = float(CHANNEL_OUTPUTS[output.name])
    return NodeSpec(ColorNode.SEPARATE, (node.inputs[0],), (channel,), mode)


def _combine_spec(node, _output, _notes: list[str], _owner: str) -> NodeSpec:
    return NodeSpec(ColorNode.COMBINE, tuple(node.inputs[i] for i in range(3)), blend=node.mode)


def _vector_math_spec(node, _output, notes: list[str], owner: str) -> NodeSpec | None:
    if node.operation not in VECTOR_OPERATIONS:
        notes.append(f"{owner}: {node.name}'s {node.operation} is not evaluated")
        return None
    s = _by_identifier(node)
    sockets = (s["Vector"], s["Vector_001"], s["Vector_002"], s["Scale"])
    return NodeSpec(ColorNode.VECTOR_MATH, sockets, blend=node.operation)


def _mapping_spec(node, _output, _notes: list[str], _owner: str) -> NodeSpec:
    """A Mapping node, its Location, Rotation and Scale read at each hit too (by
    identifier: Vector and Normal mappings hide their Location)."""
    s = _by_identifier(node)
    sockets = tuple(s[name] for name in ("Vector", "Location", "Rotation", "Scale"))
    return NodeSpec(ColorNode.MAPPING, sockets, blend=node.vector_type)


def _layer_weight_spec(node, output, _notes: list[str], _owner: str) -> NodeSpec:
    """A Layer Weight node's Fresnel or Facing, at the hit's view and (unlinked) normal."""
    sockets = (node.inputs["Blend"], node.inputs["Normal"], INCOMING, BACKFACING)
    kind = ColorNode.LAYER_WEIGHT
    return NodeSpec(kind, sockets, blend=output.name.upper(), defaults={1: SHADING_NORMAL})


def _fresnel_spec(node, _output, _notes: list[str], _owner: str) -> NodeSpec:
    sockets = (node.inputs["IOR"], node.inputs["Normal"], INCOMING, BACKFACING)
    return NodeSpec(ColorNode.FRESNEL, sockets, defaults={1: SHADING_NORMAL})


def _combine_xyz_spec(node, _output, _notes: list[str], _owner: str) -> NodeSpec:
    return NodeSpec(ColorNode.COMBINE, tuple(node.inputs[i] for i in range(3)), blend="XYZ")


def _white_noise_spec(node, output, _notes: list[str], _owner: str) -> NodeSpec:
    """A White Noise Texture node, a function of its Vector and W (an unlinked Vector is
    (0, 0, 0) in Cycles, a constant: Blender's viewport reads the position there)."""
    s = _by_identifier(node)
    dimensions = float(node.noise_dimensions[0])
    return NodeSpec(
        ColorNode.WHITE_NOISE, (s["Vector"], s["W"]), (dimensions,), output.name.upper()
    )


def _vector_rotate_spec(node, _output, _notes: list[str], _owner: str) -> NodeSpec:
    """A Vector Rotate node (by identifier: each type hides the inputs it does not read)."""
    s = _by_identifier(node)
    sockets = tuple(s[name] for name in ("Vector", "Center", "Axis", "Angle", "Rotation"))
    return NodeSpec(ColorNode.VECTOR_ROTATE, sockets, (float(node.invert),), node.rotation_type)


def _float_curve_spec(node, _output, _notes: list[str], _owner: str) -> NodeSpec:
    """A Float Curve baked as Cycles bakes it (``curvemapping_float_to_array``): 257
    entries over its curve's x range, in each of the table's three columns."""
    mapping = node.mapping
    mapping.update()
    curve = mapping.curves[0]
    low, high = curve.points[0].location[0], curve.points[-1].location[0]
    xs = low + np.arange(RAMP_SIZE) / (RAMP_SIZE - 1) * (high - low)
    table = np.repeat(np.array([mapping.evaluate(curve, x) for x in xs])[:, None], 3, axis=1)
    extrapolate = float(mapping.extend == "EXTRAPOLATED")
    sockets = (node.inputs["Factor"], node.inputs["Value"])
    return NodeSpec(ColorNode.FLOAT_CURVE, sockets, (low, high, extrapolate), table=table)


def _one_colour_spec(kind: ColorNode, *names: str):
    """A reader for a node whose inputs are ``names`` in the kind's order."""

    def spec(node, _output, _notes: list[str], _owner: str) -> NodeSpec:
        return NodeSpec(kind, tuple(node.inputs[name] for name in names))

    return spec


# colour and value nodes evaluated at hits (engine.tracer.textures.ColorOp): node -> reader
COLOR_NODES = {
    "ShaderNodeMix": _mix_spec,
    "ShaderNodeMixRGB": _mix_spec,
    "ShaderNodeInvert": _one_colour_spec(ColorNode.INVERT, "Fac", "Color"),
    "ShaderNodeGamma": _one_colour_spec(ColorNode.GAMMA, "Color", "Gamma"),
    "ShaderNodeBrightContrast": _one_colour_spec(
        ColorNode.BRIGHT_CONTRAST, "Color", "Bright", "Contrast"
    ),
    "ShaderNodeHueSaturation": _one_colour_spec(
        ColorNode.HUE_SATURATION, "Hue", "Saturation", "Value", "Fac", "Color"
    ),
    "ShaderNodeValToRGB": _ramp_spec,
    "ShaderNodeRGBCurve": _curves_spec,
    "ShaderNodeMath": _math_spec,
    "ShaderNodeMapRange": _map_range_spec,
    "ShaderNodeClamp": _clamp_spec,
    "ShaderNodeSeparateColor": _separate_spec,
    "ShaderNodeSeparateXYZ": _separate_spec,
    "ShaderNodeCombineColor": _combine_spec,
    "ShaderNodeCombineXYZ": _combine_xyz_spec,
    "ShaderNodeVectorMath": _vector_math_spec,
    "ShaderNodeMapping": _mapping_spec,
    "ShaderNodeLayerWeight": _layer_weight_spec,
    "ShaderNodeFresnel": _fresnel_spec,
    "ShaderNodeTexWhiteNoise": _white_noise_spec,
    "ShaderNodeRGBToBW": _one_colour_spec(ColorNode.GREY, "Color"),
    "ShaderNodeVectorRotate": _vector_rotate_spec,
    "ShaderNodeFloatCurve": _float_curve_spec,
    "ShaderNodeBlackbody": _one_colour_spec(ColorNode.BLACKBODY, "Temperature"),
    "ShaderNodeVectorCurve": _vector_curves_spec,
}
