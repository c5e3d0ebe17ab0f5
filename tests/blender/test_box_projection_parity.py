"""An Image Texture's Box projection renders as in Cycles: each face of an object takes the
image along one of the object's axes, blended across edges by Projection Blend, mirrored
where Cycles mirrors it, also seen from inside (the normal turned to the viewer)."""

from __future__ import annotations

import blender_support as bs
import bpy
import numpy as np
import pytest


def _boxed(blend: float, coordinates: str) -> bpy.types.Material:
    """An emission of a 4x4 block image, Box projected by ``coordinates``."""
    material = bpy.data.materials.new(f"box {blend} {coordinates}")
    nodes, links = material.node_tree.nodes, material.node_tree.links
    nodes.remove(nodes["Principled BSDF"])
    image = bpy.data.images.get("blocks") or bs.block_image()
    texture = nodes.new("ShaderNodeTexImage")
    texture.image, texture.projection, texture.projection_blend = image, "BOX", blend
    texture.interpolation = "Closest"
    mapping = nodes.new("ShaderNodeMapping")  # off the texels' edges: no ties in rounding
    mapping.inputs["Location"].default_value = (0.33, 0.11, 0.27)
    links.new(nodes.new("ShaderNodeTexCoord").outputs[coordinates], mapping.inputs["Vector"])
    links.new(mapping.outputs["Vector"], texture.inputs["Vector"])
    emission = nodes.new("ShaderNodeEmission")
    links.new(texture.outputs["Color"], emission.inputs["Color"])
    links.new(emission.outputs[0], nodes["Material Output"].inputs["Surface"])
    return material


def _scene(engine: str, inside: bool):
    scene = bs.engine_scene(engine, (96, 72), cycles_samples=16, whitted_samples=16)
    if inside:  # the camera in a room: every face seen from its back
        bs.add_camera(scene, location=(0.5, -1.0, 0.3), rotation=(np.radians(75), 0, 0.6))
    else:
        camera = bs.add_camera(scene, location=(4.0, -5.0, 3.5))
        bs.look_at(camera)
    return scene


CASES = {
    "cube, blend 0, generated": ("cube", 0.0, "Generated", False),
    "sphere, blend 0.4, object": ("uv_sphere", 0.4, "Object", False),
    "turned and stretched cube, blend 0.2, object": ("cube", 0.2, "Object", False),
    "smooth cube, blend 0.5, object": ("cube", 0.5, "Object", False),
    "inside a room, blend 0, generated": ("cube", 0.0, "Generated", True),
}


@pytest.mark.parametrize("case", list(CASES))
def test_a_box_projected_image_renders_as_in_cycles(addon, tmp_path, case):
    """Over the object's pixels the mean difference from Cycles is below 0.02 and 85 % of
    the pixels are within 0.05 (the rest are the image's block edges, anti-aliased by each
    engine's own samples; measured 0.001 to 0.011 and 89 to 99 %). Reading one axis
    mirrored gives 0.10 to 0.23 and 26 to 50 %."""
    primitive, blend, coordinates, inside = CASES[case]
    out = []
    for engine in ("WHITTED", "CYCLES"):
        scene = _scene(engine, inside)
        obj = bs.add_mesh(scene, primitive, _boxed(blend, coordinates))
        if primitive == "uv_sphere" or case.startswith("smooth"):
            bpy.ops.object.shade_smooth()  # a smooth cube's corner normals blend the faces
        if case.startswith("turned"):
            obj.rotation_euler, obj.scale = (0.3, -0.2, 0.7), (1.5, 0.7, 1.0)
        if inside:
            obj.scale = (3.0, 3.0, 3.0)
        out.append(bs.render(scene, tmp_path / f"{engine}.exr")["rgba"][..., :3])
    whitted, cycles = out
    seen = cycles.max(axis=2) > 0.0
    difference = np.abs(whitted - cycles)[seen]
    assert seen.mean() > 0.1
    assert difference.mean() < 0.02
    assert (difference.max(axis=1) < 0.05).mean() > 0.85
