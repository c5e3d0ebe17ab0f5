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


def _lit_by_painted_panel(engine: str, painted, between: str = "", moving: bool = False):
    """A white floor under a panel that glows with its colour attribute (``painted``: an
    RGB, or None for no attribute), through a colour node ``between`` (Invert, or a Color
    Ramp black below 0.6), moving while the shutter is open."""
    scene = bs.engine_scene(engine, (48, 32), 64, 4)
    glow = bs.principled(
        "glow", Base_Color=(0, 0, 0, 1), Specular_IOR_Level=0.0, Emission_Strength=4.0
    )
    tree = glow.node_tree
    node = tree.nodes.new("ShaderNodeVertexColor")
    color = node.outputs["Color"]
    if between == "invert":
        invert = tree.nodes.new("ShaderNodeInvert")
        tree.links.new(color, invert.inputs["Color"])
        color = invert.outputs["Color"]
    elif between == "ramp":
        ramp = tree.nodes.new("ShaderNodeValToRGB")
        ramp.color_ramp.interpolation = "CONSTANT"
        ramp.color_ramp.elements[1].position = 0.6
        tree.links.new(color, ramp.inputs["Fac"])
        color = ramp.outputs["Color"]
    tree.links.new(color, tree.nodes["Principled BSDF"].inputs["Emission Color"])
    panel = bs.add_mesh(scene, "plane", glow, size=2.0, location=(0.0, 0.0, 1.0))
    panel.rotation_euler = (np.pi, 0.0, 0.0)  # glowing downwards
    if painted is not None:
        colors = panel.data.color_attributes.new("paint", "FLOAT_COLOR", "POINT")
        rgba = np.tile([*painted, 1.0], len(colors.data)).astype(np.float32)
        colors.data.foreach_set("color", rgba)
    if moving:
        scene.render.use_motion_blur = True
        bs.key_linearly(panel, "location", {0: (-0.1, 0.0, 1.0), 2: (0.1, 0.0, 1.0)})
        scene.frame_set(1)
    bs.add_mesh(scene, "plane", bs.principled("floor", Specular_IOR_Level=0.0), size=10.0)
    camera = bs.add_camera(scene, (0.0, -6.0, 0.6), lens=35.0)
    bs.look_at(camera, (0.0, 0.0, 0.0))
    return scene


PANELS = {
    "red": ((1.0, 0.0, 0.0), "", False),
    "red, moving": ((1.0, 0.0, 0.0), "", True),
    "white through a ramp black at grey": ((1.0, 1.0, 1.0), "ramp", False),
    "unpainted, inverted": (None, "invert", False),
    "unpainted": (None, "", False),
}


@pytest.mark.parametrize("case", PANELS)
def test_a_painted_emitter_lights_with_its_colours(addon, tmp_path, case):
    painted, between, moving = PANELS[case]
    images = {}
    for engine in ("CYCLES", "WHITTED"):
        scene = _lit_by_painted_panel(engine, painted, between, moving)
        images[engine] = bs.render(scene, tmp_path / "lit.exr")["rgba"]
    floor = slice(8, 17)  # the rows that show the floor under the panel
    cycles = images["CYCLES"][floor, :, :3].mean(axis=(0, 1))
    whitted = images["WHITTED"][floor, :, :3].mean(axis=(0, 1))
    if cycles.max() < 1e-3:  # a black panel lights nothing
        assert whitted.max() < 1e-3
        return
    assert cycles.max() > 0.05
    lit = cycles > 0.01 * cycles.max()
    assert np.all(np.abs(whitted[lit] / cycles[lit] - 1.0) < 0.1)
    assert np.all(whitted[~lit] < 0.01 * whitted.max())
