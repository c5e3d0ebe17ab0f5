"""A Mix Shader whose factor is a texture mixes its two shaders at each hit as Cycles does:
two diffuse colours by a checker, a mirror and a diffuse by a checker under a coloured
world, a diffuse and an emission by a ball's Layer Weight; the light its surface sends to
others uses the factor's mean."""

from __future__ import annotations

import blender_support as bs
import bpy
import numpy as np
from test_geometry_nodes_parity import _agree_inside, _sphere_scene
from test_textured_materials import _agree_away_from_edges, _both

SIZE = 48


def _floor_scene(world=(0.0, 0.0, 0.0)):
    """A 4 m floor seen from above, lit by a sun 30 degrees off the view (a mirror's
    view never lines up with a lamp without size)."""
    scene = bs.new_scene(engine="WHITTED", size=(SIZE, SIZE))
    bs.add_camera(scene, location=(0, 0, 5), type="ORTHO", ortho_scale=4.0)
    sun = bs.add_light(scene, "SUN", (0, 0, 5), energy=3.0, angle=0.0)
    sun.rotation_euler = (np.radians(30.0), 0.0, 0.0)
    background = scene.world.node_tree.nodes["Background"]
    background.inputs["Color"].default_value = (*world, 1.0)
    background.inputs["Strength"].default_value = 1.0 if any(world) else 0.0
    scene.whitted.samples = 16
    return scene


def _mix_material(first, second, factor_node, output: str = "Fac"):
    """A material mixing shader nodes ``first`` and ``second`` (made by callables on the
    node tree) by ``factor_node``'s output."""
    material = bpy.data.materials.new("per-hit mix")
    nodes, links = material.node_tree.nodes, material.node_tree.links
    nodes.remove(nodes["Principled BSDF"])
    mix = nodes.new("ShaderNodeMixShader")
    links.new(first(nodes).outputs[0], mix.inputs[1])
    links.new(second(nodes).outputs[0], mix.inputs[2])
    links.new(factor_node(nodes).outputs[output], mix.inputs["Fac"])
    links.new(mix.outputs[0], nodes["Material Output"].inputs["Surface"])
    return material


def _diffuse(color):
    def make(nodes):
        node = nodes.new("ShaderNodeBsdfDiffuse")
        node.inputs["Color"].default_value = (*color, 1.0)
        return node

    return make


def _checker(nodes):
    checker = nodes.new("ShaderNodeTexChecker")
    checker.inputs["Scale"].default_value = 3.0
    return checker


def test_two_diffuse_shaders_mixed_by_a_checker_match_cycles(addon, tmp_path):
    scene = _floor_scene()
    material = _mix_material(_diffuse((0.8, 0.1, 0.1)), _diffuse((0.1, 0.2, 0.9)), _checker)
    from whitted.engine.sync.materials import material_row
    from whitted.ui.material import TEXTURE_LABELS, texture_label

    notes: list[str] = []
    row = material_row(material, notes)
    assert row["mix"] is not None and notes == []
    assert ("mix_texture", "Shader Mix") in TEXTURE_LABELS  # what the material panel lists
    assert texture_label(row["mix_texture"].texture).startswith("Checker Texture")
    bs.add_mesh(scene, "plane", material, size=4.0)
    whitted, cycles = _both(scene, tmp_path)
    assert len(np.unique(np.round(cycles[..., 2], 2))) >= 2
    _agree_away_from_edges(whitted, cycles)


def test_a_mirror_and_a_diffuse_mixed_by_a_checker_match_cycles(addon, tmp_path):
    """The mirror cells show the world's colour, the others the sun-lit diffuse."""

    def mirror(nodes):
        glossy = nodes.new("ShaderNodeBsdfGlossy")
        glossy.inputs["Roughness"].default_value = 0.0
        return glossy

    scene = _floor_scene(world=(0.2, 0.3, 0.4))
    material = _mix_material(_diffuse((0.8, 0.6, 0.1)), mirror, _checker)
    bs.add_mesh(scene, "plane", material, size=4.0)
    whitted, cycles = _both(scene, tmp_path)
    _agree_away_from_edges(whitted, cycles)


def test_a_diffuse_ball_glowing_at_its_rim_by_layer_weight_matches_cycles(addon, tmp_path):
    def emission(nodes):
        glow = nodes.new("ShaderNodeEmission")
        glow.inputs["Color"].default_value = (0.2, 0.5, 1.0, 1.0)
        glow.inputs["Strength"].default_value = 2.0
        return glow

    def weight(nodes):
        node = nodes.new("ShaderNodeLayerWeight")
        node.inputs["Blend"].default_value = 0.4
        return node

    scene, ball = _sphere_scene(lambda nodes, links: nodes.new("ShaderNodeRGB").outputs[0])
    ball.data.materials[0] = _mix_material(_diffuse((0.8, 0.3, 0.1)), emission, weight, "Facing")
    _agree_inside(*_both(scene, tmp_path), worst=0.1)  # 5 % of the glow at its brightest
