"""Holdout objects, holdout collections and the Holdout shader, against Cycles 5.3."""

from __future__ import annotations

import blender_support as bs
import numpy as np
import pytest

KINDS = ("object", "collection", "shader", "half_shader")


def held_out_cube(engine: str, kind: str, transparent: bool):
    """A lit floor and a cube held out one way or another, before a blue world."""
    import bpy

    scene = bs.new_scene(engine, (32, 16))
    if engine == "CYCLES":
        bs.use_cycles(scene, 64)
    scene.render.film_transparent = transparent
    background = scene.world.node_tree.nodes["Background"]
    background.inputs["Color"].default_value = (0.2, 0.4, 0.6, 1.0)
    background.inputs["Strength"].default_value = 1.0
    bs.add_camera(scene, location=(0, 0, 10), type="ORTHO", ortho_scale=8.0)
    bs.add_mesh(scene, "plane", bs.principled("floor"), size=6.0, location=(2.5, 0, 0))
    bs.add_light(scene, "SUN", (0, 0, 5), energy=2.0)
    material = bs.principled("cube")
    tree = material.node_tree
    if kind in ("shader", "half_shader"):
        holdout = tree.nodes.new("ShaderNodeHoldout")
        surface = tree.nodes["Material Output"].inputs["Surface"]
        if kind == "shader":
            tree.links.new(holdout.outputs[0], surface)
        else:
            mix = tree.nodes.new("ShaderNodeMixShader")
            mix.inputs[0].default_value = 0.5
            tree.links.new(tree.nodes["Principled BSDF"].outputs[0], mix.inputs[1])
            tree.links.new(holdout.outputs[0], mix.inputs[2])
            tree.links.new(mix.outputs[0], surface)
    cube = bs.add_mesh(scene, "cube", material, size=2.0, location=(-2, 0, 1))
    if kind == "object":
        cube.is_holdout = True
    if kind == "collection":
        held = bpy.data.collections.new("held")
        scene.collection.children.link(held)
        scene.collection.objects.unlink(cube)
        held.objects.link(cube)
        scene.view_layers[0].layer_collection.children["held"].holdout = True
    return scene


@pytest.mark.parametrize("transparent", [False, True], ids=["opaque_film", "transparent_film"])
@pytest.mark.parametrize("kind", KINDS)
def test_a_held_out_cube_clears_the_film_as_in_cycles(addon, tmp_path, kind, transparent):
    ours = bs.render(held_out_cube("WHITTED", kind, transparent), tmp_path / "w.exr")["rgba"]
    theirs = bs.render(held_out_cube("CYCLES", kind, transparent), tmp_path / "c.exr")["rgba"]
    cube = (slice(6, 10), slice(6, 10))  # its top, away from the outline
    expected_alpha = 0.5 if kind == "half_shader" else 0.0
    np.testing.assert_allclose(ours[cube][..., 3], expected_alpha, atol=1e-6)
    np.testing.assert_allclose(theirs[cube][..., 3], expected_alpha, atol=1e-6)
    np.testing.assert_allclose(ours[cube][..., :3], theirs[cube][..., :3], rtol=0.05, atol=1e-3)
    world = (slice(0, 2), slice(0, 4))  # the world's corner
    np.testing.assert_allclose(ours[world], theirs[world], atol=1e-3)
