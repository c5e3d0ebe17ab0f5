"""The Metallic BSDF shades as the Principled BSDF's metal of its facing reflectance, as in
Cycles: F82 Tint's Base Color, or a Physical Conductor's complex index."""

from __future__ import annotations

import blender_support as bs
import bpy
import numpy as np
import pytest

GOLD_N, GOLD_K = (0.18, 0.42, 1.37), (3.42, 2.35, 1.77)  # a conductor's index n + ik


def _metallic(fresnel: str, roughness: float, color=(0.9, 0.5, 0.2)):
    material = bpy.data.materials.new("metal")
    nodes, links = material.node_tree.nodes, material.node_tree.links
    nodes.remove(nodes["Principled BSDF"])
    node = nodes.new("ShaderNodeBsdfMetallic")
    node.fresnel_type = fresnel
    sockets = {socket.identifier: socket for socket in node.inputs}  # hidden ones too
    sockets["Base Color"].default_value = (*color, 1.0)
    sockets["IOR"].default_value = GOLD_N
    sockets["Extinction"].default_value = GOLD_K
    sockets["Roughness"].default_value = roughness
    links.new(node.outputs[0], nodes["Material Output"].inputs["Surface"])
    return material


def _row(material):
    from whitted.engine.sync.materials import material_row

    return material_row(material, [])


@pytest.mark.parametrize("roughness", [0.05, 0.5])
def test_f82_tint_is_the_principled_metal_of_its_base_color(addon, roughness):
    principled = bs.principled(Base_Color=(0.9, 0.5, 0.2, 1), Metallic=1.0, Roughness=roughness)
    want = _row(principled)
    got = _row(_metallic("F82", roughness))
    for key in ("ka", "kd", "ks", "shininess", "mirror", "ks_rise", "mirror_rise"):
        assert got[key] == pytest.approx(want[key]), key


def test_a_physical_conductor_reflects_its_normal_incidence_fresnel(addon):
    n, k = np.array(GOLD_N), np.array(GOLD_K)
    f0 = ((n - 1.0) ** 2 + k**2) / ((n + 1.0) ** 2 + k**2)
    row = _row(_metallic("PHYSICAL_CONDUCTOR", 0.05))
    assert row["mirror"] == pytest.approx(tuple(f0), rel=1e-6)
    assert row["kd"] == pytest.approx((0.0, 0.0, 0.0))


@pytest.mark.parametrize("fresnel", ["F82", "PHYSICAL_CONDUCTOR"])
@pytest.mark.parametrize("roughness", [0.05, 0.5])
def test_a_metallic_plane_under_a_white_world_matches_cycles(addon, tmp_path, fresnel, roughness):
    """Seen head on under a white world: the reflectance per channel within 3.5 % of
    Cycles (exact for the mirror; the rough lobe's layer albedo as the Principled's)."""
    whitted, cycles = bs.white_world_reflectance(lambda: _metallic(fresnel, roughness), tmp_path)
    np.testing.assert_allclose(whitted, cycles, rtol=0.035)


def _checkered_metal(principled: bool):
    """A metal (Metallic BSDF, or Principled with Metallic 1) of roughness 0.3 whose Base
    Color is a red and blue checker."""
    material = bpy.data.materials.new("checkered metal")
    nodes, links = material.node_tree.nodes, material.node_tree.links
    if principled:
        node = nodes["Principled BSDF"]
        node.inputs["Metallic"].default_value = 1.0
    else:
        nodes.remove(nodes["Principled BSDF"])
        node = nodes.new("ShaderNodeBsdfMetallic")
        links.new(node.outputs[0], nodes["Material Output"].inputs["Surface"])
    node.inputs["Roughness"].default_value = 0.3
    checker = nodes.new("ShaderNodeTexChecker")
    checker.inputs["Scale"].default_value = 2.0
    checker.inputs["Color1"].default_value = (0.9, 0.1, 0.1, 1.0)
    checker.inputs["Color2"].default_value = (0.1, 0.1, 0.9, 1.0)
    links.new(checker.outputs["Color"], node.inputs["Base Color"])
    return material


@pytest.mark.parametrize("principled", [False, True])
def test_a_metal_with_a_textured_base_color_reflects_in_its_colours_as_in_cycles(
    addon, tmp_path, principled
):
    """Under a white world each checker cell reflects its own colour: the red and the blue
    cells' centres within 4 % of Cycles per channel (0.02 absolute for the dark ones)."""
    scene = bs.new_scene(engine="WHITTED", size=(32, 32))
    bs.add_camera(scene, location=(0, 0, 5), type="ORTHO", ortho_scale=2.0)
    bs.add_mesh(scene, "plane", _checkered_metal(principled), size=4.0)
    background = scene.world.node_tree.nodes["Background"]
    background.inputs["Color"].default_value = (1.0, 1.0, 1.0, 1.0)
    background.inputs["Strength"].default_value = 1.0
    scene.whitted.samples = 4
    whitted = bs.render(scene, tmp_path / "whitted.exr")["rgba"][..., :3]
    bs.use_cycles(scene, 64)
    scene.cycles.max_bounces = scene.cycles.glossy_bounces = 4
    cycles = bs.render(scene, tmp_path / "cycles.exr")["rgba"][..., :3]
    centres = (slice(4, 12), slice(4, 12)), (slice(4, 12), slice(20, 28))  # two cells, inside
    for cell in centres:
        w, c = whitted[cell].mean(axis=(0, 1)), cycles[cell].mean(axis=(0, 1))
        np.testing.assert_allclose(w, c, rtol=0.04, atol=0.02)
    reds = [whitted[cell][..., 0].mean() for cell in centres]
    assert abs(reds[0] - reds[1]) > 0.5  # one cell red, the other blue


def test_a_textured_metal_under_a_coat_keeps_the_socket_colour_with_a_note(addon):
    from whitted.engine.sync.materials import material_row

    material = _checkered_metal(principled=True)
    material.node_tree.nodes["Principled BSDF"].inputs["Coat Weight"].default_value = 1.0
    notes: list[str] = []
    row = material_row(material, notes)
    assert row["glossy_tint_mean"] == (0.0, 0.0, 0.0)
    assert any("metallic part" in note for note in notes), notes


def test_a_textured_rough_metals_light_passes_are_glossy_as_in_cycles(addon, tmp_path):
    """A rough Principled metal of a checkered Base Color under a white world: all of its
    light is Glossy Direct (1, as in Cycles), none Diffuse, and Glossy Color shows each
    cell's colour, within 5 % of Cycles or 0.02 (the rough lobe's albedo E(F0) is the one
    of the texture's mean, scaled: a channel of 0.1 reads 0.094 where Cycles has 0.113)."""
    passes = {}
    for engine in ("WHITTED", "CYCLES"):
        scene = bs.new_scene(engine, (32, 32))
        if engine == "CYCLES":
            bs.use_cycles(scene, 64)
            scene.cycles.max_bounces = scene.cycles.glossy_bounces = 4
        else:
            scene.whitted.samples = 4
        bs.add_camera(scene, location=(0, 0, 5), type="ORTHO", ortho_scale=2.0)
        material = _checkered_metal(principled=True)
        material.node_tree.nodes["Principled BSDF"].inputs["Roughness"].default_value = 0.5
        bs.add_mesh(scene, "plane", material, size=4.0)
        background = scene.world.node_tree.nodes["Background"]
        background.inputs["Color"].default_value = (1.0, 1.0, 1.0, 1.0)
        background.inputs["Strength"].default_value = 1.0
        layer = scene.view_layers[0]
        for name in ("diffuse_direct", "glossy_direct", "glossy_color"):
            setattr(layer, f"use_pass_{name}", True)
        passes[engine] = bs.render_passes(scene, tmp_path / f"{engine}.exr")

    def channel(engine: str, name: str, cell) -> np.ndarray:
        rgb = np.stack([passes[engine][f"ViewLayer.{name}.{c}"] for c in "RGB"], axis=-1)
        return rgb[cell].mean(axis=(0, 1))

    for cell in ((slice(4, 12), slice(4, 12)), (slice(4, 12), slice(20, 28))):
        assert channel("WHITTED", "Diffuse Direct", cell) == pytest.approx(np.zeros(3), abs=1e-4)
        np.testing.assert_allclose(channel("WHITTED", "Glossy Direct", cell), 1.0, rtol=0.02)
        np.testing.assert_allclose(
            channel("WHITTED", "Glossy Color", cell),
            channel("CYCLES", "Glossy Color", cell),
            rtol=0.05,
            atol=0.02,
        )


def test_a_textured_metal_mixed_with_a_diffuse_lends_the_diffuse_no_texture(addon):
    """A constant Mix of a Diffuse and a checkered Metallic: the metal's texture is its
    reflectance, so the Diffuse stays plain; the metal takes the texture's mean (noted)."""
    from whitted.engine.sync.materials import material_row

    material = _checkered_metal(principled=False)
    nodes, links = material.node_tree.nodes, material.node_tree.links
    diffuse = nodes.new("ShaderNodeBsdfDiffuse")
    mix = nodes.new("ShaderNodeMixShader")
    links.new(diffuse.outputs[0], mix.inputs[1])
    links.new(nodes["Metallic BSDF"].outputs[0], mix.inputs[2])
    links.new(mix.outputs[0], nodes["Material Output"].inputs["Surface"])
    notes: list[str] = []
    row = material_row(material, notes)
    assert row["texture"] is None and row["glossy_tint_mean"] == (0.0, 0.0, 0.0)
    assert any("mixes a textured metal" in note for note in notes), notes


class _Layout:
    """Records the labels a panel draws (box, column and split all draw into it)."""

    def __init__(self) -> None:
        self.labels: list[str] = []

    def box(self):
        return self

    def column(self, align: bool = False):
        return self

    def split(self, factor: float = 0.5):
        return self

    def label(self, text: str = "", icon: str = "NONE") -> None:
        self.labels.append(text)


def test_the_material_panel_says_a_metals_texture_colours_its_reflection(addon):
    from whitted.ui.material import MATERIAL_PT_whitted

    layout = _Layout()
    MATERIAL_PT_whitted.draw_resolved(layout, _checkered_metal(principled=True))
    assert "Texture x reflection" in layout.labels and "Texture x Kd" not in layout.labels
