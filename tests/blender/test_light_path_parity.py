"""The Light Path node's flags at hits, as Cycles sets them: the two classic tricks, a lamp
panel the camera does not see (Is Camera Ray) and a glass ball that casts no shadow (Is
Shadow Ray), render as in Cycles."""

from __future__ import annotations

import math

import blender_support as bs
import bpy
import numpy as np
import pytest
from test_textured_materials import _both

SIZE = 48


def _mix_by_light_path(name: str, output: str, first, second):
    """A material mixing the shaders ``first(nodes)`` and ``second(nodes)`` by the Light
    Path node's ``output``."""
    material = bpy.data.materials.new(name)
    nodes, links = material.node_tree.nodes, material.node_tree.links
    nodes.remove(nodes["Principled BSDF"])
    mix = nodes.new("ShaderNodeMixShader")
    links.new(nodes.new("ShaderNodeLightPath").outputs[output], mix.inputs["Fac"])
    links.new(first(nodes).outputs[0], mix.inputs[1])
    links.new(second(nodes).outputs[0], mix.inputs[2])
    links.new(mix.outputs[0], nodes["Material Output"].inputs["Surface"])
    return material


def _floor(scene):
    floor = bs.principled("floor", Roughness=1.0, Specular_IOR_Level=0.0)
    bs.add_mesh(scene, "plane", floor, size=10.0)


def test_a_glowing_panel_the_camera_does_not_see_lights_the_floor_as_in_cycles(addon, tmp_path):
    """Mix(Emission, Transparent) by Is Camera Ray above the floor: the camera looks
    through the panel at the lit floor."""

    def glow(nodes):
        node = nodes.new("ShaderNodeEmission")
        node.inputs["Strength"].default_value = 4.0
        return node

    scene = bs.new_scene(engine="WHITTED", size=(SIZE, SIZE))
    bs.add_camera(scene, location=(0, -6, 4), rotation=(math.radians(55), 0, 0), lens=35.0)
    scene.whitted.samples = 16
    _floor(scene)
    panel = _mix_by_light_path(
        "invisible lamp",
        "Is Camera Ray",
        glow,
        lambda nodes: nodes.new("ShaderNodeBsdfTransparent"),
    )
    bs.add_mesh(scene, "plane", panel, size=1.5, location=(0, 0, 1.5), rotation=(math.pi, 0, 0))
    whitted, cycles = _both(scene, tmp_path, cycles_samples=256)
    assert cycles.max() < 2.0  # the panel itself (4) is not seen
    assert whitted.max() < 2.0
    np.testing.assert_allclose(whitted.mean(), cycles.mean(), rtol=0.1)


def test_a_glass_ball_mixed_with_transparent_for_shadow_rays_casts_no_shadow(addon, tmp_path):
    """Mix(Glass, Transparent) by Is Shadow Ray: shadow rays pass the ball, so the floor
    around and under it is lit as if the ball were not there."""
    scene = bs.new_scene(engine="WHITTED", size=(SIZE, SIZE))
    bs.add_camera(scene, location=(0, 0, 8), type="ORTHO", ortho_scale=6.0)
    sun = bs.add_light(scene, "SUN", (0, 0, 5), energy=3.0, angle=0.0)
    sun.rotation_euler = (math.radians(40), 0, 0)
    scene.whitted.samples = 16
    _floor(scene)
    ball = _mix_by_light_path(
        "no shadow",
        "Is Shadow Ray",
        lambda nodes: nodes.new("ShaderNodeBsdfGlass"),
        lambda nodes: nodes.new("ShaderNodeBsdfTransparent"),
    )
    sphere = bs.add_mesh(scene, "uv_sphere", ball, radius=1.0, location=(0, 0, 1.2))
    whitted, cycles = _both(scene, tmp_path, cycles_samples=64)
    sphere.data.materials[0] = bs.principled("opaque", Roughness=1.0)
    bs.use_box_filter(scene)
    scene.render.engine = "WHITTED"
    opaque = bs.render(scene, tmp_path / "opaque.exr")["rgba"][..., :3]
    lit = opaque[:4, :4].mean(axis=(0, 1))
    y, x = np.mgrid[:SIZE, :SIZE]
    outside_ball = np.hypot(y - SIZE / 2 + 0.5, x - SIZE / 2 + 0.5) > SIZE / 6 + 2
    shadow = (opaque.mean(axis=2) < 0.5 * lit.mean()) & outside_ball
    assert shadow.sum() > 20  # an opaque ball's shadow shows beside it
    np.testing.assert_allclose(whitted[shadow].mean(axis=0), lit, rtol=0.02)
    np.testing.assert_allclose(cycles[shadow].mean(axis=0), lit, rtol=0.05)


def _glowing_by(output: str):
    """A material glowing with the Light Path node's ``output`` as its colour."""
    material = bpy.data.materials.new(f"glow by {output}")
    nodes, links = material.node_tree.nodes, material.node_tree.links
    nodes.remove(nodes["Principled BSDF"])
    glow = nodes.new("ShaderNodeEmission")
    links.new(nodes.new("ShaderNodeLightPath").outputs[output], glow.inputs["Color"])
    links.new(glow.outputs[0], nodes["Material Output"].inputs["Surface"])
    return material


@pytest.mark.parametrize("behind_a_cut_out", [False, True])
@pytest.mark.parametrize("output", ["Is Camera Ray", "Is Transmission Ray", "Ray Depth"])
def test_a_glow_coloured_by_the_light_path_shows_as_in_cycles(
    addon, tmp_path, output, behind_a_cut_out
):
    """Seen by the camera, also through a Transparent BSDF (rays passing it keep their
    kind and count no bounce, as in Cycles)."""
    scene = bs.new_scene(engine="WHITTED", size=(8, 8))
    bs.add_camera(scene, location=(0, 0, 5), type="ORTHO", ortho_scale=1.0)
    scene.whitted.samples = 1
    bs.add_mesh(scene, "plane", _glowing_by(output), size=10.0)
    if behind_a_cut_out:
        clear = bpy.data.materials.new("clear")
        nodes, links = clear.node_tree.nodes, clear.node_tree.links
        nodes.remove(nodes["Principled BSDF"])
        shader = nodes.new("ShaderNodeBsdfTransparent").outputs[0]
        links.new(shader, nodes["Material Output"].inputs["Surface"])
        bs.add_mesh(scene, "plane", clear, size=10.0, location=(0, 0, 2))
    whitted, cycles = _both(scene, tmp_path, cycles_samples=4)
    np.testing.assert_allclose(whitted.mean(axis=(0, 1)), cycles.mean(axis=(0, 1)), atol=1e-3)
