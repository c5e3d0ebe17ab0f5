"""The ambient term follows the surface's normal under a world that varies with direction,
as Cycles' world light does: surfaces facing a bright sky take its light, surfaces facing a
dark ground take the ground's (engine.tracer.irradiance)."""

from __future__ import annotations

import math

import blender_support as bs
import bpy
import numpy as np
import pytest
from mathutils import Vector

UP, DOWN = 1.0, 0.1  # the world's radiance above and below the horizon


def _two_tone_world(scene) -> None:
    """An Environment Texture of radiance UP above the horizon and DOWN below (a float
    image made in Blender, 64 x 32)."""
    image = bpy.data.images.new("two tone", 64, 32, float_buffer=True)
    rows = np.where(np.arange(32) < 16, DOWN, UP)  # row 0 at the bottom
    pixels = np.ones((32, 64, 4), np.float32)
    pixels[..., :3] = rows[:, None, None]
    image.pixels.foreach_set(pixels.ravel())
    nodes, links = scene.world.node_tree.nodes, scene.world.node_tree.links
    background = nodes["Background"]
    background.inputs["Strength"].default_value = 1.0
    environment = nodes.new("ShaderNodeTexEnvironment")
    environment.image = image
    links.new(environment.outputs["Color"], background.inputs["Color"])


@pytest.mark.parametrize(
    ("facing", "expected"),
    [("up", UP), ("down", DOWN), ("sideways", 0.5 * (UP + DOWN))],
)
def test_a_surface_takes_the_world_light_of_the_side_it_faces(addon, tmp_path, facing, expected):
    """A grey Principled plane seen head on, lit only by the two-tone world: within 4 % of
    Cycles' (Base Color 0.8 x the hemisphere's mean radiance: 0.8, 0.08 and 0.44)."""
    scene = bs.new_scene(engine="WHITTED", size=(8, 8))
    _two_tone_world(scene)
    rotation = {"up": (0, 0, 0), "down": (math.pi, 0, 0), "sideways": (math.pi / 2, 0, 0)}
    grey = bs.principled("grey", Base_Color=(0.8, 0.8, 0.8, 1.0), Roughness=1.0)
    plane = bs.add_mesh(scene, "plane", grey, size=4.0)
    plane.rotation_euler = rotation[facing]
    normal = np.array(plane.rotation_euler.to_matrix() @ Vector((0.0, 0.0, 1.0)))
    camera = bs.add_camera(scene, location=tuple(3.0 * normal), type="ORTHO", ortho_scale=1.0)
    bs.look_at(camera)
    scene.whitted.samples = 4
    whitted = bs.render(scene, tmp_path / "whitted.exr")["rgba"][..., :3].mean(axis=(0, 1))
    bs.use_cycles(scene, 256)
    cycles = bs.render(scene, tmp_path / "cycles.exr")["rgba"][..., :3].mean(axis=(0, 1))
    np.testing.assert_allclose(cycles, 0.8 * expected, rtol=0.04)  # the set-up's closed form
    np.testing.assert_allclose(whitted, cycles, rtol=0.04)
