"""Materials built from node groups read as the same nodes without the groups: links are
followed into a group node's tree and, from its Group Input, back out to the group node."""

from __future__ import annotations

import blender_support as bs
import bpy
import numpy as np
import pytest
from test_textured_materials import SIZE, _agree_away_from_edges, _both


@pytest.fixture
def row(addon):
    from whitted.engine.sync.materials import material_row

    def run(material, notes=None):
        return material_row(material, [] if notes is None else notes)

    return run


def _group(name: str, inputs: dict[str, str]):
    """A shader node group with ``inputs`` (name -> socket type) and one Shader output, and
    its Group Input and Group Output nodes."""
    group = bpy.data.node_groups.new(name, "ShaderNodeTree")
    for socket, kind in inputs.items():
        group.interface.new_socket(socket, in_out="INPUT", socket_type=kind)
    group.interface.new_socket("Shader", in_out="OUTPUT", socket_type="NodeSocketShader")
    return group, group.nodes.new("NodeGroupInput"), group.nodes.new("NodeGroupOutput")


def _principled_group(name: str = "paint"):
    """A group whose Principled BSDF takes its Base Color and Roughness from the group's
    inputs (Specular IOR Level 0: a plain Lambert surface at Roughness 1)."""
    group, group_in, group_out = _group(
        name, {"Colour": "NodeSocketColor", "Rough": "NodeSocketFloat"}
    )
    bsdf = group.nodes.new("ShaderNodeBsdfPrincipled")
    bsdf.inputs["Specular IOR Level"].default_value = 0.0
    group.links.new(group_in.outputs["Colour"], bsdf.inputs["Base Color"])
    group.links.new(group_in.outputs["Rough"], bsdf.inputs["Roughness"])
    group.links.new(bsdf.outputs[0], group_out.inputs["Shader"])
    return group


def _material_using(group, name: str = "grouped", **inputs):
    """A material whose output is one use of ``group`` with input values ``inputs``."""
    material = bpy.data.materials.new(name)
    tree = material.node_tree
    tree.nodes.remove(tree.nodes["Principled BSDF"])
    node = tree.nodes.new("ShaderNodeGroup")
    node.node_tree = group
    for key, value in inputs.items():
        node.inputs[key].default_value = value
    tree.links.new(node.outputs[0], tree.nodes["Material Output"].inputs["Surface"])
    return material, node


def test_a_shader_inside_a_node_group_reads_as_without_the_group(addon, row):
    notes: list[str] = []
    grouped, _ = _material_using(_principled_group(), Colour=(0.2, 0.4, 0.6, 1.0), Rough=0.3)
    plain = bs.principled(Base_Color=(0.2, 0.4, 0.6, 1.0), Roughness=0.3, Specular_IOR_Level=0.0)
    got, want = row(grouped, notes), row(plain)
    assert notes == []
    for key in ("ka", "kd", "ks", "shininess", "mirror", "alpha"):
        assert got[key] == pytest.approx(want[key]), key


def test_each_use_of_a_group_takes_its_own_inputs(addon, row):
    """Two uses of one group, red and blue, mixed half and half: both colours count (the
    group's Principled node is the same node in both uses)."""
    group = _principled_group()
    material, red = _material_using(group, Colour=(1.0, 0.0, 0.0, 1.0), Rough=1.0)
    tree = material.node_tree
    blue = tree.nodes.new("ShaderNodeGroup")
    blue.node_tree = group
    blue.inputs["Colour"].default_value, blue.inputs["Rough"].default_value = (0, 0, 1, 1), 1.0
    mix = tree.nodes.new("ShaderNodeMixShader")
    mix.inputs["Fac"].default_value = 0.5
    tree.links.new(red.outputs[0], mix.inputs[1])
    tree.links.new(blue.outputs[0], mix.inputs[2])
    tree.links.new(mix.outputs[0], tree.nodes["Material Output"].inputs["Surface"])
    assert row(material)["kd"] == pytest.approx((0.5, 0.0, 0.5))


def test_groups_nest_and_pass_values_between_socket_types(addon, row):
    """An outer group wraps the paint group and feeds its Colour from a float input: a
    scalar into a colour socket is grey, as Blender converts it."""
    inner = _principled_group("inner")
    outer, outer_in, outer_out = _group("outer", {"Grey": "NodeSocketFloat"})
    use = outer.nodes.new("ShaderNodeGroup")
    use.node_tree = inner
    use.inputs["Rough"].default_value = 1.0
    outer.links.new(outer_in.outputs["Grey"], use.inputs["Colour"])
    outer.links.new(use.outputs[0], outer_out.inputs["Shader"])
    material, _ = _material_using(outer, Grey=0.25)
    assert row(material)["kd"] == pytest.approx((0.25, 0.25, 0.25))


def test_a_group_output_left_unlinked_is_black_as_in_cycles(addon, row):
    group, _, _ = _group("empty", {})
    material, _ = _material_using(group)
    r = row(material)
    assert r["kd"] == pytest.approx((0, 0, 0)) and r["emission"] == pytest.approx((0, 0, 0))


def test_a_colour_into_a_float_input_through_a_group_is_its_luminance(addon, row):
    group, group_in, group_out = _group("lum", {"Tone": "NodeSocketColor"})
    emission = group.nodes.new("ShaderNodeEmission")
    emission.inputs["Color"].default_value = (1.0, 1.0, 1.0, 1.0)
    group.links.new(group_in.outputs["Tone"], emission.inputs["Strength"])
    group.links.new(emission.outputs[0], group_out.inputs["Shader"])
    material, _ = _material_using(group, Tone=(1.0, 0.0, 0.0, 1.0))
    assert row(material)["emission"] == pytest.approx((0.2126,) * 3)


def _checker_into(group, name: str = "checker material"):
    """A material whose checker texture, outside the group, feeds the group's Colour."""
    material, node = _material_using(group, name, Rough=1.0)
    tree = material.node_tree
    checker = tree.nodes.new("ShaderNodeTexChecker")
    checker.inputs["Scale"].default_value = 4.0
    checker.inputs["Color1"].default_value = (0.9, 0.6, 0.1, 1.0)
    checker.inputs["Color2"].default_value = (0.1, 0.2, 0.7, 1.0)
    tree.links.new(checker.outputs["Color"], node.inputs["Colour"])
    return material


def test_a_texture_outside_a_group_tints_the_bsdf_inside_as_in_cycles(addon, tmp_path, row):
    scene = bs.new_scene(engine="WHITTED", size=(SIZE, SIZE))
    material = _checker_into(_principled_group())
    assert row(material)["texture"] is not None
    bs.add_camera(scene, location=(0, 0, 5), type="ORTHO", ortho_scale=4.0)
    bs.add_light(scene, "SUN", (0, 0, 5), energy=3.0, angle=0.0)
    bs.add_mesh(scene, "plane", material, size=4.0)
    scene.whitted.samples = 16
    whitted, cycles = _both(scene, tmp_path)
    assert np.ptp(cycles[..., 2]) > 0.3  # the checker shows
    _agree_away_from_edges(whitted, cycles)


def test_a_texture_inside_a_group_is_one_texture_per_use(addon, row):
    """The checker node inside the group, its Scale from the group's input: two materials
    using the group with different scales get two textures."""
    group, group_in, group_out = _group("tiles", {"Scale": "NodeSocketFloat"})
    checker = group.nodes.new("ShaderNodeTexChecker")
    diffuse = group.nodes.new("ShaderNodeBsdfDiffuse")
    group.links.new(group_in.outputs["Scale"], checker.inputs["Scale"])
    group.links.new(checker.outputs["Color"], diffuse.inputs["Color"])
    group.links.new(diffuse.outputs[0], group_out.inputs["Shader"])
    small, _ = _material_using(group, "small", Scale=2.0)
    large, _ = _material_using(group, "large", Scale=8.0)
    first, second = row(small)["texture"], row(large)["texture"]
    assert first.key != second.key
    assert (first.texture.scale, second.texture.scale) == (2.0, 8.0)


def test_an_images_colour_is_premultiplied_unless_its_alpha_reaches_the_output(addon, tmp_path):
    """Cycles premultiplies an image's Color unless its Alpha is used: an Alpha passed out
    of a group but left unused, or linked to a dangling Math node, does not count."""
    from test_textured_materials import _write_png
    from whitted.engine.sync.materials import MaterialTable

    _write_png(tmp_path / "faint.png", np.array([[[255, 255, 255, 64]]]))
    group = bpy.data.node_groups.new("image", "ShaderNodeTree")
    group.interface.new_socket("Color", in_out="OUTPUT", socket_type="NodeSocketColor")
    group.interface.new_socket("Alpha", in_out="OUTPUT", socket_type="NodeSocketFloat")
    image, group_out = group.nodes.new("ShaderNodeTexImage"), group.nodes.new("NodeGroupOutput")
    image.image = bpy.data.images.load(str(tmp_path / "faint.png"))
    group.links.new(image.outputs["Color"], group_out.inputs["Color"])
    group.links.new(image.outputs["Alpha"], group_out.inputs["Alpha"])
    material = bpy.data.materials.new("faint")
    nodes, links = material.node_tree.nodes, material.node_tree.links
    use = nodes.new("ShaderNodeGroup")
    use.node_tree = group
    links.new(use.outputs["Color"], nodes["Principled BSDF"].inputs["Base Color"])
    links.new(use.outputs["Alpha"], nodes.new("ShaderNodeMath").inputs[0])

    def first_texel():
        table = MaterialTable([])
        return int(table.textures[table.rows[table.row_of(material)]["texture"]].pixels[0, 0, 0])

    assert first_texel() == 64  # premultiplied: the Alpha goes nowhere the output sees
    links.new(use.outputs["Alpha"], nodes["Principled BSDF"].inputs["Alpha"])
    assert first_texel() == 255  # the Alpha is used: the colour stays straight
