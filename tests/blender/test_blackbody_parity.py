"""The Blackbody node colours an emission as in Cycles: folded where its temperature is a
constant, evaluated at each hit where a texture drives it."""

from __future__ import annotations

import blender_support as bs
import bpy
import numpy as np
import pytest


def _glowing_plane(tmp_path, temperature=None):
    """A plane seen head on, glowing with strength 1 in the Blackbody colour of a constant
    ``temperature``, or (None) of 2000 K to 12000 K across the view (a Gradient through a
    Map Range); Whitted's render and Cycles'."""
    scene = bs.new_scene(engine="WHITTED", size=(16, 4) if temperature is None else (4, 4))
    bs.add_camera(scene, location=(0, 0, 5), type="ORTHO", ortho_scale=2.0)
    material = bpy.data.materials.new("glow")
    nodes, links = material.node_tree.nodes, material.node_tree.links
    nodes.remove(nodes["Principled BSDF"])
    emission, body = nodes.new("ShaderNodeEmission"), nodes.new("ShaderNodeBlackbody")
    if temperature is None:
        gradient, ramp = nodes.new("ShaderNodeTexGradient"), nodes.new("ShaderNodeMapRange")
        ramp.inputs["To Min"].default_value, ramp.inputs["To Max"].default_value = 2000, 12000
        ramp.inputs["From Min"].default_value, ramp.inputs["From Max"].default_value = 0.25, 0.75
        links.new(gradient.outputs["Fac"], ramp.inputs["Value"])
        links.new(ramp.outputs["Result"], body.inputs["Temperature"])
    else:
        body.inputs["Temperature"].default_value = temperature
    links.new(body.outputs[0], emission.inputs["Color"])
    links.new(emission.outputs[0], nodes["Material Output"].inputs["Surface"])
    bs.add_mesh(scene, "plane", material, size=4.0)  # beyond the view: no edges
    scene.whitted.samples = 16
    whitted = bs.render(scene, tmp_path / "whitted.exr")["rgba"][..., :3]
    bs.use_cycles(scene, 64)
    return whitted, bs.render(scene, tmp_path / "cycles.exr")["rgba"][..., :3]


@pytest.mark.parametrize("temperature", [2000.0, 3000.0, 4500.0, 6500.0, 9000.0, 12000.0, 20000.0])
def test_a_constant_temperature_glows_in_cycles_blackbody_colour(addon, tmp_path, temperature):
    """Within 2 % of Cycles per channel (0.002 absolute for the faint blue of 2000 K)."""
    whitted, cycles = _glowing_plane(tmp_path, temperature)
    np.testing.assert_allclose(
        whitted.mean(axis=(0, 1)), cycles.mean(axis=(0, 1)), rtol=0.02, atol=0.002
    )


def test_a_temperature_from_a_texture_glows_per_hit_as_in_cycles(addon, tmp_path):
    """2000 K to 12000 K across the view: each column within 3 % of Cycles, or 0.015 for
    the faint blue of the coolest columns, whose pixels each span 600 K."""
    whitted, cycles = _glowing_plane(tmp_path)
    w, c = whitted.mean(axis=0), cycles.mean(axis=0)
    assert np.ptp(c[:, 2]) > 1.0  # from orange to blue-white
    np.testing.assert_allclose(w, c, rtol=0.03, atol=0.015)


@pytest.mark.parametrize("strength", [1.0, 2.5])
def test_a_lights_node_tree_colours_its_light_as_in_cycles(addon, tmp_path, strength):
    """A point light whose node tree emits a 2000 K Blackbody at ``strength`` lights a grey
    floor in that colour and strength: within 3 % of Cycles per channel."""
    scene = bs.new_scene(engine="WHITTED", size=(8, 8))
    bs.add_camera(scene, location=(0, 0, 5), type="ORTHO", ortho_scale=1.0)
    bs.add_mesh(scene, "plane", bs.rough_principled("floor")[0], size=4.0)
    light = bs.add_light(scene, "POINT", (0, 0, 2), energy=100.0, shadow_soft_size=0.0)
    nodes, links = light.data.node_tree.nodes, light.data.node_tree.links
    body = nodes.new("ShaderNodeBlackbody")
    body.inputs["Temperature"].default_value = 2000.0
    emission = nodes["Emission"]
    emission.inputs["Strength"].default_value = strength
    links.new(body.outputs[0], emission.inputs["Color"])
    scene.whitted.samples = 4
    whitted = bs.render(scene, tmp_path / "whitted.exr")["rgba"][..., :3].mean(axis=(0, 1))
    bs.use_cycles(scene, 64)
    cycles = bs.render(scene, tmp_path / "cycles.exr")["rgba"][..., :3].mean(axis=(0, 1))
    np.testing.assert_allclose(whitted, cycles, rtol=0.03, atol=1e-3)
