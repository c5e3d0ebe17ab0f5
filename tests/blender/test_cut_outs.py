"""Cut-outs (alpha masks) render as in Cycles: a leaf-like card whose image's alpha drives
the Principled Alpha, or a Mix Shader of a Transparent BSDF and a BSDF by a texture."""

from __future__ import annotations

import math

import blender_support as bs
import bpy
import numpy as np
import pytest
from test_textured_materials import _agree_away_from_edges, _write_png

SIZE = 48


def _card_image(tmp_path):
    """A 4 x 4 RGBA PNG: orange texels, opaque on a checkerboard of 2 x 2 blocks, clear
    (alpha 0) on the others, one block at alpha 128."""
    rgba = np.zeros((4, 4, 4))
    rgba[..., :3] = (230, 120, 20)
    blocks = (np.arange(4)[:, None] // 2 + np.arange(4)[None, :] // 2) % 2 == 0
    rgba[..., 3] = np.where(blocks, 255, 0)
    rgba[:2, :2, 3] = 128
    path = tmp_path / "leaf.png"
    _write_png(path, rgba)
    image = bpy.data.images.load(str(path))
    return image


def _leaf(tmp_path, wiring: str):
    """A card material: the image's Color on the Base Color, its Alpha cutting the card
    out through the Principled Alpha ("alpha") or a Mix Shader with a Transparent BSDF in
    its first input ("mix")."""
    material = bpy.data.materials.new(wiring)
    nodes, links = material.node_tree.nodes, material.node_tree.links
    shader = nodes["Principled BSDF"]
    shader.inputs["Roughness"].default_value = 1.0
    shader.inputs["Specular IOR Level"].default_value = 0.0
    texture = nodes.new("ShaderNodeTexImage")
    texture.image = _card_image(tmp_path)
    texture.interpolation = "Closest"
    links.new(texture.outputs["Color"], shader.inputs["Base Color"])
    if wiring == "alpha":
        links.new(texture.outputs["Alpha"], shader.inputs["Alpha"])
    else:
        clear = nodes.new("ShaderNodeBsdfTransparent")
        mix = nodes.new("ShaderNodeMixShader")
        links.new(texture.outputs["Alpha"], mix.inputs["Fac"])
        links.new(clear.outputs[0], mix.inputs[1])
        links.new(shader.outputs[0], mix.inputs[2])
        links.new(mix.outputs[0], nodes["Material Output"].inputs["Surface"])
    return material


@pytest.mark.parametrize("wiring", ["alpha", "mix"])
def test_a_cut_out_card_and_its_shadow_match_cycles(addon, tmp_path, wiring):
    """The card (seen face on above a grey floor) hides the floor in its opaque texels,
    shows it through the clear ones, half and half at alpha 128; the sun, tilted, casts the
    same holes into its shadow. Within 2 % per pixel away from texel borders."""
    scene = bs.new_scene(engine="WHITTED", size=(SIZE, SIZE))
    bs.add_camera(scene, location=(0, 0, 5), type="ORTHO", ortho_scale=4.0)
    sun = bs.add_light(scene, "SUN", (0, 0, 5), energy=3.0, angle=0.0)
    sun.rotation_euler = (math.radians(20.0), 0.0, 0.0)
    floor = bs.principled("floor", Base_Color=(0.5, 0.5, 0.5, 1), Roughness=1.0)
    floor.node_tree.nodes["Principled BSDF"].inputs["Specular IOR Level"].default_value = 0.0
    bs.add_mesh(scene, "plane", floor, size=20.0)
    bs.add_mesh(scene, "plane", _leaf(tmp_path, wiring), size=2.0, location=(0, 0, 0.6))
    scene.whitted.samples = 16
    bs.use_box_filter(scene)
    whitted = bs.render(scene, tmp_path / "whitted.exr")["rgba"][..., :3]
    bs.use_cycles(scene, 64)
    scene.cycles.transparent_max_bounces = 8
    cycles = bs.render(scene, tmp_path / "cycles.exr")["rgba"][..., :3]
    card = cycles[12:36, 12:36]
    assert len(np.unique(np.round(card[..., 0], 2))) >= 3  # opaque, clear and half texels
    _agree_away_from_edges(whitted, cycles)


def test_the_alpha_output_cuts_the_card_out_and_passes_it_straight_through(addon, tmp_path):
    from whitted.engine.sync.materials import MaterialTable

    table = MaterialTable([])
    row = table.rows[table.row_of(_leaf(tmp_path, "alpha"))]
    mask = table.textures[row["alpha_texture"]]
    assert row["alpha"] == 1.0 and row["ior"] == 1.0
    assert mask.name.endswith(" alpha") and not mask.srgb_encoded
    assert mask.pixels[3, 0, 0] == 128 and mask.pixels[3, 2, 0] == 0  # row 0 is the bottom
    assert row["texture"] != row["alpha_texture"]


def test_a_checker_fac_cuts_out_its_second_colours_cells(addon):
    from whitted.engine.sync.materials import MaterialTable

    material = bpy.data.materials.new("checker mask")
    nodes, links = material.node_tree.nodes, material.node_tree.links
    checker = nodes.new("ShaderNodeTexChecker")
    checker.inputs["Color1"].default_value = (0.3, 0.3, 0.3, 1.0)
    links.new(checker.outputs["Fac"], nodes["Principled BSDF"].inputs["Alpha"])
    table = MaterialTable([])
    row = table.rows[table.row_of(material)]
    mask = table.textures[row["alpha_texture"]]
    assert (mask.color1, mask.color2) == ((1.0, 1.0, 1.0), (0.0, 0.0, 0.0))


def test_a_transparent_bsdf_in_the_second_input_cuts_out_by_one_minus_the_factor(addon):
    from whitted.engine.sync.materials import material_row

    material = bpy.data.materials.new("inverted")
    nodes, links = material.node_tree.nodes, material.node_tree.links
    checker = nodes.new("ShaderNodeTexChecker")
    mix = nodes.new("ShaderNodeMixShader")
    links.new(checker.outputs["Fac"], mix.inputs["Fac"])
    links.new(nodes["Principled BSDF"].outputs[0], mix.inputs[1])
    links.new(nodes.new("ShaderNodeBsdfTransparent").outputs[0], mix.inputs[2])
    links.new(mix.outputs[0], nodes["Material Output"].inputs["Surface"])
    notes: list[str] = []
    row = material_row(material, notes)
    from whitted.engine.tracer.color_nodes import ColorNode

    mask = row["alpha_texture"].texture
    assert mask.kind == ColorNode.INVERT and mask.inputs[1].name == checker.name
    assert row["mix"] is None and not any("Fac" in note for note in notes)


def test_a_glowing_cut_out_lights_the_floor_with_its_mean_opacity_as_in_cycles(addon, tmp_path):
    """A checker-masked emissive panel (half its cells glow) facing a floor from 1.2 m: the
    light on the floor in all within 2 % of Cycles' (it was twice Cycles' with the whole
    panel glowing), 5 % per pixel on average (Whitted spreads the glow evenly over the
    panel, so the cells' faint pattern on the floor is missing)."""
    from test_cycles_parity import _both

    scene = bs.new_scene(engine="WHITTED", size=(32, 32))
    bs.add_camera(scene, location=(0, 0, 5), type="ORTHO", ortho_scale=6.0)
    floor = bs.principled("floor", Base_Color=(0.5, 0.5, 0.5, 1), Roughness=1.0)
    floor.node_tree.nodes["Principled BSDF"].inputs["Specular IOR Level"].default_value = 0.0
    bs.add_mesh(scene, "plane", floor, size=40)
    material = bpy.data.materials.new("glowing cut-out")
    nodes, links = material.node_tree.nodes, material.node_tree.links
    nodes.remove(nodes["Principled BSDF"])
    checker, mix = nodes.new("ShaderNodeTexChecker"), nodes.new("ShaderNodeMixShader")
    checker.inputs["Scale"].default_value = 8.0
    glow = nodes.new("ShaderNodeEmission")
    glow.inputs["Strength"].default_value = 4.0
    links.new(checker.outputs["Fac"], mix.inputs["Fac"])
    links.new(nodes.new("ShaderNodeBsdfTransparent").outputs[0], mix.inputs[1])
    links.new(glow.outputs[0], mix.inputs[2])
    links.new(mix.outputs[0], nodes["Material Output"].inputs["Surface"])
    panel = bs.add_mesh(scene, "plane", material, size=1.5, location=(0.4, -0.2, 1.2))
    panel.rotation_euler = (math.pi, 0.0, 0.3)
    panel.visible_camera = False
    scene.whitted.samples, scene.whitted.shadow_samples = 16, 64
    whitted, cycles = _both(scene, tmp_path, 256)
    lit = cycles[..., 0] > 1e-3
    assert whitted[lit, 0].sum() == pytest.approx(cycles[lit, 0].sum(), rel=0.02)
    error = np.abs(whitted[lit, 0] - cycles[lit, 0]) / cycles[lit, 0]
    assert error.mean() < 0.05, error.mean()


def test_muted_nodes_pass_a_texture_on_or_drop_it_as_cycles(addon):
    """A muted Invert passes the texture's colour on; a muted image gives the input's own
    value."""
    from whitted.engine.sync.materials import material_row

    material = bpy.data.materials.new("muted")
    nodes, links = material.node_tree.nodes, material.node_tree.links
    checker, invert = nodes.new("ShaderNodeTexChecker"), nodes.new("ShaderNodeInvert")
    links.new(checker.outputs["Color"], invert.inputs["Color"])
    links.new(invert.outputs["Color"], nodes["Principled BSDF"].inputs["Base Color"])
    invert.mute = True
    assert material_row(material, [])["texture"].texture.name == checker.name
    checker.mute = True
    assert material_row(material, [])["texture"] is None


def test_an_image_node_without_an_image_is_magenta_and_opaque_as_in_cycles(addon):
    from whitted.engine.sync.materials import MaterialTable

    material = bpy.data.materials.new("no image")
    nodes, links = material.node_tree.nodes, material.node_tree.links
    image = nodes.new("ShaderNodeTexImage")
    links.new(image.outputs["Color"], nodes["Principled BSDF"].inputs["Base Color"])
    links.new(image.outputs["Alpha"], nodes["Principled BSDF"].inputs["Alpha"])
    table = MaterialTable([])
    row = table.rows[table.row_of(material)]
    color, mask = table.textures[row["texture"]], table.textures[row["alpha_texture"]]
    assert color.pixels[0, 0].tolist() == [1.0, 0.0, 1.0]
    assert mask.pixels[0, 0].tolist() == [1.0, 1.0, 1.0]
