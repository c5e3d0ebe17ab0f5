"""Colour and value nodes between a texture and a BSDF (Mix, Invert, Gamma,
Brightness/Contrast, Hue/Saturation, Color Ramp, RGB Curves, Math, Map Range, Clamp,
Separate and Combine Color, Separate XYZ) are applied at hits as Cycles applies them."""

from __future__ import annotations

import blender_support as bs
import bpy
import numpy as np
import pytest
from test_textured_materials import _agree_away_from_edges, _both, _write_png

SIZE = 48


def _palette(tmp_path):
    """An 8 x 8 PNG of seeded random colours (every hue sector, dark to bright), Closest."""
    rng = np.random.default_rng(7)
    rgba = np.concatenate([rng.integers(0, 256, (8, 8, 3)), np.full((8, 8, 1), 255)], -1)
    _write_png(tmp_path / "palette.png", rgba)
    return bpy.data.images.load(str(tmp_path / "palette.png"))


def _set(node, **inputs):
    for key, value in inputs.items():
        node.inputs[key].default_value = value


def _ramp(node):
    ramp = node.color_ramp
    ramp.elements[0].color = (0.1, 0.0, 0.4, 1.0)
    ramp.elements[1].position = 0.7
    ramp.elements[1].color = (1.0, 0.9, 0.2, 1.0)
    middle = ramp.elements.new(0.3)
    middle.color = (0.0, 0.6, 0.3, 1.0)


def _curves(node, ends=(0.0, 1.0), extend="EXTRAPOLATED"):
    """Bends every curve of an RGB Curves node (the combined one too), its points from
    ``ends[0]`` to ``ends[1]`` in x."""
    mapping = node.mapping
    mapping.extend = extend
    bends = ((0.3, 0.6), (0.6, 0.3), (0.7, 0.2), (0.5, 0.65))  # red, green, blue, combined
    for curve, (x, y) in zip(mapping.curves, bends, strict=True):
        curve.points[0].location = (ends[0], 0.05)
        curve.points[-1].location = (ends[1], 0.95)
        curve.points.new(x, y)
    mapping.update()


def _float_curve(node, ends=(0.0, 1.0), extend="EXTRAPOLATED"):
    """Bends a Float Curve node's curve through (0.35, 0.7), its points from ``ends[0]``
    to ``ends[1]`` in x."""
    mapping = node.mapping
    mapping.extend = extend
    curve = mapping.curves[0]
    curve.points[0].location = (ends[0], 0.1)
    curve.points[-1].location = (ends[1], 0.9)
    curve.points.new(0.35, 0.7)
    mapping.update()


# case -> (node type, the input the texture feeds, the output read, node attributes, inputs)
NODES = {
    "rgb to bw": ("ShaderNodeRGBToBW", "Color", "Val", {}, {}),
    "float curve": ("ShaderNodeFloatCurve", "Value", "Value", {}, {"Factor": 0.8}),
    "float curve extrapolated past a narrow range": (
        "ShaderNodeFloatCurve",
        "Value",
        "Value",
        {"ends": (0.2, 0.6)},
        {},
    ),
    "float curve held past a narrow range": (
        "ShaderNodeFloatCurve",
        "Value",
        "Value",
        {"ends": (0.2, 0.6), "extend": "HORIZONTAL"},
        {},
    ),
    "multiply": (
        "ShaderNodeMix",
        "A_Color",
        "Result_Color",
        {"data_type": "RGBA", "blend_type": "MULTIPLY"},
        {"B_Color": (0.2, 0.9, 0.5, 1)},
    ),
    "overlay, texture as B": (
        "ShaderNodeMix",
        "B_Color",
        "Result_Color",
        {"data_type": "RGBA", "blend_type": "OVERLAY"},
        {"A_Color": (0.3, 0.6, 0.9, 1), "Factor_Float": 0.7},
    ),
    "legacy screen": (
        "ShaderNodeMixRGB",
        "Color1",
        "Color",
        {"blend_type": "SCREEN"},
        {"Color2": (0.5, 0.1, 0.3, 1), "Fac": 0.6},
    ),
    "two colours by a textured factor": (
        "ShaderNodeMix",
        "Factor_Float",
        "Result_Color",
        {"data_type": "RGBA"},
        {"A_Color": (0.9, 0.2, 0.1, 1), "B_Color": (0.1, 0.3, 0.8, 1)},
    ),
    "multiply by a textured factor": (
        "ShaderNodeMix",
        "Factor_Float",
        "Result_Color",
        {"data_type": "RGBA", "blend_type": "MULTIPLY"},
        {"A_Color": (0.9, 0.8, 0.7, 1), "B_Color": (0.2, 0.5, 0.9, 1)},
    ),
    "invert": ("ShaderNodeInvert", "Color", "Color", {}, {"Fac": 0.7}),
    "gamma": ("ShaderNodeGamma", "Color", "Color", {}, {"Gamma": 2.2}),
    "brightness contrast": (
        "ShaderNodeBrightContrast",
        "Color",
        "Color",
        {},
        {"Bright": 0.1, "Contrast": 0.4},
    ),
    "hue saturation": (
        "ShaderNodeHueSaturation",
        "Color",
        "Color",
        {},
        {"Hue": 0.3, "Saturation": 1.5, "Value": 0.8},
    ),
    "color ramp": ("ShaderNodeValToRGB", "Fac", "Color", {}, {}),
    "math power, texture as exponent": (
        "ShaderNodeMath",
        "Value_001",
        "Value",
        {"operation": "POWER"},
        {"Value": 0.5},
    ),
    "math multiply add, clamped": (
        "ShaderNodeMath",
        "Value",
        "Value",
        {"operation": "MULTIPLY_ADD", "use_clamp": True},
        {"Value_001": 1.8, "Value_002": -0.1},
    ),
    "math greater than": (
        "ShaderNodeMath",
        "Value",
        "Value",
        {"operation": "GREATER_THAN"},
        {"Value_001": 0.4},
    ),
    "map range linear": (
        "ShaderNodeMapRange",
        "Value",
        "Result",
        {},
        {"From Min": 0.2, "From Max": 0.7, "To Min": 0.1, "To Max": 0.9},
    ),
    "rgb curves": ("ShaderNodeRGBCurve", "Color", "Color", {}, {"Fac": 0.9}),
    "rgb curves past their ends, extrapolated": (
        "ShaderNodeRGBCurve",
        "Color",
        "Color",
        {"ends": (0.2, 0.8)},
        {},
    ),
    "rgb curves past their ends, held": (
        "ShaderNodeRGBCurve",
        "Color",
        "Color",
        {"ends": (0.2, 0.8), "extend": "HORIZONTAL"},
        {},
    ),
    "clamp": ("ShaderNodeClamp", "Value", "Result", {}, {"Min": 0.3, "Max": 0.6}),
    "clamp, reversed range": (
        "ShaderNodeClamp",
        "Value",
        "Result",
        {"clamp_type": "RANGE"},
        {"Min": 0.6, "Max": 0.3},
    ),
    "separate rgb": ("ShaderNodeSeparateColor", "Color", "Blue", {}, {}),
    "separate hsv hue": ("ShaderNodeSeparateColor", "Color", "Red", {"mode": "HSV"}, {}),
    "separate hsl saturation": ("ShaderNodeSeparateColor", "Color", "Green", {"mode": "HSL"}, {}),
    "separate hsl lightness": ("ShaderNodeSeparateColor", "Color", "Blue", {"mode": "HSL"}, {}),
    "separate xyz": ("ShaderNodeSeparateXYZ", "Vector", "Y", {}, {}),
    "combine hsv, texture as hue": (
        "ShaderNodeCombineColor",
        "Red",
        "Color",
        {"mode": "HSV"},
        {"Green": 0.8, "Blue": 0.9},
    ),
    "combine hsl, texture as lightness": (
        "ShaderNodeCombineColor",
        "Blue",
        "Color",
        {"mode": "HSL"},
        {"Red": 0.3, "Green": 0.7},
    ),
    "combine rgb": ("ShaderNodeCombineColor", "Red", "Color", {}, {"Green": 0.2, "Blue": 0.6}),
    "mix of values": (
        "ShaderNodeMix",
        "A_Float",
        "Result_Float",
        {"data_type": "FLOAT"},
        {"B_Float": 0.9, "Factor_Float": 0.3},
    ),
    "map range smootherstep": (
        "ShaderNodeMapRange",
        "Value",
        "Result",
        {"interpolation_type": "SMOOTHERSTEP"},
        {"From Min": 0.1, "From Max": 0.6},
    ),
}


def _through(kind: str, texture_input: str, output: str, attributes: dict, inputs: dict, tmp_path):
    """A floor material: palette image -> the node -> Principled Base Color."""
    material = bpy.data.materials.new(kind)
    nodes, links = material.node_tree.nodes, material.node_tree.links
    shader = nodes["Principled BSDF"]
    _set(shader, Roughness=1.0, **{"Specular IOR Level": 0.0})
    texture = nodes.new("ShaderNodeTexImage")
    texture.image, texture.interpolation = _palette(tmp_path), "Closest"
    node = nodes.new(kind)
    curve_settings = {k: attributes[k] for k in ("ends", "extend") if k in attributes}
    for key, value in attributes.items():
        if key not in curve_settings:
            setattr(node, key, value)
    if kind == "ShaderNodeValToRGB":
        _ramp(node)
    if kind == "ShaderNodeRGBCurve":
        _curves(node, **curve_settings)
    if kind == "ShaderNodeFloatCurve":
        _float_curve(node, **curve_settings)
    sockets = {s.identifier: s for s in node.inputs}
    for key, value in inputs.items():
        sockets[key].default_value = value
    links.new(texture.outputs["Color"], sockets[texture_input])
    out = {s.identifier: s for s in node.outputs}[output]
    links.new(out, shader.inputs["Base Color"])
    return material


@pytest.mark.parametrize("case", sorted(NODES))
def test_a_colour_node_on_a_texture_matches_cycles(addon, tmp_path, case):
    scene = bs.new_scene(engine="WHITTED", size=(SIZE, SIZE))
    bs.add_camera(scene, location=(0, 0, 5), type="ORTHO", ortho_scale=4.0)
    bs.add_light(scene, "SUN", (0, 0, 5), energy=3.0, angle=0.0)
    material = _through(*NODES[case], tmp_path)
    bs.add_mesh(scene, "plane", material, size=4.0)
    scene.whitted.samples = 16
    notes: list[str] = []
    from whitted.engine.sync.materials import material_row

    assert material_row(material, notes)["texture"] is not None and notes == []
    whitted, cycles = _both(scene, tmp_path)
    assert len(np.unique(np.round(cycles[..., 0], 2))) > 1  # the texture shows
    _agree_away_from_edges(whitted, cycles)


def test_colour_nodes_fed_only_by_constants_give_what_they_compute_as_in_cycles(addon, tmp_path):
    """An RGB node through Hue/Saturation and a Mix with a Value-driven factor as the base
    colour, a Value through Math and Map Range as the roughness: Whitted folds them to the
    colour and roughness Cycles computes, without a note."""
    from whitted.engine.sync.materials import material_row

    scene = bs.new_scene(engine="WHITTED", size=(SIZE, SIZE))
    bs.add_camera(scene, location=(0, 0, 5), type="ORTHO", ortho_scale=4.0)
    bs.add_light(scene, "SUN", (0, 0, 5), energy=3.0, angle=0.0)
    material = bpy.data.materials.new("constant graph")
    nodes, links = material.node_tree.nodes, material.node_tree.links
    shader = nodes["Principled BSDF"]
    shader.inputs["Specular IOR Level"].default_value = 0.0
    rgb, value = nodes.new("ShaderNodeRGB"), nodes.new("ShaderNodeValue")
    rgb.outputs[0].default_value = (0.7, 0.2, 0.1, 1.0)
    value.outputs[0].default_value = 0.3
    hue = nodes.new("ShaderNodeHueSaturation")
    hue.inputs["Hue"].default_value = 0.7
    links.new(rgb.outputs[0], hue.inputs["Color"])
    mix = nodes.new("ShaderNodeMix")
    mix.data_type, mix.blend_type = "RGBA", "SCREEN"
    sockets = {s.identifier: s for s in mix.inputs}
    links.new(hue.outputs["Color"], sockets["A_Color"])
    sockets["B_Color"].default_value = (0.1, 0.3, 0.2, 1.0)
    links.new(value.outputs[0], sockets["Factor_Float"])
    result = {s.identifier: s for s in mix.outputs}["Result_Color"]
    links.new(result, shader.inputs["Base Color"])
    math_node, map_range = nodes.new("ShaderNodeMath"), nodes.new("ShaderNodeMapRange")
    math_node.operation = "MULTIPLY"
    math_node.inputs[1].default_value = 2.0
    links.new(value.outputs[0], math_node.inputs[0])
    links.new(math_node.outputs[0], map_range.inputs["Value"])
    map_range.inputs["To Min"].default_value = 0.8
    links.new(map_range.outputs["Result"], shader.inputs["Roughness"])
    notes: list[str] = []
    row = material_row(material, notes)
    assert notes == [] and row["texture"] is None
    bs.add_mesh(scene, "plane", material, size=4.0)
    scene.whitted.samples = 16
    whitted, cycles = _both(scene, tmp_path)
    np.testing.assert_allclose(whitted.mean(axis=(0, 1)), cycles.mean(axis=(0, 1)), rtol=0.02)


def test_rgb_to_bw_float_curve_and_vector_rotate_fold_their_constants_as_cycles(addon, tmp_path):
    """Base Color = (RGB to BW of an RGB node, a Float Curve of 0.3, the X of a turned
    vector), combined: folded to the colour Cycles computes, without a note."""
    from whitted.engine.sync.materials import material_row

    scene = bs.new_scene(engine="WHITTED", size=(SIZE, SIZE))
    bs.add_camera(scene, location=(0, 0, 5), type="ORTHO", ortho_scale=4.0)
    bs.add_light(scene, "SUN", (0, 0, 5), energy=3.0, angle=0.0)
    material = bpy.data.materials.new("constant channels")
    nodes, links = material.node_tree.nodes, material.node_tree.links
    shader = nodes["Principled BSDF"]
    shader.inputs["Specular IOR Level"].default_value = 0.0
    rgb = nodes.new("ShaderNodeRGB")
    rgb.outputs[0].default_value = (0.7, 0.2, 0.1, 1.0)
    grey = nodes.new("ShaderNodeRGBToBW")
    links.new(rgb.outputs[0], grey.inputs["Color"])
    curve = nodes.new("ShaderNodeFloatCurve")
    _float_curve(curve)
    curve.inputs["Value"].default_value = 0.3
    turn = nodes.new("ShaderNodeVectorRotate")
    turn.rotation_type = "Z_AXIS"
    sockets = {socket.identifier: socket for socket in turn.inputs}
    sockets["Vector"].default_value = (0.6, 0.2, 0.0)
    sockets["Angle"].default_value = 0.5
    x = nodes.new("ShaderNodeSeparateXYZ")
    links.new(turn.outputs["Vector"], x.inputs["Vector"])
    combine = nodes.new("ShaderNodeCombineColor")
    links.new(grey.outputs["Val"], combine.inputs["Red"])
    links.new(curve.outputs["Value"], combine.inputs["Green"])
    links.new(x.outputs["X"], combine.inputs["Blue"])
    links.new(combine.outputs["Color"], shader.inputs["Base Color"])
    notes: list[str] = []
    row = material_row(material, notes)
    assert notes == [] and row["texture"] is None
    bs.add_mesh(scene, "plane", material, size=4.0)
    scene.whitted.samples = 16
    whitted, cycles = _both(scene, tmp_path)
    np.testing.assert_allclose(whitted.mean(axis=(0, 1)), cycles.mean(axis=(0, 1)), rtol=0.01)


def test_a_colour_node_fed_by_an_unread_node_keeps_its_socket_value_with_a_note(addon):
    from whitted.engine.sync.materials import material_row

    material = bpy.data.materials.new("invert of a sky")
    nodes, links = material.node_tree.nodes, material.node_tree.links
    invert = nodes.new("ShaderNodeInvert")
    links.new(nodes.new("ShaderNodeWavelength").outputs["Color"], invert.inputs["Color"])
    links.new(invert.outputs["Color"], nodes["Principled BSDF"].inputs["Base Color"])
    notes: list[str] = []
    assert material_row(material, notes)["texture"] is None
    assert any("ShaderNodeInvert" in note for note in notes)


@pytest.mark.parametrize("shader", ["ShaderNodeEmission", "ShaderNodeBsdfPrincipled"])
def test_a_textured_emission_glows_with_its_texture_as_in_cycles(addon, tmp_path, shader):
    """A screen showing the palette: each texel glows with its own colour (the scene is lit
    by the mean), within 2 % of Cycles away from texel borders."""
    scene = bs.new_scene(engine="WHITTED", size=(SIZE, SIZE))
    bs.add_camera(scene, location=(0, 0, 5), type="ORTHO", ortho_scale=4.0)
    material = bpy.data.materials.new("screen")
    nodes, links = material.node_tree.nodes, material.node_tree.links
    nodes.remove(nodes["Principled BSDF"])
    glow = nodes.new(shader)
    texture = nodes.new("ShaderNodeTexImage")
    texture.image, texture.interpolation = _palette(tmp_path), "Closest"
    if shader == "ShaderNodeEmission":
        glow.inputs["Strength"].default_value = 2.0
        links.new(texture.outputs["Color"], glow.inputs["Color"])
    else:
        glow.inputs["Base Color"].default_value = (0.0, 0.0, 0.0, 1.0)
        glow.inputs["Specular IOR Level"].default_value = 0.0
        glow.inputs["Emission Strength"].default_value = 2.0
        links.new(texture.outputs["Color"], glow.inputs["Emission Color"])
    links.new(glow.outputs[0], nodes["Material Output"].inputs["Surface"])
    bs.add_mesh(scene, "plane", material, size=4.0)
    scene.whitted.samples = 16
    whitted, cycles = _both(scene, tmp_path)
    assert len(np.unique(np.round(cycles[..., 0], 2))) > 10
    _agree_away_from_edges(whitted, cycles)
