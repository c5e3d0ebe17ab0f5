"""Helpers for tests that run real Blender (bpy): load the add-on, build scenes, render.

The repository root is imported as the package ``whitted`` (as Blender would import the
installed extension as ``bl_ext.user_default.whitted``) and registered once per process.
"""

from __future__ import annotations

import importlib.util
import math
import os
import subprocess
import sys
import textwrap
from pathlib import Path
from types import ModuleType

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def load_addon() -> ModuleType:
    """Import the repository as ``whitted`` and register it (once per process), with the
    command line's loader (engine/cli.py, imported by path: it is not part of the add-on)."""
    spec = importlib.util.spec_from_file_location("whitted_cli", ROOT / "engine" / "cli.py")
    cli = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(cli)
    return cli.load_addon()


INSTALL_AND_RENDER = textwrap.dedent("""
    import importlib.machinery, os, sys
    archive, image_path, only_bundled = sys.argv[1], sys.argv[2], sys.argv[3] == "1"
    if only_bundled:  # find embreex only inside this Blender profile, not in the venv
        profile = os.path.realpath(os.environ["BLENDER_USER_RESOURCES"]) + os.sep
        class OnlyInProfile:
            def find_spec(self, name, path=None, target=None):
                if name != "embreex":
                    return None
                paths = [p for p in sys.path if os.path.realpath(p).startswith(profile)]
                spec = importlib.machinery.PathFinder.find_spec(name, paths)
                if spec is None:
                    raise ModuleNotFoundError("No module named 'embreex'", name="embreex")
                return spec
        sys.meta_path.insert(0, OnlyInProfile())
    import bpy
    result = bpy.ops.extensions.package_install_files(
        filepath=archive, repo="user_default", enable_on_install=True)
    assert result == {"FINISHED"}, result
    assert "bl_ext.user_default.whitted" in sys.modules
    scene = bpy.context.scene  # the startup scene: cube, camera, light
    scene.render.engine = "WHITTED"
    scene.render.resolution_x = scene.render.resolution_y = 16
    scene.render.resolution_percentage = 100
    scene.render.filepath = image_path
    bpy.ops.render.render(write_still=True)
    pixels = bpy.data.images.load(image_path).pixels[:]
    assert max(pixels) > min(pixels), "the render is one flat colour"
    scene.whitted.threads, scene.whitted.workers, scene.whitted.tile_size = 2, "PROCESSES", 8
    bpy.ops.render.render(write_still=True)
    stats = sys.modules["bl_ext.user_default.whitted.engine.render_engine"].LAST_STATS
    assert stats["workers"] == "2 processes", stats["workers"]
    assert bpy.data.images.load(image_path).pixels[:] == pixels, "processes rendered otherwise"
    import embreex
    print("EMBREEX", embreex.__file__)
    print("RENDERED")
""")


def install_and_render(archive: Path, profile: Path, only_bundled_embreex: bool = False):
    """In a fresh Blender (a bpy subprocess whose user profile is ``profile``), install and
    enable the extension zip ``archive`` with ``package_install_files``, render the startup scene
    with WHITTED, again on two worker processes (the same pixels), and print
    ``EMBREEX <embreex.__file__>`` then ``RENDERED``. With
    ``only_bundled_embreex``, embreex is importable only from inside ``profile`` (the wheels the
    zip bundles), not from the venv. Returns the finished subprocess, output captured."""
    env = {**os.environ, "BLENDER_USER_RESOURCES": str(profile)}
    args = [
        str(archive),
        str(profile.parent / f"{profile.name}-render.png"),
        "1" if only_bundled_embreex else "0",
    ]
    return subprocess.run(
        [sys.executable, "-c", INSTALL_AND_RENDER, *args],
        capture_output=True,
        text=True,
        timeout=180,
        env=env,
        check=False,
    )


def instance_collection(scene, obj, locations) -> None:
    """Move ``obj`` into a new collection and instance it at each location (empties)."""
    import bpy

    collection = bpy.data.collections.new(f"{obj.name} instances")
    collection.objects.link(obj)
    scene.collection.objects.unlink(obj)
    for index, location in enumerate(locations):
        empty = bpy.data.objects.new(f"{obj.name} instance {index}", None)
        empty.instance_type, empty.instance_collection = "COLLECTION", collection
        empty.location = location
        scene.collection.objects.link(empty)


def new_scene(engine: str = "WHITTED", size: tuple[int, int] = (32, 32)):
    """An empty factory scene rendering ``size`` pixels to 32-bit EXR, Standard view."""
    import bpy

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.engine = engine
    scene.render.resolution_x, scene.render.resolution_y = size
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_depth = "32"
    scene.view_settings.view_transform = "Standard"
    world = bpy.data.worlds.new("world")
    if world.node_tree is None:  # Blender 4.x: new worlds start without nodes
        world.use_nodes = True
    world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.0
    scene.world = world
    return scene


def engine_scene(engine: str, size: tuple[int, int], cycles_samples: int, whitted_samples: int):
    """A :func:`new_scene` for ``engine`` with the box filter, Cycles at ``cycles_samples``
    or Whitted at ``whitted_samples`` (adaptive anti-aliasing off: passes are sampled as
    Combined is)."""
    scene = new_scene(engine, size)
    use_box_filter(scene)
    if engine == "CYCLES":
        use_cycles(scene, cycles_samples)
    else:
        scene.whitted.samples = whitted_samples
        scene.whitted.adaptive_threshold = 0.0
    return scene


def add_camera(scene, location=(0.0, 0.0, 10.0), rotation=(0.0, 0.0, 0.0), **data):
    """A camera object (made the scene camera) with camera-data attributes ``data``."""
    import bpy

    camera = bpy.data.cameras.new("camera")
    for key, value in data.items():
        setattr(camera, key, value)
    obj = bpy.data.objects.new("camera", camera)
    scene.collection.objects.link(obj)
    obj.location, obj.rotation_euler = location, rotation
    scene.camera = obj
    return obj


def key_linearly(obj, path: str, values: dict[float, tuple]) -> None:
    """Keyframes of ``obj.<path>`` at frame -> value, linearly interpolated (Blender 4.4+
    layered actions)."""
    for frame, value in values.items():
        setattr(obj, path, value)
        obj.keyframe_insert(path, frame=frame)
    action = obj.id_data.animation_data.action  # the object, or the Key of a shape key
    for layer in action.layers:
        for strip in layer.strips:
            for fcurve in strip.channelbag(action.slots[0]).fcurves:
                for key in fcurve.keyframe_points:
                    key.interpolation = "LINEAR"


def add_light(scene, kind: str, location, rotation=(0.0, 0.0, 0.0), **data):
    import bpy

    light = bpy.data.lights.new(kind.lower(), kind)
    for key, value in data.items():
        setattr(light, key, value)
    obj = bpy.data.objects.new(kind.lower(), light)
    scene.collection.objects.link(obj)
    obj.location, obj.rotation_euler = location, rotation
    return obj


def top_view_scene(size: int, ortho_scale: float, height: float = 5.0):
    """A Whitted scene of ``size`` x ``size`` pixels seen straight down by an orthographic
    camera ``ortho_scale`` wide at ``height``, lit by a sun from above, 16 samples."""
    scene = new_scene(engine="WHITTED", size=(size, size))
    add_camera(scene, location=(0, 0, height), type="ORTHO", ortho_scale=ortho_scale)
    add_light(scene, "SUN", (0, 0, 5), energy=3.0, angle=0.0)
    scene.whitted.samples = 16
    return scene


def rough_principled(name: str):
    """A node material with a rough, specular-free Principled BSDF (a Lambert surface
    under a sun): (material, nodes, links, the BSDF node)."""
    import bpy

    material = bpy.data.materials.new(name)
    nodes, links = material.node_tree.nodes, material.node_tree.links
    shader = nodes["Principled BSDF"]
    shader.inputs["Roughness"].default_value = 1.0
    shader.inputs["Specular IOR Level"].default_value = 0.0
    return material, nodes, links, shader


def principled(name: str = "material", **inputs):
    """A node material whose Principled BSDF has the given inputs (names with spaces as _)."""
    import bpy

    material = bpy.data.materials.new(name)
    node = material.node_tree.nodes["Principled BSDF"]
    for key, value in inputs.items():
        node.inputs[key.replace("_", " ")].default_value = value
    return material


def add_mesh(scene, primitive: str = "cube", material=None, **kwargs):
    """A mesh primitive (``bpy.ops.mesh.primitive_<primitive>_add``) linked to ``scene``."""
    import bpy

    getattr(bpy.ops.mesh, f"primitive_{primitive}_add")(**kwargs)
    obj = bpy.context.object
    if material is not None:
        obj.data.materials.append(material)
    return obj


def render(scene, path: Path) -> dict[str, np.ndarray]:
    """Render the scene, save the result as EXR and read it back.

    Returns {'rgba': (H, W, 4)} with row 0 at the BOTTOM (Blender's order), float32 linear.
    """
    import bpy

    bpy.ops.render.render(write_still=False)
    bpy.data.images["Render Result"].save_render(str(path), scene=scene)
    return {"rgba": read_exr(path)}


def read_exr(path: Path) -> np.ndarray:
    import bpy

    image = bpy.data.images.load(str(path), check_existing=False)
    try:
        width, height = image.size
        pixels = np.empty(width * height * 4, np.float32)
        image.pixels.foreach_get(pixels)
        return pixels.reshape(height, width, 4)
    finally:
        bpy.data.images.remove(image)


def lambert_point(albedo: float, power_w: float, distance_m: float, cos: float = 1.0) -> float:
    """Cycles' direct diffuse radiance from a point light (watts, metres)."""
    return albedo / math.pi * power_w / (4.0 * math.pi * distance_m**2) * cos


def render_passes(scene, path: Path) -> dict[str, np.ndarray]:
    """Render to an uncompressed multilayer EXR and read every channel back.

    Returns {'ViewLayer.Depth.Z': (H, W) float32, ...} with row 0 at the bottom.
    """
    import bpy

    settings = scene.render.image_settings
    settings.media_type = "MULTI_LAYER_IMAGE"
    settings.color_depth = "32"
    settings.exr_codec = "NONE"
    bpy.ops.render.render(write_still=False)
    bpy.data.images["Render Result"].save_render(str(path), scene=scene)
    return read_uncompressed_exr(path)


def _exr_header(data: bytes, pos: int) -> tuple[dict[str, bytes], int]:
    """One EXR header (attribute name -> raw value) and the position after it."""
    header = {}
    while data[pos] != 0:
        name_end = data.index(b"\0", pos)
        type_end = data.index(b"\0", name_end + 1)
        size = int.from_bytes(data[type_end + 1 : type_end + 5], "little")
        header[data[pos:name_end].decode()] = data[type_end + 5 : type_end + 5 + size]
        pos = type_end + 5 + size
    return header, pos + 1


def exr_attributes(path: Path) -> dict[str, bytes]:
    """The first header of an OpenEXR file: attribute name -> raw value (a string
    attribute's value is its bytes)."""
    return _exr_header(Path(path).read_bytes(), 8)[0]


def _exr_channels(chlist: bytes) -> list[str]:
    names, at = [], 0
    while chlist[at] != 0:
        end = chlist.index(b"\0", at)
        if int.from_bytes(chlist[end + 1 : end + 5], "little") != 2:
            raise ValueError("EXR channel is not 32-bit float")
        names.append(chlist[at:end].decode())
        at = end + 17
    return names


def read_uncompressed_exr(path: Path) -> dict[str, np.ndarray]:
    """Channels of an uncompressed scanline OpenEXR (single- or multi-part, FLOAT channels),
    as {name: (H, W) float32} with row 0 at the bottom."""
    data = Path(path).read_bytes()
    multipart = bool(int.from_bytes(data[4:8], "little") & 0x1000)
    headers, pos = [], 8
    while True:
        header, pos = _exr_header(data, pos)
        headers.append(header)
        if not multipart or data[pos] == 0:
            break
    pos += 1 if multipart else 0
    result = {}
    tables = []
    for header in headers:
        ymin, ymax = np.frombuffer(header["dataWindow"], np.int32)[[1, 3]]
        count = int(ymax - ymin + 1)
        tables.append(np.frombuffer(data, np.uint64, count, pos))
        pos += 8 * count
    for header, offsets in zip(headers, tables, strict=True):
        if header["compression"] != b"\0":
            raise ValueError(f"{path}: compressed EXR")
        channels = _exr_channels(header["channels"])
        xmin, _, xmax, _ = np.frombuffer(header["dataWindow"], np.int32)
        width, skip = int(xmax - xmin + 1), 12 if multipart else 8
        rows = [
            np.frombuffer(data, np.float32, width * len(channels), int(o) + skip) for o in offsets
        ]
        values = np.stack(rows).reshape(len(rows), len(channels), width)
        for i, name in enumerate(channels):
            result[name] = values[::-1, i, :]
    return result


def look_at(obj, target=(0.0, 0.0, 0.0)) -> None:
    """Rotate ``obj`` so its -Z axis points at ``target`` with +Y up (cameras, lights)."""
    from mathutils import Vector

    direction = Vector(target) - obj.location
    obj.rotation_euler = direction.to_track_quat("-Z", "Y").to_euler()


def use_cycles(scene, samples: int = 16) -> None:
    """Render ``scene`` with Cycles on the CPU: direct light only, no denoising, fixed samples."""
    scene.render.engine = "CYCLES"
    cycles = scene.cycles
    cycles.device, cycles.samples = "CPU", samples
    cycles.use_denoising, cycles.use_adaptive_sampling = False, False
    cycles.max_bounces = 0
    cycles.seed = 0


def white_world_reflectance(make_material, tmp_path: Path) -> tuple[np.ndarray, np.ndarray]:
    """The mean RGB (Whitted's, Cycles') of a plane of ``make_material()`` (made once the
    new scene has emptied the file) seen head on under a white world of strength 1."""
    scene = new_scene(engine="WHITTED", size=(8, 8))
    add_camera(scene, location=(0, 0, 5), type="ORTHO", ortho_scale=1.0)
    add_mesh(scene, "plane", make_material(), size=4.0)
    background = scene.world.node_tree.nodes["Background"]
    background.inputs["Color"].default_value = (1.0, 1.0, 1.0, 1.0)
    background.inputs["Strength"].default_value = 1.0
    scene.whitted.samples = 4
    whitted = render(scene, tmp_path / "whitted.exr")["rgba"][..., :3].mean(axis=(0, 1))
    use_cycles(scene, 256)
    scene.cycles.max_bounces = scene.cycles.glossy_bounces = 4
    cycles = render(scene, tmp_path / "cycles.exr")["rgba"][..., :3].mean(axis=(0, 1))
    return whitted, cycles


def block_image(name: str = "blocks", seed: int = 7):
    """A 4x4 float image of distinct random colours (Non-Color), packed: blocks big enough
    to compare renders inside them."""
    import bpy

    image = bpy.data.images.new(name, 4, 4, float_buffer=True)
    image.colorspace_settings.name = "Non-Color"  # before the pixels: it regenerates them
    rng = np.random.default_rng(seed)
    pixels = np.concatenate([rng.uniform(0.05, 1.0, (16, 3)), np.ones((16, 1))], axis=1)
    image.pixels.foreach_set(pixels.astype(np.float32).ravel())
    image.pack()
    return image


def use_box_filter(scene) -> None:
    """One-pixel box filter for both engines, so pixel footprints are the same in each."""
    scene.whitted.pixel_filter, scene.whitted.filter_width = "BOX", 1.0
    scene.cycles.pixel_filter_type, scene.cycles.filter_width = "BOX", 1.0


def edge_pixels(mask: np.ndarray) -> np.ndarray:
    """Pixels whose 3x3 neighbourhood is not uniform in a boolean mask."""
    padded = np.pad(mask, 1, mode="edge")
    h, w = mask.shape
    windows = [padded[dy : dy + h, dx : dx + w] for dy in range(3) for dx in range(3)]
    return np.any(np.stack(windows) != mask[None], axis=0)
