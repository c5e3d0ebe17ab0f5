"""Graphs of textures: colour and value nodes with textures on several inputs (a mix of
two textures by a third, a product of two textures, channels shuffled through Separate and
Combine, one texture feeding several inputs) are evaluated at hits as Cycles evaluates
them."""

from __future__ import annotations

import blender_support as bs
import bpy
import numpy as np
import pytest
from test_color_nodes import SIZE, _palette
from test_textured_materials import _agree_away_from_edges, _both, _write_png


def _floor_scene():
    return bs.top_view_scene(SIZE, 4.0)


_material = bs.rough_principled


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
    from whitted.ui.material import texture_label

    graph = _row(material)
    assert len(graph.inputs) == 3
    assert texture_label(graph).endswith("(UV, Generated)")  # what the material panel shows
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


def _coordinates(nodes, output: str = "Generated"):
    return nodes.new("ShaderNodeTexCoord").outputs[output]


def _close_to_cycles(scene, material, tmp_path, mean: float = 0.005, worst: float = 0.05):
    """For smooth textures: Whitted within ``mean`` of Cycles on average, ``worst`` at
    every pixel (Cycles' 16 jittered samples against Whitted's)."""
    bs.add_mesh(scene, "plane", material, size=4.0)
    whitted, cycles = _both(scene, tmp_path)
    difference = np.abs(whitted - cycles)
    assert cycles.std() > 0.05  # the texture shows
    assert difference.mean() < mean and difference.max() < worst, (
        f"mean {difference.mean():.4f}, max {difference.max():.4f}"
    )


def test_a_checker_distorted_by_a_noise_on_its_vector_matches_cycles(addon, tmp_path):
    """Generated coordinates mixed with a Noise's colour (the usual distortion set-up) feed
    a Checker's Vector: the cells' borders wander as in Cycles."""
    scene = _floor_scene()
    material, nodes, links, shader = _material("distorted checker")
    noise = nodes.new("ShaderNodeTexNoise")
    noise.inputs["Scale"].default_value = 3.0
    mix = nodes.new("ShaderNodeMix")
    mix.data_type = "VECTOR"
    sockets = {s.identifier: s for s in mix.inputs}
    sockets["Factor_Float"].default_value = 0.3
    links.new(_coordinates(nodes), sockets["A_Vector"])
    links.new(noise.outputs["Color"], sockets["B_Vector"])
    checker = nodes.new("ShaderNodeTexChecker")
    checker.inputs["Scale"].default_value = 4.0
    links.new({s.identifier: s for s in mix.outputs}["Result_Vector"], checker.inputs["Vector"])
    links.new(checker.outputs["Color"], shader.inputs["Base Color"])
    assert _row(material).vector is not None
    _matches_cycles(scene, material, tmp_path)


def test_snapped_object_coordinates_through_a_mapping_give_noise_cells_as_in_cycles(
    addon, tmp_path
):
    """Object coordinates snapped to 0.5 m by Vector Math, then turned and scaled by a
    Mapping node, feed a Noise: one noise value per cell."""
    scene = _floor_scene()
    material, nodes, links, shader = _material("noise cells")
    snap = nodes.new("ShaderNodeVectorMath")
    snap.operation = "SNAP"
    snap.inputs[1].default_value = (0.5, 0.5, 0.5)
    links.new(_coordinates(nodes, "Object"), snap.inputs[0])
    mapping = nodes.new("ShaderNodeMapping")
    mapping.inputs["Rotation"].default_value = (0.2, 0.0, 0.5)
    mapping.inputs["Scale"].default_value = (1.5, 2.0, 1.0)
    mapping.inputs["Location"].default_value = (0.3, -0.2, 0.1)
    links.new(snap.outputs["Vector"], mapping.inputs["Vector"])
    noise = nodes.new("ShaderNodeTexNoise")
    links.new(mapping.outputs["Vector"], noise.inputs["Vector"])
    links.new(noise.outputs["Color"], shader.inputs["Base Color"])
    _matches_cycles(scene, material, tmp_path)


def test_texture_coordinates_shown_as_a_colour_match_cycles(addon, tmp_path):
    """Generated coordinates straight into the Base Color: the floor shows its own texture
    space as red and green ramps."""
    scene = _floor_scene()
    material, nodes, links, shader = _material("coordinates as colour")
    links.new(_coordinates(nodes), shader.inputs["Base Color"])
    _close_to_cycles(scene, material, tmp_path)


def test_a_vector_read_as_a_value_is_the_mean_of_its_components_as_in_cycles(addon, tmp_path):
    """Generated coordinates into a Math node (a value input): (x + y + z) / 3 per hit, a
    grey ramp, as Blender converts a vector to a value; through Vector Math Length too."""
    scene = _floor_scene()
    material, nodes, links, shader = _material("vector as value")
    add = nodes.new("ShaderNodeMath")
    add.inputs[1].default_value = 0.1
    links.new(_coordinates(nodes), add.inputs[0])
    length = nodes.new("ShaderNodeVectorMath")
    length.operation = "LENGTH"
    links.new(_coordinates(nodes, "Object"), length.inputs[0])
    combine = nodes.new("ShaderNodeCombineColor")
    links.new(add.outputs["Value"], combine.inputs["Red"])
    links.new(length.outputs["Value"], combine.inputs["Green"])
    links.new(combine.outputs["Color"], shader.inputs["Base Color"])
    _close_to_cycles(scene, material, tmp_path)


def test_a_vector_on_a_value_input_of_the_material_is_read_by_its_mean_as_in_cycles(
    addon, tmp_path
):
    """Generated coordinates straight into the Principled Alpha: the floor fades with
    (x + y + z) / 3 of its texture space over a grey world, as in Cycles."""
    scene = _floor_scene()
    scene.world.node_tree.nodes["Background"].inputs["Color"].default_value = (0.2, 0.3, 0.4, 1)
    material, nodes, links, shader = _material("vector alpha")
    shader.inputs["Base Color"].default_value = (0.9, 0.6, 0.1, 1.0)
    links.new(_coordinates(nodes), shader.inputs["Alpha"])
    _close_to_cycles(scene, material, tmp_path)


def test_a_deep_graph_sharing_its_nodes_syncs_with_a_short_name(addon, tmp_path):
    """30 Math nodes, each reading the three before it (a ladder whose paths double at
    every rung): the graph holds each node once and its name stays short."""
    from whitted.engine.tracer.textures import ColorOp, nodes

    _floor_scene()
    material, tree_nodes, links, shader = _material("ladder")
    rungs = [_image(tree_nodes, _palette(tmp_path)).outputs["Color"]] * 3
    for _ in range(30):
        node = tree_nodes.new("ShaderNodeMath")
        node.operation = "MULTIPLY_ADD"
        for i, source in enumerate(rungs[-3:]):
            links.new(source, node.inputs[i])
        rungs.append(node.outputs["Value"])
    links.new(rungs[-1], shader.inputs["Base Color"])
    graph = _row(material)
    assert sum(isinstance(n, ColorOp) for n in nodes(graph)) == 30
    assert len(graph.name) < 100


def test_a_node_reached_past_the_depth_limit_still_drives_a_nearer_input(addon, tmp_path):
    """An image through 33 Gamma nodes to the Base Color (cut off after 32), the first
    Gamma also straight to the Emission Color: the emission still reads the texture."""
    from whitted.engine.sync.materials import material_row

    material, nodes, links, shader = _material("deep chain")
    source = _image(nodes, _palette(tmp_path)).outputs["Color"]
    first = None
    for _ in range(33):
        gamma = nodes.new("ShaderNodeGamma")
        links.new(source, gamma.inputs["Color"])
        source = gamma.outputs["Color"]
        first = first or gamma
    links.new(source, shader.inputs["Base Color"])
    links.new(first.outputs["Color"], shader.inputs["Emission Color"])
    shader.inputs["Emission Strength"].default_value = 1.0
    row = material_row(material, [])
    assert row["emission_texture"] is not None


def test_two_colour_attributes_of_one_material_are_noted_where_one_is_read(addon):
    from whitted.engine.sync import sync_scene

    scene = _floor_scene()
    material, nodes, links, shader = _material("two layers")
    a, b = nodes.new("ShaderNodeVertexColor"), nodes.new("ShaderNodeVertexColor")
    a.layer_name, b.layer_name = "one", "two"
    mix = nodes.new("ShaderNodeMixRGB")
    links.new(a.outputs["Color"], mix.inputs["Color1"])
    links.new(b.outputs["Color"], mix.inputs["Color2"])
    links.new(mix.outputs["Color"], shader.inputs["Base Color"])
    plane = bs.add_mesh(scene, "plane", material, size=4.0)
    for name in ("one", "two"):
        plane.data.color_attributes.new(name, "FLOAT_COLOR", "CORNER")
    notes: list[str] = []
    sync_scene(bpy.context.evaluated_depsgraph_get(), notes=notes)
    assert any("colour attributes two read as one" in note for note in notes)


def test_mappings_of_every_type_inside_a_vector_graph_match_cycles(addon, tmp_path):
    """Object coordinates through a Vector mapping (no Location: Blender hides it), a
    Normal mapping and a Texture mapping, summed by Vector Math, feed a Checker."""
    scene = _floor_scene()
    material, nodes, links, shader = _material("mappings")
    source, total = _coordinates(nodes, "Object"), None
    for kind in ("VECTOR", "NORMAL", "TEXTURE"):
        mapping = nodes.new("ShaderNodeMapping")
        mapping.vector_type = kind
        mapping.inputs["Rotation"].default_value = (0.3, 0.2, 0.6)
        mapping.inputs["Scale"].default_value = (1.5, 0.8, 1.2)
        links.new(source, mapping.inputs["Vector"])
        if total is None:
            total = mapping.outputs["Vector"]
            continue
        add = nodes.new("ShaderNodeVectorMath")
        links.new(total, add.inputs[0])
        links.new(mapping.outputs["Vector"], add.inputs[1])
        total = add.outputs["Vector"]
    checker = nodes.new("ShaderNodeTexChecker")
    checker.inputs["Scale"].default_value = 0.4
    links.new(total, checker.inputs["Vector"])
    links.new(checker.outputs["Color"], shader.inputs["Base Color"])
    _matches_cycles(scene, material, tmp_path)


def _checker_at(material, vector, scale: float) -> None:
    """A Checker of ``scale`` read at the vector output ``vector`` on the material's
    Principled Base Color."""
    nodes, links = material.node_tree.nodes, material.node_tree.links
    checker = nodes.new("ShaderNodeTexChecker")
    checker.inputs["Scale"].default_value = scale
    links.new(vector, checker.inputs["Vector"])
    links.new(checker.outputs["Color"], nodes["Principled BSDF"].inputs["Base Color"])


@pytest.mark.parametrize(
    "rotation_type, invert",
    [
        ("AXIS_ANGLE", False),
        ("AXIS_ANGLE", True),
        ("X_AXIS", False),
        ("Y_AXIS", True),
        ("Z_AXIS", False),
        ("EULER_XYZ", False),
        ("EULER_XYZ", True),
    ],
)
def test_a_vector_rotate_of_every_type_turns_a_checker_as_in_cycles(
    addon, tmp_path, rotation_type, invert
):
    """Object coordinates turned about a centre off the origin by a Vector Rotate, then
    into a Checker."""
    scene = _floor_scene()
    material, nodes, links, _ = _material("turned")
    turn = nodes.new("ShaderNodeVectorRotate")
    turn.rotation_type, turn.invert = rotation_type, invert
    sockets = {socket.identifier: socket for socket in turn.inputs}  # hidden ones too
    sockets["Center"].default_value = (0.4, -0.3, 0.2)
    sockets["Axis"].default_value = (1.0, 2.0, 3.0)
    sockets["Angle"].default_value = 0.7
    sockets["Rotation"].default_value = (0.3, 0.5, 0.9)
    links.new(_coordinates(nodes, "Object"), sockets["Vector"])
    _checker_at(material, turn.outputs["Vector"], 0.6)
    _matches_cycles(scene, material, tmp_path)


@pytest.mark.parametrize("extend", ["EXTRAPOLATED", "HORIZONTAL"])
def test_vector_curves_bend_each_component_of_the_coordinates_as_in_cycles(addon, tmp_path, extend):
    """Object coordinates (-2 .. 2 across the floor, beyond the curves' -1 .. 1) through
    Vector Curves bent differently per component, at factor 0.8, into a Checker."""
    scene = _floor_scene()
    material, nodes, links, _ = _material("bent")
    curves = nodes.new("ShaderNodeVectorCurve")
    curves.mapping.extend = extend
    for curve, (x, y) in zip(
        curves.mapping.curves, ((0.2, 0.6), (-0.3, 0.1), (0.5, -0.2)), strict=True
    ):
        curve.points.new(x, y)
    curves.mapping.update()
    sockets = {socket.identifier: socket for socket in curves.inputs}
    sockets["Fac"].default_value = 0.8
    links.new(_coordinates(nodes, "Object"), sockets["Vector"])
    _checker_at(material, curves.outputs["Vector"], 1.5)
    _matches_cycles(scene, material, tmp_path)


@pytest.mark.parametrize("projection", ["SPHERE", "TUBE"])
def test_an_image_wrapped_on_a_sphere_or_a_tube_reads_as_in_cycles(addon, tmp_path, projection):
    """The palette image projected from object coordinates turned a quarter about X (so
    the floor spans longitude and latitude, or height), Closest: the same texels as Cycles
    away from their edges."""
    scene = _floor_scene()
    material, nodes, links, shader = _material(projection.lower())
    image = _image(nodes, _palette(tmp_path))
    image.projection = projection
    turn = nodes.new("ShaderNodeMapping")
    turn.inputs["Rotation"].default_value = (1.5708, 0.0, 0.0)
    turn.inputs["Scale"].default_value = (0.2, 0.2, 0.2)
    turn.inputs["Location"].default_value = (0.5, 0.5, 0.5)
    links.new(_coordinates(nodes, "Object"), turn.inputs["Vector"])
    links.new(turn.outputs["Vector"], image.inputs["Vector"])
    links.new(image.outputs["Color"], shader.inputs["Base Color"])
    assert _row(material).projection == projection
    _matches_cycles(scene, material, tmp_path)


def test_a_mapping_moved_by_a_texture_is_evaluated_per_hit_as_in_cycles(addon, tmp_path):
    """Generated coordinates through a Mapping whose Location is a Noise's colour, straight
    into a Checker's Vector (no node between): the cells shift with the noise."""
    scene = _floor_scene()
    material, nodes, links, shader = _material("noisy mapping")
    mapping = nodes.new("ShaderNodeMapping")
    noise = nodes.new("ShaderNodeTexNoise")
    noise.inputs["Scale"].default_value = 2.0
    links.new(_coordinates(nodes), mapping.inputs["Vector"])
    links.new(noise.outputs["Color"], mapping.inputs["Location"])
    checker = nodes.new("ShaderNodeTexChecker")
    checker.inputs["Scale"].default_value = 3.0
    links.new(mapping.outputs["Vector"], checker.inputs["Vector"])
    links.new(checker.outputs["Color"], shader.inputs["Base Color"])
    _matches_cycles(scene, material, tmp_path)


def _folded_row(name: str, build):
    """``material_row`` of a material whose ``build(nodes, links, shader)`` wires constant
    nodes into the Principled BSDF; the notes must stay empty."""
    from whitted.engine.sync.materials import material_row

    material, nodes, links, shader = _material(name)
    build(nodes, links, shader)
    notes: list[str] = []
    row = material_row(material, notes)
    return row, notes


def test_a_folded_vector_on_a_value_input_is_the_mean_of_its_components(addon):
    def build(nodes, links, shader):
        combine = nodes.new("ShaderNodeCombineXYZ")
        combine.inputs["X"].default_value = 0.9
        links.new(combine.outputs["Vector"], shader.inputs["Alpha"])

    row, notes = _folded_row("folded vector", build)
    assert notes == [] and row["alpha"] == pytest.approx(0.3)


def test_folding_a_graph_whose_paths_double_at_every_node_visits_each_node_once(addon):
    """A Value of 1 squared by 30 Math nodes in turn (2^30 paths) is 1."""

    def build(nodes, links, shader):
        value = nodes.new("ShaderNodeValue")
        value.outputs[0].default_value = 1.0
        source = value.outputs[0]
        for _ in range(30):
            square = nodes.new("ShaderNodeMath")
            square.operation = "MULTIPLY"
            links.new(source, square.inputs[0])
            links.new(source, square.inputs[1])
            source = square.outputs["Value"]
        links.new(source, shader.inputs["Alpha"])

    row, notes = _folded_row("squares", build)
    assert notes == [] and row["alpha"] == pytest.approx(1.0)


def test_an_infinity_folded_on_the_way_compares_as_in_cycles(addon):
    """10^400 is infinite in float32: Less Than 1 gives 0 (Cycles), not 1."""

    def build(nodes, links, shader):
        power = nodes.new("ShaderNodeMath")
        power.operation = "POWER"
        power.inputs[0].default_value, power.inputs[1].default_value = 10.0, 400.0
        less = nodes.new("ShaderNodeMath")
        less.operation = "LESS_THAN"
        less.inputs[1].default_value = 1.0
        links.new(power.outputs[0], less.inputs[0])
        links.new(less.outputs[0], shader.inputs["Alpha"])

    row, notes = _folded_row("infinity", build)
    assert notes == [] and row["alpha"] == pytest.approx(0.0)


def test_a_ramps_alpha_output_is_not_read_as_its_colour(addon):
    def build(nodes, links, shader):
        ramp = nodes.new("ShaderNodeValToRGB")
        for element in ramp.color_ramp.elements:
            element.color = (0.0, 1.0, 0.0, 0.1)
        links.new(ramp.outputs["Alpha"], shader.inputs["Alpha"])

    row, notes = _folded_row("ramp alpha", build)
    assert row["alpha"] != pytest.approx(0.7152)  # not green's luminance
    assert any("ShaderNodeValToRGB" in note for note in notes)


MATH_NODE_OPERATIONS = [
    item.identifier for item in bpy.types.ShaderNodeMath.bl_rna.properties["operation"].enum_items
]


@pytest.mark.parametrize("operation", MATH_NODE_OPERATIONS)
def test_every_math_operation_on_a_texture_matches_cycles(addon, tmp_path, operation):
    """The palette's value as the Math node's first input (0.7 and 0.3 the others), the
    result as a grey Base Color."""
    scene = _floor_scene()
    material, nodes, links, shader = _material(f"math {operation}")
    node = nodes.new("ShaderNodeMath")
    node.operation = operation
    node.inputs[1].default_value, node.inputs[2].default_value = 0.7, 0.3
    links.new(_image(nodes, _palette(tmp_path)).outputs["Color"], node.inputs[0])
    links.new(node.outputs["Value"], shader.inputs["Base Color"])
    assert _row(material) is not None
    bs.add_mesh(scene, "plane", material, size=4.0)
    whitted, cycles = _both(scene, tmp_path)
    _agree_away_from_edges(whitted, cycles)


@pytest.mark.parametrize(
    "operation",
    ["PROJECT", "REFLECT", "REFRACT", "FACEFORWARD", "WRAP", "POWER", "SIGN", "ROUND"],
)
def test_more_vector_math_operations_match_cycles(addon, tmp_path, operation):
    """Object coordinates and a constant vector through the operation into a Checker."""
    scene = _floor_scene()
    material, nodes, links, shader = _material(f"vector {operation}")
    node = nodes.new("ShaderNodeVectorMath")
    node.operation = operation
    wide = operation == "WRAP"  # a wrap range of a few cells
    node.inputs[1].default_value = (2.5, 1.5, 2.0) if wide else (0.6, -0.3, 0.8)
    node.inputs[2].default_value = (-1.0, -0.5, 0.0) if wide else (-0.2, 0.4, 0.5)
    {s.identifier: s for s in node.inputs}["Scale"].default_value = 0.7
    links.new(_coordinates(nodes, "Object"), node.inputs[0])
    checker = nodes.new("ShaderNodeTexChecker")
    checker.inputs["Scale"].default_value = 0.6
    links.new(node.outputs["Vector"], checker.inputs["Vector"])
    links.new(checker.outputs["Color"], shader.inputs["Base Color"])
    bs.add_mesh(scene, "plane", material, size=4.0)
    whitted, cycles = _both(scene, tmp_path)
    assert len(np.unique(np.round(cycles[..., 0], 2))) > 1  # both cell colours show
    _agree_away_from_edges(whitted, cycles)
