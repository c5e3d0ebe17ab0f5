"""Bump nodes bend the shading normal by a height texture as Cycles' Bump node does."""

from __future__ import annotations

import math

import blender_support as bs
import bpy
import numpy as np
import pytest
from test_textured_materials import _write_png

SIZE = 48


def _bumpy(tmp_path, strength: float, distance: float, invert: bool, normal_map: bool = False):
    """A grey Lambert material whose Normal comes from a Bump node fed by a Non-Color PNG
    of waves along u (Linear), optionally after a flat-ish Normal Map."""
    u = (np.arange(64) + 0.5) / 64
    height = 0.5 + 0.5 * np.sin(2 * np.pi * 2 * u)[None, :].repeat(8, axis=0)
    rgba = np.concatenate(
        [np.round(height[..., None].repeat(3, -1) * 255), np.full((8, 64, 1), 255)], -1
    )
    _write_png(tmp_path / "waves.png", rgba)
    material = bpy.data.materials.new("bumpy")
    nodes, links = material.node_tree.nodes, material.node_tree.links
    shader = nodes["Principled BSDF"]
    shader.inputs["Roughness"].default_value = 1.0
    shader.inputs["Specular IOR Level"].default_value = 0.0
    image = nodes.new("ShaderNodeTexImage")
    image.image = bpy.data.images.load(str(tmp_path / "waves.png"))
    image.image.colorspace_settings.name = "Non-Color"
    bump = nodes.new("ShaderNodeBump")
    bump.inputs["Strength"].default_value, bump.inputs["Distance"].default_value = (
        strength,
        distance,
    )
    bump.invert = invert
    links.new(image.outputs["Color"], bump.inputs["Height"])
    links.new(bump.outputs["Normal"], shader.inputs["Normal"])
    if normal_map:
        tilt = nodes.new("ShaderNodeNormalMap")
        tilt.inputs["Color"].default_value = (0.5, 0.6, 0.9, 1.0)
        links.new(tilt.outputs["Normal"], bump.inputs["Normal"])
    return material


@pytest.mark.parametrize(
    "strength, distance, invert",
    [(1.0, 0.2, False), (1.0, 0.2, True), (0.5, 0.4, False)],
)
def test_a_bump_map_shades_as_in_cycles(addon, tmp_path, strength, distance, invert):
    """A sun 40 degrees off the view across the waves: the lit and dark slopes agree with
    Cycles within 2 % (median) and 5 % (90 % of pixels)."""
    scene = bs.new_scene(engine="WHITTED", size=(SIZE, SIZE))
    bs.add_camera(scene, location=(0, 0, 5), type="ORTHO", ortho_scale=4.0)
    sun = bs.add_light(scene, "SUN", (0, 0, 5), energy=3.0, angle=0.0)
    sun.rotation_euler = (0.0, math.radians(40.0), 0.0)
    bs.add_mesh(scene, "plane", _bumpy(tmp_path, strength, distance, invert), size=4.0)
    scene.whitted.samples = 16
    bs.use_box_filter(scene)
    whitted = bs.render(scene, tmp_path / "whitted.exr")["rgba"][..., 0]
    bs.use_cycles(scene, 64)
    cycles = bs.render(scene, tmp_path / "cycles.exr")["rgba"][..., 0]
    assert np.ptp(cycles) > 0.2 * cycles.mean()  # the waves show
    error = np.abs(whitted - cycles) / np.maximum(cycles, 1e-3)
    assert np.median(error) < 0.02 and np.quantile(error, 0.9) < 0.05, (
        np.median(error),
        np.quantile(error, 0.9),
    )


def test_a_bump_reads_as_a_height_texture_with_its_settings(addon, tmp_path):
    from whitted.engine.sync.materials import MaterialTable

    table = MaterialTable([])
    row = table.rows[table.row_of(_bumpy(tmp_path, 0.7, 0.2, True, normal_map=True))]
    assert row["bump_texture"] >= 0 and row["normal_texture"] == -1  # the map has no image
    assert (row["bump_strength"], row["bump_distance"]) == pytest.approx((0.7, -0.2))
