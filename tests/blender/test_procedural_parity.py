"""Procedural textures (Noise, Voronoi, Gradient, Wave, Brick, Magic) against Cycles 5.3: an emitting plane seen head-on
through an orthographic camera shows the texture itself at every pixel centre (Cycles: one
sample within a 0.01-pixel box, Whitted: one sample at the centre)."""

from __future__ import annotations

import blender_support as bs
import bpy
import numpy as np
import pytest


def _noise_plane(
    engine: str,
    output: str,
    socket: str,
    coordinates: str | None,
    node: str = "ShaderNodeTexNoise",
    **inputs,
):
    scene = bs.engine_scene(engine, (64, 48), 1, 1)
    scene.cycles.filter_width = scene.whitted.filter_width = 0.01
    scene.render.film_transparent = True
    material = bs.principled(
        "noise",
        Base_Color=(0, 0, 0, 1),
        Specular_IOR_Level=0.0,
        Emission_Strength=1.0,
        Emission_Color=(1, 1, 1, 1),
    )
    tree = material.node_tree
    texture = tree.nodes.new(node)
    for name, value in inputs.items():  # an input's value, or a property of the node
        if name in texture.inputs:
            texture.inputs[name].default_value = value
        else:
            setattr(texture, name, value)
    if coordinates is not None:
        coords = tree.nodes.new("ShaderNodeTexCoord")
        tree.links.new(coords.outputs[coordinates], texture.inputs["Vector"])
    tree.links.new(texture.outputs[output], tree.nodes["Principled BSDF"].inputs[socket])
    bs.add_mesh(scene, "plane", material, size=8.0, rotation=(0.0, 0.0, 0.3))
    bs.add_camera(scene, (0.5, -0.2, 5.0), type="ORTHO", ortho_scale=7.0)
    return scene


CASES = {
    "colour, object coordinates": (
        "Color",
        "Emission Color",
        "Object",
        {"Scale": 3.7, "Detail": 2.5, "Roughness": 0.6, "Lacunarity": 2.2, "Distortion": 0.4},
    ),
    "factor, generated coordinates": ("Fac", "Emission Color", None, {"Scale": 2.0}),
    "colour, not normalized, UV": (
        "Color",
        "Emission Color",
        "UV",
        {"Scale": 1.3, "Detail": 3.0, "Roughness": 0.45, "Lacunarity": 1.7, "normalize": False},
    ),
    "factor as opacity": ("Fac", "Alpha", "Object", {"Scale": 1.5, "Detail": 0.0}),
}


def _both(folder, output, socket, coordinates, node="ShaderNodeTexNoise", **inputs):
    """Cycles' and Whitted's renders of the plane (RGB, or alpha for Alpha), as EXRs in
    ``folder``."""
    images = {}
    for engine in ("CYCLES", "WHITTED"):
        scene = _noise_plane(engine, output, socket, coordinates, node, **inputs)
        images[engine] = bs.render(scene, folder / f"{engine}.exr")["rgba"]
    channel = slice(3, 4) if socket == "Alpha" else slice(0, 3)
    return images["CYCLES"][..., channel], images["WHITTED"][..., channel]


@pytest.mark.parametrize("case", CASES)
def test_noise_texture_matches_cycles_at_pixel_centres(addon, tmp_path, case):
    output, socket, coordinates, inputs = CASES[case]
    cycles, whitted = _both(tmp_path, output, socket, coordinates, **inputs)
    assert cycles.std() > 0.05  # a texture, not a flat colour
    difference = np.abs(whitted - cycles)
    # Cycles' sample lies within 0.005 px of the centre, and it computes in float32
    assert difference.max() < 2e-3 and difference.mean() < 3e-4


VORONOI = {
    "colour": ("Color", "Emission Color", "Object", {"Scale": 1.7, "Randomness": 0.8}),
    "distance, generated coordinates": ("Distance", "Emission Color", None, {"Scale": 3.0}),
    "distance as opacity": ("Distance", "Alpha", "UV", {"Scale": 4.0, "Randomness": 1.0}),
}


@pytest.mark.parametrize("case", VORONOI)
def test_voronoi_texture_matches_cycles_at_pixel_centres(addon, tmp_path, case):
    output, socket, coordinates, inputs = VORONOI[case]
    voronoi = "ShaderNodeTexVoronoi"
    cycles, whitted = _both(tmp_path, output, socket, coordinates, voronoi, **inputs)
    assert cycles.std() > 0.05
    difference = np.abs(whitted - cycles).max(axis=-1)
    # a cell's colour jumps at its border: a sample 0.005 px off may fall on the other side
    assert np.mean(difference > 1e-3) < 0.01 and np.median(difference) < 1e-4
    if output == "Distance":  # continuous: close everywhere
        assert difference.max() < 2e-3


@pytest.mark.parametrize(
    "kind",
    ["LINEAR", "QUADRATIC", "EASING", "DIAGONAL", "SPHERICAL", "QUADRATIC_SPHERE", "RADIAL"],
)
def test_gradient_texture_matches_cycles_at_pixel_centres(addon, tmp_path, kind):
    gradient = "ShaderNodeTexGradient"
    cycles, whitted = _both(
        tmp_path, "Color", "Emission Color", "Object", gradient, gradient_type=kind
    )
    assert cycles.std() > 0.05
    difference = np.abs(whitted - cycles)
    assert difference.max() < 2e-3 and difference.mean() < 3e-4


WAVES = {
    "sine bands along X": {"wave_type": "BANDS", "bands_direction": "X"},
    "saw bands, diagonal": {"bands_direction": "DIAGONAL", "wave_profile": "SAW"},
    "triangle rings round the origin": {
        "wave_type": "RINGS",
        "rings_direction": "SPHERICAL",
        "wave_profile": "TRI",
    },
    "distorted rings round Z": {"wave_type": "RINGS", "rings_direction": "Z", "Distortion": 3.0},
    "distorted triangle bands along Y": {
        "bands_direction": "Y",
        "wave_profile": "TRI",
        "Distortion": 1.5,
        "Detail": 3.5,
        "Detail Scale": 1.7,
        "Detail Roughness": 0.6,
    },
}


@pytest.mark.parametrize("case", WAVES)
def test_wave_texture_matches_cycles_at_pixel_centres(addon, tmp_path, case):
    settings = {"Scale": 0.3, "Phase Offset": 0.7, **WAVES[case]}
    cycles, whitted = _both(
        tmp_path, "Fac", "Emission Color", "Object", "ShaderNodeTexWave", **settings
    )
    assert cycles.std() > 0.05
    difference = np.abs(whitted - cycles)
    # a saw or triangle jumps: a sample 0.005 px off may fall on the other side there
    assert np.quantile(difference, 0.99) < 2e-3 and np.median(difference) < 3e-4


BRICKS = {
    "default bricks": ("Color", {}),
    "smooth tinted mortar, squashed rows": (
        "Color",
        {
            "Mortar Smooth": 1.0,
            "Mortar": (0.9, 0.1, 0.3, 1.0),
            "Bias": 0.1,
            "Mortar Size": 0.05,
            "offset": 0.3,
            "squash": 0.7,
            "squash_frequency": 3,
        },
    ),
    "mortar factor": ("Fac", {"Mortar Size": 0.04, "Mortar Smooth": 0.5}),
}


@pytest.mark.parametrize("case", BRICKS)
def test_brick_texture_matches_cycles_at_pixel_centres(addon, tmp_path, case):
    output, settings = BRICKS[case]
    cycles, whitted = _both(
        tmp_path, output, "Emission Color", "Object", "ShaderNodeTexBrick", Scale=0.8, **settings
    )
    assert cycles.std() > 0.05
    difference = np.abs(whitted - cycles).max(axis=-1)
    # the mortar's ramps are steep (the default eases over 0.002 units): Cycles' sample,
    # up to 0.005 px off the centre, reads them elsewhere
    assert np.median(difference) < 1e-4 and difference.mean() < 5e-4
    assert np.quantile(difference, 0.99) < 0.01 and difference.max() < 0.05


MAGIC = {
    "depth 2": ("Color", {"Scale": 0.2, "turbulence_depth": 2}),
    "depth 5, distortion 1.7": ("Color", {"Scale": 0.15, "turbulence_depth": 5, "Distortion": 1.7}),
    "depth 0": ("Color", {"Scale": 0.3, "turbulence_depth": 0}),
    "factor at depth 9": ("Fac", {"Scale": 0.1, "turbulence_depth": 9, "Distortion": 0.8}),
}


@pytest.mark.parametrize("case", MAGIC)
def test_magic_texture_matches_cycles_at_pixel_centres(addon, tmp_path, case):
    output, settings = MAGIC[case]
    cycles, whitted = _both(
        tmp_path, output, "Emission Color", "Object", "ShaderNodeTexMagic", **settings
    )
    assert cycles.std() > 0.05
    difference = np.abs(whitted - cycles)
    assert np.quantile(difference, 0.99) < 2e-3 and np.median(difference) < 3e-4


def test_voronoi_features_other_than_3d_f1_are_noted(addon):
    from whitted.engine.sync import sync_scene

    _noise_plane("WHITTED", "Color", "Emission Color", None, "ShaderNodeTexVoronoi")
    bpy.data.materials["noise"].node_tree.nodes["Voronoi Texture"].feature = "F2"
    notes: list[str] = []
    sync_scene(bpy.context.evaluated_depsgraph_get(), notes=notes)
    assert any("3D F2 EUCLIDEAN Voronoi (Detail 0) read as 3D F1" in note for note in notes)


def test_noise_types_other_than_3d_fbm_are_noted(addon):
    from whitted.engine.sync import sync_scene

    _noise_plane("WHITTED", "Color", "Emission Color", None)
    bpy.data.materials["noise"].node_tree.nodes["Noise Texture"].noise_dimensions = "2D"
    notes: list[str] = []
    sync_scene(bpy.context.evaluated_depsgraph_get(), notes=notes)
    assert any("2D FBM noise read as 3D fBm" in note for note in notes)


def _bumped_floor(engine: str):
    """A sun-lit rough floor whose Bump node takes its height from a smooth noise."""
    scene = bs.engine_scene(engine, (64, 48), 64, 4)
    material = bs.principled("bumped", Roughness=1.0, Specular_IOR_Level=0.0)
    tree = material.node_tree
    texture = tree.nodes.new("ShaderNodeTexNoise")
    texture.inputs["Scale"].default_value, texture.inputs["Detail"].default_value = 1.0, 0.0
    coords = tree.nodes.new("ShaderNodeTexCoord")
    tree.links.new(coords.outputs["Object"], texture.inputs["Vector"])
    bump = tree.nodes.new("ShaderNodeBump")
    bump.inputs["Distance"].default_value = 0.3
    tree.links.new(texture.outputs["Fac"], bump.inputs["Height"])
    tree.links.new(bump.outputs["Normal"], tree.nodes["Principled BSDF"].inputs["Normal"])
    bs.add_mesh(scene, "plane", material, size=8.0)
    bs.add_camera(scene, (0.0, 0.0, 5.0), type="ORTHO", ortho_scale=8.0)
    bs.add_light(scene, "SUN", (0.0, 0.0, 5.0), rotation=(0.6, 0.3, 0.0), energy=3.0)
    return scene


def test_noise_as_bump_height_shades_as_in_cycles(addon, tmp_path):
    images = {
        e: bs.render(_bumped_floor(e), tmp_path / f"{e}.exr")["rgba"][..., :3]
        for e in ("CYCLES", "WHITTED")
    }
    cycles, whitted = images["CYCLES"], images["WHITTED"]
    assert cycles.std() > 0.03  # the bump shows
    difference = np.abs(whitted - cycles)
    assert difference.mean() < 0.005 and np.quantile(difference, 0.99) < 0.02


@pytest.mark.parametrize("node", ["ShaderNodeTexNoise", "ShaderNodeTexVoronoi"])
def test_a_1d_texture_renders_read_as_3d_and_noted(addon, tmp_path, node):
    from whitted.engine.sync import sync_scene

    scene = _noise_plane("WHITTED", "Color", "Emission Color", None, node)
    texture = next(n for n in bpy.data.materials["noise"].node_tree.nodes if n.bl_idname == node)
    setattr(texture, "noise_dimensions" if "Noise" in node else "voronoi_dimensions", "1D")
    notes: list[str] = []
    sync_scene(bpy.context.evaluated_depsgraph_get(), notes=notes)
    assert any("has no Vector input here" in note for note in notes)
    image = bs.render(scene, tmp_path / "one.exr")["rgba"]
    assert np.isfinite(image).all() and image[..., :3].std() > 0.01


def test_text_objects_take_procedural_textures_on_generated_coordinates(addon, tmp_path):
    images = {}
    for engine in ("CYCLES", "WHITTED"):
        scene = _noise_plane(engine, "Color", "Emission Color", None)
        material = bpy.data.materials["noise"]
        bpy.data.objects.remove(bpy.data.objects["Plane"])
        text = bpy.data.objects.new("text", bpy.data.curves.new("text", "FONT"))
        text.data.body, text.data.size = "Wh", 3.0
        text.data.materials.append(material)
        text.location = (-2.5, -1.0, 0.0)
        scene.collection.objects.link(text)
        images[engine] = bs.render(scene, tmp_path / f"{engine}.exr")["rgba"]
    cycles, whitted = images["CYCLES"], images["WHITTED"]
    covered = cycles[..., 3] > 0.999
    assert covered.mean() > 0.05  # the letters' insides
    difference = np.abs(whitted - cycles)[covered & (whitted[..., 3] > 0.999)][:, :3]
    assert np.median(difference) < 2e-3


def test_geometry_nodes_instances_keep_their_own_texture_space(addon, tmp_path):
    images = {}
    for engine in ("CYCLES", "WHITTED"):
        scene = _noise_plane(engine, "Color", "Emission Color", None, Scale=3.0)
        material = bpy.data.materials["noise"]
        bpy.data.objects.remove(bpy.data.objects["Plane"])
        host = bs.add_mesh(scene, "grid", None, size=5.0, x_subdivisions=4, y_subdivisions=4)
        bs.add_mesh(scene, "ico_sphere", material, radius=0.6, location=(0.0, 0.0, 40.0))
        ball = bpy.context.object
        ball.hide_render = True  # seen only through its instances
        tree = bpy.data.node_groups.new("scatter", "GeometryNodeTree")
        tree.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
        tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
        source, sink = tree.nodes.new("NodeGroupInput"), tree.nodes.new("NodeGroupOutput")
        points = tree.nodes.new("GeometryNodeMeshToPoints")
        info = tree.nodes.new("GeometryNodeObjectInfo")
        info.inputs["Object"].default_value = ball
        scatter = tree.nodes.new("GeometryNodeInstanceOnPoints")
        tree.links.new(source.outputs[0], points.inputs["Mesh"])
        tree.links.new(points.outputs["Points"], scatter.inputs["Points"])
        tree.links.new(info.outputs["Geometry"], scatter.inputs["Instance"])
        tree.links.new(scatter.outputs["Instances"], sink.inputs[0])
        host.modifiers.new("scatter", "NODES").node_group = tree
        images[engine] = bs.render(scene, tmp_path / f"{engine}.exr")["rgba"]
    cycles, whitted = images["CYCLES"], images["WHITTED"]
    covered = (cycles[..., 3] > 0.999) & (whitted[..., 3] > 0.999)
    assert covered.mean() > 0.05
    assert np.median(np.abs(whitted - cycles)[covered][:, :3]) < 2e-3
