"""Textured materials render as in Cycles: checker and image textures on a lit floor."""

from __future__ import annotations

import math
import struct
import zlib

import blender_support as bs
import numpy as np
import pytest

SIZE = 48


def _lit_floor(*textured_args, size=(SIZE, SIZE)):
    """A new scene: a 4 m floor filling an orthographic top view, lit by a sun from straight
    above, its material made by :func:`_textured` from ``textured_args``. Returns the scene,
    the floor and the texture node."""
    scene = bs.new_scene(engine="WHITTED", size=size)
    bs.add_camera(scene, location=(0, 0, 5), type="ORTHO", ortho_scale=4.0)
    bs.add_light(scene, "SUN", (0, 0, 5), energy=3.0, angle=0.0)
    material, texture = _textured(*textured_args)
    floor = bs.add_mesh(scene, "plane", material, size=4.0)
    scene.whitted.samples = 16
    return scene, floor, texture


def _both(scene, tmp_path, cycles_samples: int = 16) -> tuple[np.ndarray, np.ndarray]:
    bs.use_box_filter(scene)
    whitted = bs.render(scene, tmp_path / "whitted.exr")["rgba"][..., :3]
    bs.use_cycles(scene, cycles_samples)
    cycles = bs.render(scene, tmp_path / "cycles.exr")["rgba"][..., :3]
    return whitted, cycles


def _textured(texture_type: str, bsdf: str = "ShaderNodeBsdfPrincipled", vector=None):
    """A material whose BSDF colour comes from a new texture node of ``texture_type``; the
    texture's Vector input from ``vector(nodes, links)`` when given."""
    import bpy

    material = bpy.data.materials.new(texture_type)
    nodes, links = material.node_tree.nodes, material.node_tree.links
    nodes.remove(nodes["Principled BSDF"])
    shader = nodes.new(bsdf)
    if bsdf == "ShaderNodeBsdfPrincipled":
        shader.inputs["Roughness"].default_value = 1.0
        shader.inputs["Specular IOR Level"].default_value = 0.0
    texture = nodes.new(texture_type)
    color = shader.inputs["Base Color" if "Base Color" in shader.inputs else "Color"]
    links.new(texture.outputs["Color"], color)
    links.new(shader.outputs[0], nodes["Material Output"].inputs["Surface"])
    if vector is not None:
        links.new(vector(nodes, links), texture.inputs["Vector"])
    return material, texture


def _agree_away_from_edges(whitted, cycles, rtol=0.02):
    """Per-pixel agreement where a pixel's neighbours share its colour in Cycles' image
    (texel and cell borders are anti-aliasing, not texture lookups)."""
    key = np.round(cycles.sum(axis=2), 2)
    interior = np.ones(key.shape, bool)
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            interior &= np.roll(key, (dy, dx), axis=(0, 1)) == key
    interior[[0, -1], :] = interior[:, [0, -1]] = False
    assert interior.sum() > 0.3 * interior.size
    error = np.abs(whitted - cycles)[interior] / np.maximum(cycles[interior], 1e-3)
    assert error.max() < rtol, f"max relative error {error.max():.4f}"


def test_checker_texture_on_generated_coordinates_matches_cycles(addon, tmp_path):
    scene, _, checker = _lit_floor("ShaderNodeTexChecker")
    checker.inputs["Scale"].default_value = 3.0
    checker.inputs["Color1"].default_value = (0.8, 0.1, 0.1, 1.0)
    checker.inputs["Color2"].default_value = (0.1, 0.2, 0.7, 1.0)
    whitted, cycles = _both(scene, tmp_path)
    _agree_away_from_edges(whitted, cycles)


def test_checker_through_object_coordinates_and_a_mapping_matches_cycles(addon, tmp_path):
    def mapped(nodes, links):
        coords, mapping = nodes.new("ShaderNodeTexCoord"), nodes.new("ShaderNodeMapping")
        mapping.inputs["Location"].default_value = (0.3, 0.1, 0.0)
        mapping.inputs["Rotation"].default_value = (0.0, 0.0, math.radians(30))
        mapping.inputs["Scale"].default_value = (1.5, 0.75, 1.0)
        links.new(coords.outputs["Object"], mapping.inputs["Vector"])
        return mapping.outputs["Vector"]

    scene, _, checker = _lit_floor("ShaderNodeTexChecker", "ShaderNodeBsdfDiffuse", mapped)
    checker.inputs["Scale"].default_value = 1.0
    whitted, cycles = _both(scene, tmp_path)
    _agree_away_from_edges(whitted, cycles)


def _save_image(tmp_path, pixels: np.ndarray, file_format: str):
    """``pixels`` (h, w, 4) written as a PNG (8-bit sRGB) or OpenEXR (float, linear) and
    loaded back, as an artist's image file would be."""
    import bpy

    h, w = pixels.shape[:2]
    image = bpy.data.images.new("source", w, h, float_buffer=file_format == "OPEN_EXR")
    image.pixels.foreach_set(pixels.astype(np.float32).ravel())
    path = tmp_path / ("texture.png" if file_format == "PNG" else "texture.exr")
    image.filepath_raw, image.file_format = str(path), file_format
    image.save()
    bpy.data.images.remove(image)
    return bpy.data.images.load(str(path))


@pytest.mark.parametrize(
    ("file_format", "interpolation"),
    [("PNG", "Closest"), ("PNG", "Linear"), ("OPEN_EXR", "Closest")],
)
def test_image_texture_on_the_uv_map_matches_cycles(addon, tmp_path, file_format, interpolation):
    rng = np.random.default_rng(7)
    pixels = np.concatenate([rng.uniform(0.05, 1.0, (6, 6, 3)), np.ones((6, 6, 1))], axis=2)
    scene, _, node = _lit_floor("ShaderNodeTexImage")
    node.image = _save_image(tmp_path, pixels, file_format)
    node.interpolation = interpolation
    whitted, cycles = _both(scene, tmp_path)
    if interpolation == "Closest":
        _agree_away_from_edges(whitted, cycles)
    else:  # smooth everywhere: the whole image agrees
        error = np.abs(whitted - cycles) / np.maximum(cycles, 1e-3)
        assert error.mean() < 0.01, f"mean relative error {error.mean():.4f}"


def test_only_meshes_with_uv_textures_carry_their_uv_map(addon, tmp_path):
    import bpy

    scene, floor, node = _lit_floor("ShaderNodeTexImage")
    node.image = _save_image(tmp_path, np.ones((2, 2, 4)), "PNG")
    floor.name = "textured"
    plain = bs.add_mesh(scene, "cube", bs.principled("plain"), size=0.5, location=(0, 0, 1))
    plain.name = "plain"
    traced, _ = addon.engine.sync.sync_scene(bpy.context.evaluated_depsgraph_get())
    uvs = {mesh.name: mesh.corner_uvs for mesh in traced.meshes}
    assert uvs[floor.data.name] is not None and uvs[floor.data.name].shape[1:] == (3, 2)
    assert uvs[plain.data.name] is None
    assert len(traced.textures) == 1


def test_unsupported_texture_inputs_are_noted_and_use_the_socket_value(addon):
    import bpy

    _lit_floor("ShaderNodeWavelength")
    notes: list[str] = []
    traced, _ = addon.engine.sync.sync_scene(bpy.context.evaluated_depsgraph_get(), notes=notes)
    assert not traced.textures
    assert any("ShaderNodeWavelength" in note for note in notes)


def test_a_missing_image_renders_magenta_as_in_cycles(addon, tmp_path):
    import bpy

    _, _, node = _lit_floor("ShaderNodeTexImage", size=(8, 8))
    node.image = _save_image(tmp_path, np.ones((2, 2, 4)), "PNG")
    node.image.filepath = str(tmp_path / "moved_away.png")
    node.image.reload()
    notes: list[str] = []
    traced, _ = addon.engine.sync.sync_scene(bpy.context.evaluated_depsgraph_get(), notes=notes)
    np.testing.assert_array_equal(traced.textures[0].pixels.reshape(-1, 3), [[1.0, 0.0, 1.0]])
    assert any("magenta" in note for note in notes)


def test_shutter_instants_share_one_copy_of_an_image(addon, tmp_path):
    import bpy

    scene, floor, node = _lit_floor("ShaderNodeTexImage", size=(8, 8))
    node.image = _save_image(tmp_path, np.ones((4, 4, 4)), "PNG")
    bs.key_linearly(floor, "location", {1: (0.0, 0.0, 0.0), 2: (1.0, 0.0, 0.0)})
    scene.render.use_motion_blur = True
    scene.frame_set(1)
    scenes, _ = addon.engine.sync.sync_render(
        bpy.context.evaluated_depsgraph_get(),
        lambda frame, subframe: scene.frame_set(frame, subframe=subframe),
        instants=4,
    )
    assert len(scenes) == 4
    assert all(s.textures[0].pixels is scenes[0].textures[0].pixels for s in scenes)


def test_the_material_panel_names_the_texture(addon):
    from whitted.engine.sync.materials import material_row
    from whitted.engine.sync.textures import NoPixels

    _, floor, _ = _lit_floor("ShaderNodeTexChecker")
    from whitted.ui.material import texture_label

    row = material_row(floor.active_material, [], NoPixels())
    assert texture_label(row["texture"].texture) == "Checker Texture (Generated)"
    assert row["kd"] == pytest.approx((1.0, 1.0, 1.0))


def _environment_scene(tmp_path, file_format: str):
    """A perspective view of the sky over an environment map (a smooth random image) and a
    mirror ball reflecting it."""
    import bpy

    scene = bs.new_scene(engine="WHITTED", size=(48, 32))
    camera = bs.add_camera(scene, location=(-4.0, -1.0, 0.5), lens=20.0)
    bs.look_at(camera, (0.0, 0.0, 0.3))
    rng = np.random.default_rng(11)
    coarse = rng.uniform(0.1, 1.0, (4, 8, 3))
    pixels = np.repeat(np.repeat(coarse, 8, axis=0), 8, axis=1)  # 32 x 64, 8-texel blocks
    image = _save_image(tmp_path, np.concatenate([pixels, np.ones((32, 64, 1))], 2), file_format)
    nodes, links = scene.world.node_tree.nodes, scene.world.node_tree.links
    environment = nodes.new("ShaderNodeTexEnvironment")
    environment.image, environment.interpolation = image, "Closest"
    coords, mapping = nodes.new("ShaderNodeTexCoord"), nodes.new("ShaderNodeMapping")
    mapping.inputs["Rotation"].default_value = (0.0, 0.0, math.radians(40.0))
    links.new(coords.outputs["Generated"], mapping.inputs["Vector"])
    links.new(mapping.outputs["Vector"], environment.inputs["Vector"])
    links.new(environment.outputs["Color"], nodes["Background"].inputs["Color"])
    nodes["Background"].inputs["Strength"].default_value = 1.5
    mirror = bs.principled("mirror", Metallic=1.0, Roughness=0.0, Base_Color=(1, 1, 1, 1))
    bs.add_mesh(scene, "uv_sphere", mirror, radius=0.8, segments=64, ring_count=32)
    bpy.ops.object.shade_smooth()
    scene.whitted.samples = 16
    return scene


@pytest.mark.parametrize(
    ("file_format", "interpolation"),
    [("OPEN_EXR", "Closest"), ("PNG", "Closest"), ("PNG", "Linear")],
)
def test_environment_map_seen_by_the_camera_and_in_a_mirror_matches_cycles(
    addon, tmp_path, file_format, interpolation
):
    scene = _environment_scene(tmp_path, file_format)
    nodes = scene.world.node_tree.nodes
    next(
        n for n in nodes if n.bl_idname == "ShaderNodeTexEnvironment"
    ).interpolation = interpolation
    bs.use_box_filter(scene)
    whitted = bs.render(scene, tmp_path / "whitted.exr")["rgba"][..., :3]
    bs.use_cycles(scene, 16)
    scene.cycles.max_bounces, scene.cycles.glossy_bounces = 1, 1  # the mirror's one bounce
    cycles = bs.render(scene, tmp_path / "cycles.exr")["rgba"][..., :3]
    if interpolation == "Closest":
        _agree_away_from_edges(whitted, cycles, rtol=0.03)
    else:  # smooth everywhere (the seam behind the camera and the poles included)
        error = np.abs(whitted - cycles) / np.maximum(cycles, 1e-3)
        assert np.median(error) < 0.01 and error.mean() < 0.03, (np.median(error), error.mean())


def test_an_environment_maps_mean_is_the_ambient_light(addon, tmp_path):
    import bpy

    scene = _environment_scene(tmp_path, "OPEN_EXR")
    scene.whitted.ambient_factor = 0.5
    traced, _ = addon.engine.sync.sync_scene(bpy.context.evaluated_depsgraph_get())
    texture = traced.world.background_texture
    weights = np.cos(((np.arange(32) + 0.5) / 32 - 0.5) * np.pi)
    mean = (texture.pixels.mean(axis=1) * weights[:, None]).sum(0) / weights.sum()
    np.testing.assert_allclose(traced.world.ambient, 1.5 * 0.5 * mean, rtol=1e-5)
    np.testing.assert_allclose(traced.world.background, (1.5, 1.5, 1.5))


def test_a_checker_under_world_light_keeps_the_highlights_ambient_untinted(addon, tmp_path):
    """A uniform world lights the floor: Cycles returns C Kd Ia + G Ia (G the glossy lobe's
    albedo), so black cells keep the glossy part and white cells both. White cells agree
    within 5 %; on black ones the fitted G is 20 % above Cycles' here (the Principled
    mapping's error for a black dielectric facing the camera), where tinting all of Ka
    would give 0."""
    scene, _, checker = _lit_floor("ShaderNodeTexChecker")
    for obj in [o for o in scene.objects if o.type == "LIGHT"]:
        scene.collection.objects.unlink(obj)
    checker.inputs["Color1"].default_value = (1.0, 1.0, 1.0, 1.0)
    checker.inputs["Color2"].default_value = (0.0, 0.0, 0.0, 1.0)
    shader = scene.objects["Plane"].active_material.node_tree.nodes["Principled BSDF"]
    shader.inputs["Roughness"].default_value = 0.5
    shader.inputs["Specular IOR Level"].default_value = 0.5
    background = scene.world.node_tree.nodes["Background"]
    background.inputs["Color"].default_value = (1.0, 1.0, 1.0, 1.0)
    background.inputs["Strength"].default_value = 1.0
    whitted, cycles = _both(scene, tmp_path, 256)
    brightness = whitted.sum(axis=2)
    interior = ~bs.edge_pixels(brightness > 0.5 * brightness.max())
    white, black = brightness > 0.5 * brightness.max(), brightness < 0.5 * brightness.max()
    mean = {
        name: (whitted[cells & interior].mean(), cycles[cells & interior].mean())
        for name, cells in (("white", white), ("black", black))
    }
    assert mean["white"][0] == pytest.approx(mean["white"][1], rel=0.05)
    assert mean["black"][0] == pytest.approx(mean["black"][1], rel=0.25)


def test_a_turned_textured_analytic_sphere_matches_cycles_uv_sphere(addon, tmp_path):
    """A UV sphere turned 30 degrees about Z and 90 about X with an image on its UV map:
    the analytic sphere maps the texture through its object's turn as the mesh does."""
    import bpy

    scene = bs.new_scene(engine="WHITTED", size=(40, 40))
    bs.add_camera(scene, location=(0, -6, 0), rotation=(math.radians(90), 0, 0), lens=50.0)
    bs.add_light(scene, "SUN", (0, -5, 0), rotation=(math.radians(90), 0, 0), energy=3.0)
    material, node = _textured("ShaderNodeTexImage")
    rng = np.random.default_rng(5)
    pixels = np.concatenate([rng.uniform(0.05, 1.0, (4, 8, 3)), np.ones((4, 8, 1))], axis=2)
    node.image = _save_image(tmp_path, pixels, "OPEN_EXR")
    node.interpolation = "Closest"
    ball = bs.add_mesh(scene, "uv_sphere", material, radius=1.5, segments=128, ring_count=64)
    ball.rotation_euler = (math.radians(90), 0.0, math.radians(30))
    bpy.ops.object.shade_smooth()
    scene.whitted.samples = 16
    bs.use_box_filter(scene)
    bs.use_cycles(scene, 16)
    cycles = bs.render(scene, tmp_path / "cycles.exr")["rgba"][..., :3]
    scene.render.engine = "WHITTED"
    ball.whitted.analytic_sphere = True
    whitted = bs.render(scene, tmp_path / "whitted.exr")["rgba"][..., :3]
    # Shading varies over the ball, so texel borders cannot be told from flat regions:
    # the median over the ball's pixels (texel borders are a minority) must agree.
    ball_pixels = cycles.sum(axis=2) > 1e-3
    assert ball_pixels.sum() > 400
    error = np.abs(whitted - cycles)[ball_pixels] / cycles[ball_pixels]
    assert np.median(error) < 0.02, f"median relative error {np.median(error):.4f}"


def test_generated_coordinates_stay_on_a_shape_keyed_mesh_as_in_cycles(addon, tmp_path):
    scene, floor, checker = _lit_floor("ShaderNodeTexChecker")
    checker.inputs["Scale"].default_value = 3.0
    floor.shape_key_add(name="Basis")
    moved = floor.shape_key_add(name="Moved")
    for point in moved.data:
        point.co.x += 0.3 + 0.1 * point.co.y
    moved.value = 1.0
    whitted, cycles = _both(scene, tmp_path)
    _agree_away_from_edges(whitted, cycles)


@pytest.mark.parametrize(
    ("use", "file_format", "alpha_mode"),
    [
        ("material", "PNG", "STRAIGHT"),
        ("world", "PNG", "STRAIGHT"),
        ("material", "OPEN_EXR", "STRAIGHT"),
        ("material", "PNG", "PREMUL"),
    ],
)
def test_an_image_with_alpha_is_premultiplied_as_in_cycles(
    addon, tmp_path, use, file_format, alpha_mode
):
    """Cycles' Color output of an image with alpha is its colour times the alpha (8-bit
    images on their encoding: 0.8 at alpha 0.25 is encoded 0.2, not 0.8). Blender hands
    float images over premultiplied already, and 8-bit Premultiplied ones divided by alpha."""
    pixels = np.concatenate([np.full((4, 4, 3), (0.8, 0.4, 0.2)), np.full((4, 4, 1), 0.25)], 2)
    if use == "material":
        scene, _, node = _lit_floor("ShaderNodeTexImage", size=(8, 8))
    else:
        scene = _environment_scene(tmp_path, "PNG")
        nodes = scene.world.node_tree.nodes
        node = next(n for n in nodes if n.bl_idname == "ShaderNodeTexEnvironment")
    node.image = _save_image(tmp_path, pixels, file_format)
    node.image.alpha_mode = alpha_mode
    whitted, cycles = _both(scene, tmp_path, 16)
    seen = cycles.sum(axis=2) > 1e-4
    assert seen.sum() > 40
    np.testing.assert_allclose(whitted[seen], cycles[seen], rtol=0.03, atol=1e-4)


def _write_png(path, rgba: np.ndarray) -> None:
    """An 8-bit RGBA PNG of exactly these bytes (h, w, 4), rows from the top, written
    directly: Blender's own save colour-manages the values of a new image first."""
    h, w, _ = rgba.shape
    raw = b"".join(b"\x00" + rgba[y].astype(np.uint8).tobytes() for y in range(h))

    def chunk(kind: bytes, data: bytes) -> bytes:
        crc = zlib.crc32(kind + data) & 0xFFFFFFFF
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", crc)

    header = struct.pack(">IIBBBBB", w, h, 8, 6, 0, 0, 0)
    path.write_bytes(
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", header)
        + chunk(b"IDAT", zlib.compress(raw))
        + chunk(b"IEND", b"")
    )


def _normal_mapped_material(tmp_path, strength: float = 1.0):
    """A grey Principled BSDF whose Normal comes from a tangent-space Normal Map node fed by
    a Non-Color PNG of ridges along u and a tilt along v."""
    import bpy

    material = bpy.data.materials.new("bumpy")
    nodes, links = material.node_tree.nodes, material.node_tree.links
    shader = nodes["Principled BSDF"]
    shader.inputs["Roughness"].default_value = 1.0
    shader.inputs["Specular IOR Level"].default_value = 0.0
    u = (np.arange(32) + 0.5) / 32
    x = 0.6 * np.sin(2 * np.pi * 3 * u)[None, :].repeat(16, axis=0)
    y = np.full((16, 32), 0.25)
    normal = np.stack([x, y, np.ones_like(x)], -1)
    normal /= np.linalg.norm(normal, axis=-1, keepdims=True)
    rgba = np.concatenate([np.round((normal + 1) / 2 * 255), np.full((16, 32, 1), 255)], -1)
    _write_png(tmp_path / "normal.png", rgba)
    image_node = nodes.new("ShaderNodeTexImage")
    image_node.image = bpy.data.images.load(str(tmp_path / "normal.png"))
    image_node.image.colorspace_settings.name = "Non-Color"
    normal_map = nodes.new("ShaderNodeNormalMap")
    normal_map.inputs["Strength"].default_value = strength
    links.new(image_node.outputs["Color"], normal_map.inputs["Color"])
    links.new(normal_map.outputs["Normal"], shader.inputs["Normal"])
    return material


@pytest.mark.parametrize(
    ("shape", "strength", "scale"),
    [
        ("plane", 1.0, (1.0, 1.0, 1.0)),
        ("plane", 2.0, (1.0, 1.0, 1.0)),
        ("plane", 1.0, (2.0, 2.0, 2.0)),
        ("plane", 1.0, (1.6, 0.8, 1.0)),
        ("uv_sphere", 1.0, (1.0, 1.0, 1.0)),
    ],
)
def test_a_tangent_space_normal_map_shades_as_in_cycles(addon, tmp_path, shape, strength, scale):
    """Strength 2 tells Cycles' tangent-space strength (m.xy *= k) from a blend of normals;
    scaled objects carry the mapped normal by the normal matrix."""
    import bpy

    scene = bs.new_scene(engine="WHITTED", size=(48, 48))
    bs.add_camera(scene, location=(0, -6, 4), lens=50.0)
    bs.look_at(scene.camera, (0, 0, 0))
    sun = bs.add_light(scene, "SUN", (0, 0, 5), energy=3.0, angle=0.0)
    bs.look_at(sun, (-1.5, 1.0, -3.0))
    material = _normal_mapped_material(tmp_path, strength)
    if shape == "plane":
        obj = bs.add_mesh(scene, "plane", material, size=3.0 / min(scale))
        obj.rotation_euler = (0.0, 0.0, math.radians(25.0))
        obj.scale = scale
    else:
        obj = bs.add_mesh(scene, "uv_sphere", material, radius=1.3, segments=64, ring_count=32)
        bpy.ops.object.shade_smooth()
    scene.whitted.samples = 16
    whitted, cycles = _both(scene, tmp_path, 64)
    seen = cycles.sum(axis=2) > 1e-3
    seen &= ~bs.edge_pixels(seen)  # silhouettes are anti-aliasing, not shading
    assert seen.sum() > 300
    error = np.abs(whitted - cycles)[seen] / cycles[seen]
    # the median stays within 1 %; 90 % of pixels within 5 % (ridges between texels, noise)
    assert np.median(error) < 0.01, f"median relative error {np.median(error):.4f}"
    assert np.percentile(error, 90) < 0.05, f"90th percentile {np.percentile(error, 90):.4f}"


def test_a_roughness_checker_gives_smooth_cells_a_sharper_highlight(addon, tmp_path):
    """A checker of roughness 0.2 and 0.6 on a glossy floor under a sun mirrored into the
    camera: the smooth cells' highlight peaks higher, in Whitted as in Cycles."""
    scene = bs.new_scene(engine="WHITTED", size=(32, 32))
    bs.add_camera(scene, location=(0, 0, 5), type="ORTHO", ortho_scale=4.0)
    bs.add_light(scene, "SUN", (0, 0, 5), energy=3.0, angle=0.0)
    material = bs.principled("glossy", Base_Color=(0.05, 0.05, 0.05, 1.0))
    nodes = material.node_tree.nodes
    checker = nodes.new("ShaderNodeTexChecker")
    checker.inputs["Scale"].default_value = 2.0
    checker.inputs["Color1"].default_value = (0.2, 0.2, 0.2, 1.0)
    checker.inputs["Color2"].default_value = (0.6, 0.6, 0.6, 1.0)
    material.node_tree.links.new(
        checker.outputs["Color"], nodes["Principled BSDF"].inputs["Roughness"]
    )
    bs.add_mesh(scene, "plane", material, size=4.0)
    scene.whitted.samples = 4
    whitted, cycles = _both(scene, tmp_path, 64)
    for image in (whitted, cycles):
        values = np.unique(np.round(image[4:-4, 4:-4, 0], 3))
        assert len(values) >= 2 and values.max() > 1.5 * values.min()
    smooth = whitted[..., 0] > np.median(whitted[..., 0])
    np.testing.assert_array_equal(
        smooth[8:-8, 8:-8], (cycles[..., 0] > np.median(cycles[..., 0]))[8:-8, 8:-8]
    )
