"""The Object Info node's Random, Color and Location at hits, per object and per instance
of a collection, on meshes and analytic spheres, as Cycles gives them."""

from __future__ import annotations

import blender_support as bs
import bpy
import numpy as np
import pytest
from test_textured_materials import _agree_away_from_edges, _both

SIZE = 64


def _scene():
    return bs.top_view_scene(SIZE, 8.0, height=10.0)


def _material(output: str, through=None):
    """A rough Principled material whose Base Color is the Object Info ``output`` (through
    a node made by ``through(nodes, links, socket) -> socket`` when given)."""
    material, nodes, links, shader = bs.rough_principled(f"object {output}")
    socket = nodes.new("ShaderNodeObjectInfo").outputs[output]
    if through is not None:
        socket = through(nodes, links, socket)
    links.new(socket, shader.inputs["Base Color"])
    return material


def _ramp(nodes, links, socket):
    ramp = nodes.new("ShaderNodeValToRGB")
    ramp.color_ramp.elements[0].color = (0.0, 0.1, 0.9, 1.0)
    ramp.color_ramp.elements[1].color = (1.0, 0.6, 0.0, 1.0)
    links.new(socket, ramp.inputs["Fac"])
    return ramp.outputs["Color"]


def _tiles(material, count: int = 4, names=None):
    """``count`` x ``count`` small planes, each its own object with its own name (from
    ``names`` when given)."""
    for i in range(count):
        for j in range(count):
            tile = bs.add_mesh(
                bpy.context.scene, "plane", material, size=1.6, location=(2 * i - 3, 2 * j - 3, 0)
            )
            tile.name = f"tile {i} {j}" if names is None else names[i * count + j]


def test_each_objects_random_number_matches_cycles(addon, tmp_path):
    scene = _scene()
    _tiles(_material("Random", _ramp))
    whitted, cycles = _both(scene, tmp_path)
    assert len(np.unique(np.round(cycles[..., 0], 2))) > 8  # the tiles differ
    _agree_away_from_edges(whitted, cycles)


def test_random_numbers_of_objects_named_beyond_ascii_match_cycles(addon, tmp_path):
    """Cycles hashes a name's UTF-8 bytes: accents, Greek, Cyrillic, kana and emoji."""
    names = ["Würfel", "タイル", "Ωmega", "naïve", "плита", "é", "🙂x", "Ünï"]
    scene = _scene()
    _tiles(_material("Random", _ramp), count=2, names=names[:4])
    whitted, cycles = _both(scene, tmp_path)
    assert len(np.unique(np.round(cycles[..., 0], 2))) >= 4
    _agree_away_from_edges(whitted, cycles)
    for obj, name in zip([o for o in scene.objects if o.type == "MESH"], names[4:], strict=True):
        obj.name = name
    whitted, cycles = _both(scene, tmp_path)
    _agree_away_from_edges(whitted, cycles)


def test_each_instances_random_number_matches_cycles(addon, tmp_path):
    """Sixteen empties instancing one collection of a plane: one random number each."""
    scene = _scene()
    material = _material("Random", _ramp)
    tile = bs.add_mesh(scene, "plane", material, size=1.6)
    source = bpy.data.collections.new("tile source")
    scene.collection.children.link(source)
    for collection in tile.users_collection:
        collection.objects.unlink(tile)
    source.objects.link(tile)
    bpy.context.view_layer.layer_collection.children[source.name].exclude = True
    for i in range(4):
        for j in range(4):
            empty = bpy.data.objects.new(f"instance {i} {j}", None)
            empty.instance_type, empty.instance_collection = "COLLECTION", source
            empty.location = (2 * i - 3, 2 * j - 3, 0)
            scene.collection.objects.link(empty)
    whitted, cycles = _both(scene, tmp_path)
    assert len(np.unique(np.round(cycles[..., 0], 2))) > 8
    _agree_away_from_edges(whitted, cycles)


def test_object_colours_and_locations_match_cycles(addon, tmp_path):
    """Each tile's Viewport Display colour times a Checker read at the object's location."""

    def colour_by_location(nodes, links, socket):
        checker = nodes.new("ShaderNodeTexChecker")
        checker.inputs["Scale"].default_value = 0.3
        links.new(nodes["Object Info"].outputs["Location"], checker.inputs["Vector"])
        mix = nodes.new("ShaderNodeMixRGB")
        mix.blend_type, mix.inputs["Fac"].default_value = "MULTIPLY", 1.0
        links.new(socket, mix.inputs["Color1"])
        links.new(checker.outputs["Color"], mix.inputs["Color2"])
        return mix.outputs["Color"]

    scene = _scene()
    _tiles(_material("Color", colour_by_location))
    rng = np.random.default_rng(5)
    for obj in scene.objects:
        if obj.type == "MESH":
            obj.color = (*rng.uniform(0.1, 1.0, 3), 1.0)
    whitted, cycles = _both(scene, tmp_path)
    assert len(np.unique(np.round(cycles[..., 0], 2))) > 8
    _agree_away_from_edges(whitted, cycles)


@pytest.mark.parametrize("output", ["Random", "Color"])
def test_analytic_spheres_carry_their_objects_info_as_their_meshes_do(addon, tmp_path, output):
    """Three balls, each its own colour and name: as analytic spheres their tops show
    the colour their UV-sphere meshes show (same Object Info)."""
    scene = _scene()
    material = _material(output, _ramp if output == "Random" else None)
    rng = np.random.default_rng(2)
    balls = []
    for i in range(3):
        ball = bs.add_mesh(
            scene, "uv_sphere", material, radius=1.0, location=(3 * i - 3, 0, 0), segments=64
        )
        ball.color = (*rng.uniform(0.1, 1.0, 3), 1.0)
        balls.append(ball)
    bs.use_box_filter(scene)
    meshes = bs.render(scene, tmp_path / "meshes.exr")["rgba"][..., :3]
    for ball in balls:
        ball.whitted.analytic_sphere = True
    spheres = bs.render(scene, tmp_path / "spheres.exr")["rgba"][..., :3]
    tops = [(SIZE // 2, int(SIZE / 2 + (3 * i - 3) * SIZE / 8)) for i in range(3)]
    mesh_tops = np.array([meshes[y, x] for y, x in tops])
    sphere_tops = np.array([spheres[y, x] for y, x in tops])
    assert len(np.unique(np.round(mesh_tops.sum(axis=1), 3))) == 3  # the balls differ
    np.testing.assert_allclose(sphere_tops, mesh_tops, rtol=0.02, atol=1e-3)


@pytest.mark.parametrize("dimensions", ["1D", "2D", "3D", "4D"])
def test_white_noise_of_each_objects_location_matches_cycles_exactly(addon, tmp_path, dimensions):
    """The hash of a float32 point: the tiles' locations (and random numbers as W) give each
    tile Cycles' own noise colour, bit for bit of the input."""

    def noise_of_location(nodes, links, socket):
        noise = nodes.new("ShaderNodeTexWhiteNoise")
        noise.noise_dimensions = dimensions
        inputs = {s.identifier: s for s in noise.inputs}  # by name, hidden ones are skipped
        links.new(nodes["Object Info"].outputs["Location"], inputs["Vector"])
        links.new(socket, inputs["W"])
        return noise.outputs["Color"]

    scene = _scene()
    _tiles(_material("Random", noise_of_location))
    whitted, cycles = _both(scene, tmp_path)
    assert len(np.unique(np.round(cycles[..., 0], 2))) > 8
    _agree_away_from_edges(whitted, cycles)


def _white_noise_floor(vector=None):
    """A floor whose Base Color is a White Noise's Value, its Vector from ``vector(nodes)``."""
    scene = _scene()
    material, nodes, links, shader = bs.rough_principled("white noise")
    noise = nodes.new("ShaderNodeTexWhiteNoise")
    if vector is not None:
        links.new(vector(nodes), noise.inputs["Vector"])
    links.new(noise.outputs["Value"], shader.inputs["Base Color"])
    bs.add_mesh(scene, "plane", material, size=8.0)
    return scene


def test_unlinked_white_noise_is_cycles_constant(addon, tmp_path):
    """Cycles reads an unlinked Vector as (0, 0, 0): one hash, the same grey everywhere."""
    whitted, cycles = _both(_white_noise_floor(), tmp_path)
    assert cycles.std() < 1e-6
    np.testing.assert_allclose(whitted, cycles, rtol=0.01)


def test_white_noise_of_the_position_has_cycles_statistics(addon, tmp_path):
    """Per-pixel noise cannot match point for point (any jitter changes the hash): its
    mean and spread over the floor match Cycles'."""
    scene = _white_noise_floor(lambda nodes: nodes.new("ShaderNodeNewGeometry").outputs[0])
    scene.whitted.samples = 1
    whitted, cycles = _both(scene, tmp_path, cycles_samples=1)
    for image in (whitted, cycles):
        assert image.std() > 0.1  # noise, not a constant
    np.testing.assert_allclose(whitted.mean(), cycles.mean(), rtol=0.05)
    np.testing.assert_allclose(whitted.std(), cycles.std(), rtol=0.1)
