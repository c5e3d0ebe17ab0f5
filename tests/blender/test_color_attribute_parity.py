"""The Color Attribute node against Cycles 5.3: byte and float colours on points and
corners, as emission and as a sun-lit base colour."""

from __future__ import annotations

import blender_support as bs
import bpy
import numpy as np
import pytest


def _painted_grid(engine: str, domain: str, data_type: str, socket: str, layer: str = ""):
    scene = bs.engine_scene(engine, (48, 48), 64, 16)
    material = bs.principled(
        "painted", Base_Color=(0, 0, 0, 1), Specular_IOR_Level=0.0, Emission_Strength=1.0
    )
    tree = material.node_tree
    node = tree.nodes.new("ShaderNodeVertexColor")
    node.layer_name = layer
    tree.links.new(node.outputs["Color"], tree.nodes["Principled BSDF"].inputs[socket])
    if socket == "Base Color":
        tree.nodes["Principled BSDF"].inputs["Emission Strength"].default_value = 0.0
        bs.add_light(scene, "SUN", (0.0, 0.0, 5.0), rotation=(0.3, 0.2, 0.0), energy=3.0)
    grid = bs.add_mesh(scene, "grid", material, size=4.0, x_subdivisions=4, y_subdivisions=3)
    colors = grid.data.color_attributes.new("paint", data_type, domain)
    rgb = np.random.default_rng(1).uniform(0.0, 1.0, (len(colors.data), 3))
    rgba = np.concatenate([rgb, np.ones((len(rgb), 1))], axis=1).astype(np.float32)
    colors.data.foreach_set("color", rgba.ravel())
    bs.add_camera(scene, (0.0, 0.0, 5.0), type="ORTHO", ortho_scale=4.0)
    return scene


@pytest.mark.parametrize(
    ("domain", "data_type", "socket"),
    [
        ("POINT", "BYTE_COLOR", "Emission Color"),
        ("CORNER", "FLOAT_COLOR", "Emission Color"),
        ("POINT", "FLOAT_COLOR", "Base Color"),
    ],
)
def test_colour_attribute_matches_cycles(addon, tmp_path, domain, data_type, socket):
    images = {
        engine: bs.render(_painted_grid(engine, domain, data_type, socket), tmp_path / "i.exr")[
            "rgba"
        ][..., :3]
        for engine in ("CYCLES", "WHITTED")
    }
    cycles, whitted = images["CYCLES"], images["WHITTED"]
    assert cycles.std() > 0.1  # painted, not flat
    difference = np.abs(whitted - cycles)
    # colours change within a pixel (and jump across face edges): 16 samples against 64
    assert np.quantile(difference, 0.99) < 0.01 and difference.mean() < 0.003
    assert difference.max() < 0.05


@pytest.mark.parametrize("domain", ["POINT", "FACE"])
def test_a_named_colour_attribute_is_read_not_the_render_one(addon, tmp_path, domain):
    images = {}
    for engine in ("CYCLES", "WHITTED"):
        scene = _painted_grid(engine, "POINT", "FLOAT_COLOR", "Emission Color", layer="other")
        grid = bpy.data.objects["Grid"]
        other = grid.data.color_attributes.new("other", "FLOAT_COLOR", domain)
        rgb = np.random.default_rng(5).uniform(0.0, 1.0, (len(other.data), 3))
        rgba = np.concatenate([rgb, np.ones((len(rgb), 1))], axis=1).astype(np.float32)
        other.data.foreach_set("color", rgba.ravel())
        grid.data.color_attributes.render_color_index = 0  # "paint" stays the render one
        images[engine] = bs.render(scene, tmp_path / f"{engine}.exr")["rgba"][..., :3]
    difference = np.abs(images["WHITTED"] - images["CYCLES"])
    assert np.quantile(difference, 0.99) < 0.01 and difference.mean() < 0.003


def _lit_by_painted_panel(engine: str, painted: bool):
    """A white floor under a panel that glows with its colour attribute (red, or absent)."""
    scene = bs.engine_scene(engine, (48, 32), 64, 4)
    glow = bs.principled(
        "glow", Base_Color=(0, 0, 0, 1), Specular_IOR_Level=0.0, Emission_Strength=4.0
    )
    tree = glow.node_tree
    node = tree.nodes.new("ShaderNodeVertexColor")
    tree.links.new(node.outputs["Color"], tree.nodes["Principled BSDF"].inputs["Emission Color"])
    panel = bs.add_mesh(scene, "plane", glow, size=2.0, location=(0.0, 0.0, 1.0))
    panel.rotation_euler = (np.pi, 0.0, 0.0)  # glowing downwards
    if painted:
        colors = panel.data.color_attributes.new("paint", "FLOAT_COLOR", "POINT")
        red = np.tile([1.0, 0.0, 0.0, 1.0], len(colors.data)).astype(np.float32)
        colors.data.foreach_set("color", red)
    bs.add_mesh(scene, "plane", bs.principled("floor", Specular_IOR_Level=0.0), size=10.0)
    camera = bs.add_camera(scene, (0.0, -6.0, 0.6), lens=35.0)
    bs.look_at(camera, (0.0, 0.0, 0.0))
    return scene


@pytest.mark.parametrize("painted", [True, False])
def test_a_painted_emitter_lights_with_its_colours(addon, tmp_path, painted):
    images = {
        engine: bs.render(_lit_by_painted_panel(engine, painted), tmp_path / "lit.exr")["rgba"]
        for engine in ("CYCLES", "WHITTED")
    }
    floor = slice(8, 17)  # the rows that show the floor under the panel
    cycles = images["CYCLES"][floor, :, :3].mean(axis=(0, 1))
    whitted = images["WHITTED"][floor, :, :3].mean(axis=(0, 1))
    if painted:
        assert cycles[0] > 0.05 and cycles[1] < 0.01 * cycles[0]  # red light, only
        assert abs(whitted[0] / cycles[0] - 1.0) < 0.1 and whitted[1] < 0.01 * whitted[0]
    else:
        assert cycles.max() < 1e-3 and whitted.max() < 1e-3  # a black panel lights nothing
