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


def _sunny_map(scene) -> None:
    """An Environment Texture of a 0.5 sky, a 0.1 ground and a 4 x 4 texel sun of radiance
    3000 about 45 degrees up (128 x 64, a float image made in Blender)."""
    pixels = np.ones((64, 128, 4), np.float32)
    pixels[..., :3] = np.where(np.arange(64) < 32, 0.1, 0.5)[:, None, None]
    pixels[46:50, 30:34, :3] = 3000.0
    image = bpy.data.images.new("sunny", 128, 64, float_buffer=True)
    image.pixels.foreach_set(pixels.ravel())
    nodes, links = scene.world.node_tree.nodes, scene.world.node_tree.links
    nodes["Background"].inputs["Strength"].default_value = 1.0
    environment = nodes.new("ShaderNodeTexEnvironment")
    environment.image = image
    links.new(environment.outputs["Color"], nodes["Background"].inputs["Color"])


def test_an_hdri_sun_lights_and_shadows_as_in_cycles(addon, tmp_path):
    """The map's sun becomes a sun light: a grey floor seen from above with a card hung
    over it. The open floor within 4 % of Cycles, and the shadow's depth (the open floor
    less the shadow: the sun's light) within 5 %, in the same place; under the card
    Whitted's ambient term stays unoccluded where Cycles' sky light is blocked too, unless
    ambient occlusion rays are asked for."""
    scene = bs.new_scene(engine="WHITTED", size=(24, 24))
    _sunny_map(scene)
    grey = bs.principled("grey", Base_Color=(0.8, 0.8, 0.8, 1.0), Roughness=1.0)
    bs.add_mesh(scene, "plane", grey, size=20.0)
    card = bs.add_mesh(scene, "plane", grey, size=1.5)
    card.location = (0.0, 0.0, 0.3)
    card.visible_camera = False  # the camera sees the floor under it
    bs.add_camera(scene, location=(0, 0, 5), type="ORTHO", ortho_scale=6.0)
    scene.whitted.samples, scene.whitted.shadow_samples = 16, 16
    whitted = bs.render(scene, tmp_path / "whitted.exr")["rgba"][..., :3].mean(axis=2)
    bs.use_cycles(scene, 256)
    cycles = bs.render(scene, tmp_path / "cycles.exr")["rgba"][..., :3].mean(axis=2)
    corner = (slice(0, 6), slice(18, 24))  # far from the shadow
    assert whitted[corner].mean() == pytest.approx(cycles[corner].mean(), rel=0.04)
    darkest = cycles <= np.quantile(cycles, 0.03)
    assert cycles[darkest].mean() < 0.1 * cycles[corner].mean()  # a shadow to compare
    assert (whitted <= np.quantile(whitted, 0.03))[darkest].mean() > 0.8  # the same place
    depth = [image[corner].mean() - image[darkest].mean() for image in (whitted, cycles)]
    assert depth[0] == pytest.approx(depth[1], rel=0.05)
    # with ambient occlusion the card hides the sky from the floor below it too: the shadow
    # within 25 % of Cycles' (3x too bright unoccluded) and the floor under the card's
    # centre within 10 % (Cycles adds the light the card's underside sends back down)
    assert whitted[darkest].mean() > 2.5 * cycles[darkest].mean()
    scene.render.engine = "WHITTED"
    scene.whitted.ambient_occlusion_samples = 16
    occluded = bs.render(scene, tmp_path / "occluded.exr")["rgba"][..., :3].mean(axis=2)
    assert occluded[corner].mean() == pytest.approx(whitted[corner].mean(), rel=1e-3)
    assert occluded[darkest].mean() == pytest.approx(cycles[darkest].mean(), rel=0.25)
    centre = (slice(10, 14), slice(10, 14))
    assert occluded[centre].mean() == pytest.approx(cycles[centre].mean(), rel=0.1)


def test_a_worlds_map_is_derived_once_per_image_cache(addon):
    """The viewport syncs the world at every settings change: with the same image cache the
    map's sun, mean and harmonics come back as they were, not derived again."""
    from whitted.engine.sync.textures import ImageCache
    from whitted.engine.sync.world import scene_world

    scene = bs.new_scene(engine="WHITTED", size=(8, 8))
    _sunny_map(scene)
    images = ImageCache()
    first, second = (scene_world(scene, [], images) for _ in range(2))
    assert len(images.derived) == 1
    assert second.background_texture.pixels is first.background_texture.pixels
    assert second.ambient_by_normal is first.ambient_by_normal
    assert second.sun.color == first.sun.color and first.sun.color[0] > 50.0


@pytest.mark.parametrize(("roughness", "within"), [(0.3, 0.08), (0.5, 0.1), (0.8, 0.1)])
def test_a_rough_metal_sphere_reflects_the_world_as_cycles_does(addon, tmp_path, roughness, within):
    """A rough chrome ball under the two-tone world, seen from the side: its lower half
    reflects the dark ground, its upper half the sky, as in Cycles: the mean relative
    difference per pixel within 8-10 % (it was 59 % at roughness 0.3 and 31 % at 0.5
    while the glossy world light followed the normal)."""
    out = []
    for engine in ("WHITTED", "CYCLES"):
        scene = bs.new_scene(engine="WHITTED", size=(48, 48))
        _two_tone_world(scene)
        chrome = bs.principled(
            "chrome", Base_Color=(0.9, 0.9, 0.9, 1.0), Metallic=1.0, Roughness=roughness
        )
        bs.add_mesh(scene, "uv_sphere", chrome, radius=1.0, segments=64, ring_count=32)
        bpy.ops.object.shade_smooth()
        camera = bs.add_camera(scene, location=(0, -6, 0), type="ORTHO", ortho_scale=2.2)
        bs.look_at(camera)
        scene.whitted.samples = 4
        if engine == "CYCLES":
            bs.use_cycles(scene, 256)
        rgb = bs.render(scene, tmp_path / f"{engine}.exr")["rgba"][..., :3]
        out.append(rgb.mean(axis=2).astype(np.float64))
    whitted, cycles = out
    ball = cycles > 0.02
    assert np.abs(whitted[ball] / cycles[ball] - 1.0).mean() < within
    lower = ball & (np.arange(48)[:, None] < 16)  # rows from the bottom: the ground's side
    assert whitted[lower].mean() == pytest.approx(cycles[lower].mean(), rel=0.25)
