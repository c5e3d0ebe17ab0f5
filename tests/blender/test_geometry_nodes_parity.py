"""Shader nodes that read the hit itself (the Geometry node's Position, Normal, True Normal,
Incoming and Backfacing, the Layer Weight and Fresnel nodes) evaluated as Cycles evaluates
them, on a smooth sphere seen in perspective and on a plane seen from both sides."""

from __future__ import annotations

import math

import blender_support as bs
import bpy
import numpy as np
import pytest
from test_textured_materials import _both

SIZE = 64


def _sphere_scene(build):
    """A smooth UV sphere filling a perspective view, lit by a sun from the camera's side;
    its Base Color made by ``build(nodes, links) -> colour socket``."""
    scene = bs.new_scene(engine="WHITTED", size=(SIZE, SIZE))
    bs.add_camera(scene, location=(0, -6, 0), rotation=(math.pi / 2, 0, 0), lens=50.0)
    bs.add_light(scene, "SUN", (0, -5, 3), energy=3.0, angle=0.0).rotation_euler = (
        math.radians(60),
        0,
        0,
    )
    scene.whitted.samples = 16
    material, nodes, links, shader = bs.rough_principled("hit nodes")
    links.new(build(nodes, links), shader.inputs["Base Color"])
    ball = bs.add_mesh(scene, "uv_sphere", material, radius=1.2, segments=96, ring_count=48)
    bpy.ops.object.shade_smooth()
    return scene, ball


def _agree_inside(whitted, cycles, mean: float = 0.01, worst: float = 0.06):
    """Whitted within ``mean`` of Cycles on average, ``worst`` at every pixel, away from
    the silhouette (pixels whose neighbours all see the ball)."""
    on = cycles.sum(axis=2) > 1e-4
    inside = on.copy()
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            inside &= np.roll(on, (dy, dx), axis=(0, 1))
    assert inside.sum() > 0.2 * inside.size
    difference = np.abs(whitted - cycles)[inside]
    assert cycles[inside].std() > 0.02  # the node shows
    assert difference.mean() < mean and difference.max() < worst, (
        f"mean {difference.mean():.4f}, max {difference.max():.4f}"
    )


def _two_colours(nodes, links, factor):
    mix = nodes.new("ShaderNodeMixRGB")
    mix.inputs["Color1"].default_value = (0.9, 0.5, 0.1, 1.0)
    mix.inputs["Color2"].default_value = (0.1, 0.3, 0.9, 1.0)
    links.new(factor, mix.inputs["Fac"])
    return mix.outputs["Color"]


@pytest.mark.parametrize("output", ["Fresnel", "Facing"])
@pytest.mark.parametrize("blend", [0.2, 0.5, 0.8])
def test_layer_weight_matches_cycles(addon, tmp_path, output, blend):
    def build(nodes, links):
        weight = nodes.new("ShaderNodeLayerWeight")
        weight.inputs["Blend"].default_value = blend
        return _two_colours(nodes, links, weight.outputs[output])

    scene, _ = _sphere_scene(build)
    _agree_inside(*_both(scene, tmp_path))


@pytest.mark.parametrize("ior", [1.1, 1.45, 3.0])
def test_fresnel_matches_cycles(addon, tmp_path, ior):
    def build(nodes, links):
        fresnel = nodes.new("ShaderNodeFresnel")
        fresnel.inputs["IOR"].default_value = ior
        return _two_colours(nodes, links, fresnel.outputs["Fac"])

    scene, _ = _sphere_scene(build)
    _agree_inside(*_both(scene, tmp_path))


@pytest.mark.parametrize("output", ["Normal", "True Normal", "Incoming", "Position"])
def test_geometry_outputs_shown_as_colours_match_cycles(addon, tmp_path, output):
    """Each output through Vector Math Absolute (colours stay positive) as the colour."""

    def build(nodes, links):
        absolute = nodes.new("ShaderNodeVectorMath")
        absolute.operation = "ABSOLUTE"
        links.new(nodes.new("ShaderNodeNewGeometry").outputs[output], absolute.inputs[0])
        return absolute.outputs["Vector"]

    scene, _ = _sphere_scene(build)
    worst = 0.2 if output == "True Normal" else 0.06  # facets against Cycles' jitter
    _agree_inside(*_both(scene, tmp_path), worst=worst)


def test_snow_on_top_from_the_normal_matches_cycles(addon, tmp_path):
    """The classic set-up: the normal's Z through a Color Ramp mixes rock and snow."""

    def build(nodes, links):
        separate = nodes.new("ShaderNodeSeparateXYZ")
        links.new(nodes.new("ShaderNodeNewGeometry").outputs["Normal"], separate.inputs[0])
        ramp = nodes.new("ShaderNodeValToRGB")
        ramp.color_ramp.elements[0].position = 0.3
        ramp.color_ramp.elements[1].position = 0.6
        links.new(separate.outputs["Z"], ramp.inputs["Fac"])
        return _two_colours(nodes, links, ramp.outputs["Color"])

    scene, _ = _sphere_scene(build)
    _agree_inside(*_both(scene, tmp_path), worst=0.1)


def test_backfacing_tells_the_two_sides_of_a_plane_apart_as_in_cycles(addon, tmp_path):
    """Two planes side by side, the right one turned over: Backfacing picks its colour."""
    scene = bs.new_scene(engine="WHITTED", size=(SIZE, SIZE // 2))
    bs.add_camera(scene, location=(0, 0, 5), type="ORTHO", ortho_scale=4.4)
    bs.add_light(scene, "SUN", (0, 0, 5), energy=3.0, angle=0.0)
    scene.whitted.samples = 16
    material, nodes, links, shader = bs.rough_principled("two sides")
    back = nodes.new("ShaderNodeNewGeometry").outputs["Backfacing"]
    links.new(_two_colours(nodes, links, back), shader.inputs["Base Color"])
    bs.add_mesh(scene, "plane", material, size=2.0, location=(-1.1, 0, 0))
    bs.add_mesh(scene, "plane", material, size=2.0, location=(1.1, 0, 0), rotation=(math.pi, 0, 0))
    whitted, cycles = _both(scene, tmp_path)
    left, right = (slice(4, SIZE // 2 - 4), slice(SIZE // 2 + 4, SIZE - 4))
    rows = slice(8, SIZE // 2 - 8)
    for half in (left, right):
        np.testing.assert_allclose(
            whitted[rows, half].mean(axis=(0, 1)), cycles[rows, half].mean(axis=(0, 1)), rtol=0.03
        )
    assert abs(cycles[rows, left, 2].mean() - cycles[rows, right, 2].mean()) > 0.05


def test_a_cut_out_reading_the_view_casts_the_shadow_cycles_casts(addon, tmp_path):
    """A coarse smooth ball hidden from the camera, cut out by Layer Weight Facing: shadow
    rays read the mask at the ball's smooth normals (not its facets) and their own view."""
    scene = bs.new_scene(engine="WHITTED", size=(SIZE, SIZE))
    bs.add_camera(scene, location=(0, 0, 10), type="ORTHO", ortho_scale=3.0)
    bs.add_light(scene, "SUN", (0, 0, 5), energy=3.0, angle=0.0)
    scene.whitted.samples = 16
    floor = bs.principled("floor", Roughness=1.0, Specular_IOR_Level=0.0)
    bs.add_mesh(scene, "plane", floor, size=10)
    material = bpy.data.materials.new("facing mask")
    nodes, links = material.node_tree.nodes, material.node_tree.links
    weight = nodes.new("ShaderNodeLayerWeight")
    mix = nodes.new("ShaderNodeMixShader")
    links.new(weight.outputs["Facing"], mix.inputs["Fac"])
    links.new(nodes.new("ShaderNodeBsdfTransparent").outputs[0], mix.inputs[1])
    links.new(nodes["Principled BSDF"].outputs[0], mix.inputs[2])
    links.new(mix.outputs[0], nodes["Material Output"].inputs["Surface"])
    ball = bs.add_mesh(
        scene, "uv_sphere", material, radius=1.0, location=(0, 0, 2), segments=12, ring_count=6
    )
    bpy.ops.object.shade_smooth()
    ball.visible_camera = False
    whitted, cycles = _both(scene, tmp_path, 64)
    shadow = cycles[..., 0] < cycles[..., 0].max() * 0.98
    assert shadow.sum() > 0.2 * shadow.size
    difference = np.abs(whitted - cycles)[shadow]
    assert difference.mean() < 0.015, f"mean {difference.mean():.4f}"


def test_a_rim_glow_shows_as_in_cycles(addon, tmp_path):
    """Layer Weight Facing as the emission colour of a ball: it glows at its rim (the
    emission's mean is taken over a ball seen from afar, not face-on, so it is kept)."""

    def build(nodes, links):
        weight = nodes.new("ShaderNodeLayerWeight")
        weight.inputs["Blend"].default_value = 0.4
        shader = nodes["Principled BSDF"]
        shader.inputs["Base Color"].default_value = (0.0, 0.0, 0.0, 1.0)
        shader.inputs["Emission Strength"].default_value = 2.0
        links.new(weight.outputs["Facing"], shader.inputs["Emission Color"])
        black = nodes.new("ShaderNodeRGB").outputs[0]
        black.default_value = (0.0, 0.0, 0.0, 1.0)
        return black

    scene, _ = _sphere_scene(build)
    for light in (obj for obj in scene.objects if obj.type == "LIGHT"):
        light.data.energy = 0.0
    _agree_inside(*_both(scene, tmp_path))


def test_a_layer_weight_on_a_bumped_normal_reads_the_shading_normal_with_a_note(addon, tmp_path):
    """A Bump node on the Layer Weight's Normal is read as the shading normal before bumps
    (noted): with no height, the same image as Cycles."""
    from whitted.engine.sync.materials import material_row

    def build(nodes, links):
        weight = nodes.new("ShaderNodeLayerWeight")
        weight.inputs["Blend"].default_value = 0.3
        links.new(nodes.new("ShaderNodeBump").outputs["Normal"], weight.inputs["Normal"])
        return _two_colours(nodes, links, weight.outputs["Facing"])

    scene, ball = _sphere_scene(build)
    notes: list[str] = []
    material_row(ball.active_material, notes)
    assert any("shading normal before bumps" in note for note in notes)
    _agree_inside(*_both(scene, tmp_path))
