"""Graphs of textures: colour and value nodes with textures on several inputs (a mix of
two textures by a third, a product of two textures, channels shuffled through Separate and
Combine, one texture feeding several inputs) are evaluated at hits as Cycles evaluates
them."""

from __future__ import annotations

import blender_support as bs
import bpy
import numpy as np
from test_color_nodes import SIZE, _palette
from test_textured_materials import _agree_away_from_edges, _both, _write_png


def _floor_scene():
    scene = bs.new_scene(engine="WHITTED", size=(SIZE, SIZE))
    bs.add_camera(scene, location=(0, 0, 5), type="ORTHO", ortho_scale=4.0)
    bs.add_light(scene, "SUN", (0, 0, 5), energy=3.0, angle=0.0)
    scene.whitted.samples = 16
    return scene


def _material(name: str):
    """A rough, specular-free Principled material and its node tree."""
    material = bpy.data.materials.new(name)
    tree = material.node_tree
    shader = tree.nodes["Principled BSDF"]
    shader.inputs["Roughness"].default_value = 1.0
    shader.inputs["Specular IOR Level"].default_value = 0.0
    return material, tree.nodes, tree.links, shader


def _image(nodes, image):
    node = nodes.new("ShaderNodeTexImage")
    node.image, node.interpolation = image, "Closest"
    return node


def _stripes(tmp_path):
    """A 3 x 1 grey image (0.1, 0.5, 0.9 in linear): a factor in three vertical bands."""
    rgba = np.array([[[89, 89, 89, 255], [188, 188, 188, 255], [243, 243, 243, 255]]])
    _write_png(tmp_path / "stripes.png", rgba)
    return bpy.data.images.load(str(tmp_path / "stripes.png"))


def _row(material):
    from whitted.engine.sync.materials import material_row

    notes: list[str] = []
    row = material_row(material, notes)
    assert notes == []
    return row["texture"].texture


def _matches_cycles(scene, material, tmp_path):
    bs.add_mesh(scene, "plane", material, size=4.0)
    whitted, cycles = _both(scene, tmp_path)
    assert len(np.unique(np.round(cycles[..., 0], 2))) > 4  # the textures show
    _agree_away_from_edges(whitted, cycles)


def test_a_mix_of_an_image_and_a_checker_by_a_third_texture_matches_cycles(addon, tmp_path):
    scene = _floor_scene()
    material, nodes, links, shader = _material("three textures")
    mix = nodes.new("ShaderNodeMix")
    mix.data_type, mix.blend_type = "RGBA", "OVERLAY"
    sockets = {s.identifier: s for s in mix.inputs}
    checker = nodes.new("ShaderNodeTexChecker")
    checker.inputs["Scale"].default_value = 3.0
    links.new(_image(nodes, _palette(tmp_path)).outputs["Color"], sockets["A_Color"])
    links.new(checker.outputs["Color"], sockets["B_Color"])
    links.new(_image(nodes, _stripes(tmp_path)).outputs["Color"], sockets["Factor_Float"])
    result = {s.identifier: s for s in mix.outputs}["Result_Color"]
    links.new(result, shader.inputs["Base Color"])
    assert len(_row(material).inputs) == 3
    _matches_cycles(scene, material, tmp_path)


def test_a_product_of_two_textures_through_math_matches_cycles(addon, tmp_path):
    scene = _floor_scene()
    material, nodes, links, shader = _material("product")
    multiply = nodes.new("ShaderNodeMath")
    multiply.operation = "MULTIPLY"
    checker = nodes.new("ShaderNodeTexChecker")
    checker.inputs["Scale"].default_value = 5.0
    links.new(_image(nodes, _palette(tmp_path)).outputs["Color"], multiply.inputs[0])
    links.new(checker.outputs["Fac"], multiply.inputs[1])
    ramp = nodes.new("ShaderNodeValToRGB")
    ramp.color_ramp.elements[0].color = (0.05, 0.1, 0.4, 1.0)
    ramp.color_ramp.elements[1].color = (1.0, 0.7, 0.2, 1.0)
    links.new(multiply.outputs["Value"], ramp.inputs["Fac"])
    links.new(ramp.outputs["Color"], shader.inputs["Base Color"])
    _matches_cycles(scene, material, tmp_path)


def test_channels_shuffled_through_separate_and_combine_match_cycles(addon, tmp_path):
    """Red to blue, green to red, blue to green, then an HSV Combine of the shuffled hue."""
    scene = _floor_scene()
    material, nodes, links, shader = _material("shuffle")
    separate = nodes.new("ShaderNodeSeparateColor")
    combine = nodes.new("ShaderNodeCombineColor")
    links.new(_image(nodes, _palette(tmp_path)).outputs["Color"], separate.inputs["Color"])
    for source, target in (("Red", "Blue"), ("Green", "Red"), ("Blue", "Green")):
        links.new(separate.outputs[source], combine.inputs[target])
    hsv = nodes.new("ShaderNodeSeparateColor")
    hsv.mode = "HSV"
    links.new(combine.outputs["Color"], hsv.inputs["Color"])
    rebuilt = nodes.new("ShaderNodeCombineColor")
    rebuilt.mode = "HSL"
    links.new(hsv.outputs["Red"], rebuilt.inputs["Red"])
    links.new(hsv.outputs["Green"], rebuilt.inputs["Green"])
    links.new(combine.outputs["Color"], rebuilt.inputs["Blue"])  # its luminance as lightness
    links.new(rebuilt.outputs["Color"], shader.inputs["Base Color"])
    _matches_cycles(scene, material, tmp_path)


def test_one_texture_feeding_several_inputs_is_one_node_of_the_graph(addon, tmp_path):
    """The palette as both a Mix's factor and its A: the graph holds it once (evaluated
    once per hit), and the render matches Cycles."""
    scene = _floor_scene()
    material, nodes, links, shader = _material("shared")
    mix = nodes.new("ShaderNodeMixRGB")
    mix.blend_type = "MULTIPLY"
    image = _image(nodes, _palette(tmp_path))
    links.new(image.outputs["Color"], mix.inputs["Fac"])
    links.new(image.outputs["Color"], mix.inputs["Color1"])
    mix.inputs["Color2"].default_value = (0.2, 0.9, 0.4, 1.0)
    links.new(mix.outputs["Color"], shader.inputs["Base Color"])
    factor, a, _b = _row(material).inputs
    assert factor is a
    _matches_cycles(scene, material, tmp_path)
