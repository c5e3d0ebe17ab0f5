"""A world whose Background colour is a graph of textures (a sky's gradient) is read along
each escaped ray's direction as Cycles reads it: unlinked, Generated and Object
coordinates in a world shader are the direction."""

from __future__ import annotations

import math

import blender_support as bs
import numpy as np
import pytest
from test_textured_materials import _both


def _sky_scene(rotation, lens: float):
    """A 32x32 Whitted scene at 4 samples seen from the origin, its world's Background at
    strength 1: (scene, world nodes, world links, the Background node)."""
    scene = bs.new_scene(engine="WHITTED", size=(32, 32))
    bs.add_camera(scene, location=(0, 0, 0), rotation=rotation, lens=lens)
    scene.whitted.samples = 4
    nodes, links = scene.world.node_tree.nodes, scene.world.node_tree.links
    background = nodes["Background"]
    background.inputs["Strength"].default_value = 1.0
    return scene, nodes, links, background


@pytest.mark.parametrize("coordinates", [None, "Generated", "Object"])
def test_a_sky_made_of_a_gradient_and_the_direction_matches_cycles(addon, tmp_path, coordinates):
    """Red: a Gradient Texture; green and blue: the direction's Z and Y."""
    scene, nodes, links, background = _sky_scene(rotation=(math.radians(70), 0, 0), lens=18.0)
    gradient, separate = nodes.new("ShaderNodeTexGradient"), nodes.new("ShaderNodeSeparateXYZ")
    if coordinates is not None:
        direction = nodes.new("ShaderNodeTexCoord").outputs[coordinates]
        links.new(direction, gradient.inputs["Vector"])
        links.new(direction, separate.inputs[0])
    combine = nodes.new("ShaderNodeCombineColor")
    links.new(gradient.outputs["Fac"], combine.inputs["Red"])
    links.new(separate.outputs["Z"], combine.inputs["Green"])
    links.new(separate.outputs["Y"], combine.inputs["Blue"])
    links.new(combine.outputs["Color"], background.inputs["Color"])
    whitted, cycles = _both(scene, tmp_path, cycles_samples=4)
    if coordinates is not None:
        assert cycles[..., 2].std() > 0.05  # the direction shows
    difference = np.abs(whitted - cycles)
    assert difference.mean() < 0.005 and difference.max() < 0.05, (
        f"mean {difference.mean():.4f}, max {difference.max():.4f}"
    )


def test_the_world_graphs_mean_over_all_directions_is_the_ambient(addon):
    """The absolute value of the direction's Z as the sky's grey averages 1/2 over the
    sphere: the ambient light is half the strength."""
    import bpy
    from whitted.engine.sync import sync_scene

    scene = bs.new_scene(engine="WHITTED", size=(8, 8))
    bs.add_camera(scene)
    nodes, links = scene.world.node_tree.nodes, scene.world.node_tree.links
    background = nodes["Background"]
    background.inputs["Strength"].default_value = 1.0
    separate, absolute = nodes.new("ShaderNodeSeparateXYZ"), nodes.new("ShaderNodeMath")
    absolute.operation = "ABSOLUTE"
    links.new(nodes.new("ShaderNodeTexCoord").outputs["Generated"], separate.inputs[0])
    links.new(separate.outputs["Z"], absolute.inputs[0])
    links.new(absolute.outputs["Value"], background.inputs["Color"])
    traced, _ = sync_scene(bpy.context.evaluated_depsgraph_get())
    ambient = np.asarray(traced.world.ambient) / scene.whitted.ambient_factor
    assert ambient == pytest.approx(np.full(3, 0.5), abs=0.01)


@pytest.mark.parametrize("projection", ["FLAT", "SPHERE", "BOX"])
def test_an_image_texture_in_the_world_is_read_with_its_projection(addon, tmp_path, projection):
    """An Image Texture (not an Environment Texture) on the Background: its point is the
    direction through its projection (Box by the normal facing the ray), as in Cycles; it
    used to be read as an equirectangular map."""
    scene, nodes, links, background = _sky_scene(rotation=(math.radians(70), 0, 0.4), lens=14.0)
    image = bs.block_image(seed=3)
    texture = nodes.new("ShaderNodeTexImage")
    texture.image, texture.projection, texture.interpolation = image, projection, "Closest"
    links.new(nodes.new("ShaderNodeTexCoord").outputs["Generated"], texture.inputs["Vector"])
    links.new(texture.outputs["Color"], background.inputs["Color"])
    whitted, cycles = _both(scene, tmp_path, cycles_samples=4)
    assert cycles.std() > 0.05  # the image shows
    assert np.abs(whitted - cycles).mean() < 0.02
