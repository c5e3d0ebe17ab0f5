"""Build the bundled sample scenes: ``.venv/bin/python sample_blends/make_samples.py [NAME ...]``.

Scenes are made the way an artist would for Cycles (Principled BSDF materials, Blender lights),
kept tiny (low-poly spheres, no modifiers, 320x240) and saved compressed next to this script.
"""

from __future__ import annotations

import importlib.util
import math
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

# isort: off
import bpy  # first: bmesh and mathutils exist once bpy is imported
import bmesh
from mathutils import Vector

# isort: on

HERE = Path(__file__).resolve().parent
Color = tuple[float, float, float]


def load_addon() -> None:
    """Register the Whitted add-on (the repository) so scenes can be saved with its engine."""
    spec = importlib.util.spec_from_file_location("whitted_cli", HERE.parent / "engine" / "cli.py")
    cli = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(cli)
    cli.load_addon()


def new_scene(world_color: Color, world_strength: float = 1.0) -> bpy.types.Scene:
    """An empty scene with the project's render settings and a uniform world."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.engine = "WHITTED"
    scene.render.resolution_x, scene.render.resolution_y = 320, 240
    scene.render.resolution_percentage = 100
    stamps = [
        p.identifier for p in scene.render.bl_rna.properties if p.identifier.startswith("use_stamp")
    ]
    for stamp in stamps:
        setattr(scene.render, stamp, False)  # no date or render time in images: re-renders match
    scene.cycles.samples = 64
    scene.cycles.use_denoising = False
    world = bpy.data.worlds.new("World")
    world.use_nodes = True
    background = world.node_tree.nodes["Background"]
    background.inputs["Color"].default_value = (*world_color, 1.0)
    background.inputs["Strength"].default_value = world_strength
    world.color = world_color
    scene.world = world
    return scene


def material(
    name: str,
    color: Color,
    metallic: float = 0.0,
    roughness: float = 0.5,
    transmission: float = 0.0,
    ior: float = 1.5,
) -> bpy.types.Material:
    """A Principled BSDF material, as built in the Shader editor."""
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    bsdf = mat.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (*color, 1.0)
    bsdf.inputs["Metallic"].default_value = metallic
    bsdf.inputs["Roughness"].default_value = roughness
    bsdf.inputs["Transmission Weight"].default_value = transmission
    bsdf.inputs["IOR"].default_value = ior
    mat.diffuse_color = (*color, 1.0)
    return mat


def mirror(name: str = "Mirror") -> bpy.types.Material:
    return material(name, (0.9, 0.9, 0.9), metallic=1.0, roughness=0.0)


def glass(name: str = "Glass") -> bpy.types.Material:
    return material(name, (1.0, 1.0, 1.0), roughness=0.0, transmission=1.0, ior=1.5)


def add_object(name: str, data: bpy.types.ID, location: Color = (0, 0, 0)) -> bpy.types.Object:
    obj = bpy.data.objects.new(name, data)
    obj.location = location
    bpy.context.scene.collection.objects.link(obj)
    return obj


def mesh_from_bmesh(name: str, build: Callable[[bmesh.types.BMesh], None]) -> bpy.types.Mesh:
    bm = bmesh.new()
    build(bm)
    mesh = bpy.data.meshes.new(name)
    bm.to_mesh(mesh)
    bm.free()
    return mesh


def sphere_mesh(name: str, radius: float, uvs: bool = False) -> bpy.types.Mesh:
    """A smooth-shaded 32x16 UV sphere, with its UV map when ``uvs``."""

    def build(bm: bmesh.types.BMesh) -> None:
        if uvs:
            bm.loops.layers.uv.new("UVMap")
        bmesh.ops.create_uvsphere(bm, u_segments=32, v_segments=16, radius=radius, calc_uvs=uvs)

    mesh = mesh_from_bmesh(name, build)
    mesh.shade_smooth()
    return mesh


def cube_mesh(name: str, size: float) -> bpy.types.Mesh:
    return mesh_from_bmesh(name, lambda bm: bmesh.ops.create_cube(bm, size=size))


def with_material(mesh: bpy.types.Mesh, *materials: bpy.types.Material) -> bpy.types.Mesh:
    for mat in materials:
        mesh.materials.append(mat)
    return mesh


def sphere(
    name: str, radius: float, location: Color, mat: bpy.types.Material, uvs: bool = False
) -> bpy.types.Object:
    return add_object(name, with_material(sphere_mesh(name, radius, uvs), mat), location)


def plane(name: str, size: float, location: Color, mat: bpy.types.Material) -> bpy.types.Object:
    mesh = mesh_from_bmesh(name, lambda bm: bmesh.ops.create_grid(bm, size=size / 2))
    return add_object(name, with_material(mesh, mat), location)


def checkerboard(
    name: str, squares: int, size: float, a: bpy.types.Material, b: bpy.types.Material
) -> bpy.types.Object:
    """A floor of squares x squares quads alternating between two materials (no texture)."""
    n = squares + 1
    xs = np.linspace(-size / 2, size / 2, n)
    gx, gy = np.meshgrid(xs, xs, indexing="ij")
    vertices = np.stack([gx.ravel(), gy.ravel(), np.zeros(n * n)], axis=1)
    i, j = np.meshgrid(np.arange(squares), np.arange(squares), indexing="ij")
    corner = (i * n + j).ravel()
    quads = np.stack([corner, corner + n, corner + n + 1, corner + 1], axis=1)
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(vertices.tolist(), [], quads.tolist())
    mesh.polygons.foreach_set("material_index", ((i + j) % 2).ravel().astype(np.int32))
    return add_object(name, with_material(mesh, a, b))


def camera(location: Color, target: Color, lens_mm: float = 35.0) -> bpy.types.Object:
    """The scene camera at ``location`` looking at ``target``."""
    data = bpy.data.cameras.new("Camera")
    data.lens = lens_mm
    obj = add_object("Camera", data, location)
    aim(obj, target)
    bpy.context.scene.camera = obj
    return obj


def aim(obj: bpy.types.Object, target: Color) -> None:
    """Point the object's -Z axis (cameras, lights) at ``target``."""
    direction = Vector(target) - Vector(obj.location)
    obj.rotation_euler = direction.to_track_quat("-Z", "Y").to_euler()


def light(kind: str, location: Color, target: Color = (0, 0, 0), **settings) -> bpy.types.Object:
    """A Blender light of ``kind`` aimed at ``target``; settings are Light properties."""
    data = bpy.data.lights.new(kind.title(), kind)
    for key, value in settings.items():
        setattr(data, key, value)
    obj = add_object(kind.title(), data, location)
    aim(obj, target)
    return obj


def save(name: str) -> None:
    scene = bpy.context.scene
    scene.render.filepath = f"//render/{name}_####"
    bpy.context.preferences.filepaths.save_version = 0  # no .blend1 backups
    bpy.ops.wm.save_as_mainfile(filepath=str(HERE / f"{name}.blend"), compress=True)


def whitted_1980() -> None:
    """Whitted's 1980 picture: checkerboard floor, a glass sphere before a mirror sphere."""
    new_scene((0.04, 0.1, 0.3))
    red, yellow = material("Red", (0.8, 0.05, 0.02)), material("Yellow", (0.85, 0.75, 0.05))
    checkerboard("Floor", 12, 12.0, red, yellow)
    for obj in (
        sphere("MirrorSphere", 1.0, (1.2, 2.5, 1.4), mirror()),
        sphere("GlassSphere", 0.9, (-0.5, 0.3, 1.3), glass()),
    ):
        obj.whitted.analytic_sphere = True  # Whitted traces exact spheres; Cycles the mesh
    camera((0.0, -7.5, 2.6), (0.2, 1.0, 1.1), lens_mm=35.0)
    light("POINT", (-3.0, -3.0, 6.0), energy=1500.0, shadow_soft_size=0.0)
    light("SUN", (2, -2, 5), energy=1.0, angle=0.0)
    save("whitted_1980")


def cornell_box() -> None:
    """A diffuse box (red left wall, green right wall) lit by a square area light."""
    new_scene((0.0, 0.0, 0.0), 0.0)
    white = material("White", (0.73, 0.73, 0.73), roughness=1.0)
    red, green = (
        material("Red", (0.63, 0.06, 0.05), roughness=1.0),
        material("Green", (0.12, 0.45, 0.09), roughness=1.0),
    )
    half = 1.0
    walls = [
        ("Floor", (0, 0, 0), (0, 0, 0), white),
        ("Ceiling", (0, 0, 2 * half), (math.pi, 0, 0), white),
        ("Back", (0, half, half), (math.pi / 2, 0, 0), white),
        ("Left", (-half, 0, half), (0, math.pi / 2, 0), red),
        ("Right", (half, 0, half), (0, -math.pi / 2, 0), green),
    ]
    for name, location, rotation, mat in walls:
        plane(name, 2 * half, location, mat).rotation_euler = rotation
    tall = add_object(
        "TallBlock", with_material(cube_mesh("TallBlock", 1.0), white), (-0.35, 0.3, 0.6)
    )
    tall.scale = (0.55, 0.55, 1.2)
    tall.rotation_euler = (0, 0, math.radians(20))
    short = add_object(
        "ShortBlock", with_material(cube_mesh("ShortBlock", 0.6), white), (0.4, -0.3, 0.3)
    )
    short.rotation_euler = (0, 0, math.radians(-18))
    camera((0.0, -3.2, half), (0.0, 0.0, half), lens_mm=35.0)
    light("AREA", (0, 0, 2 * half - 0.01), (0, 0, 0), energy=40.0, size=0.5)
    save("cornell_box")


def light_scene(kind: str, **settings) -> None:
    """A grey floor, a sphere and a cube under one light of ``kind``."""
    new_scene((0.05, 0.05, 0.05))
    plane("Floor", 10.0, (0, 0, 0), material("Floor", (0.8, 0.8, 0.8), roughness=1.0))
    sphere("Sphere", 0.7, (-0.8, 0.3, 0.7), material("Blue", (0.1, 0.25, 0.8)))
    cube = add_object(
        "Cube",
        with_material(cube_mesh("Cube", 1.0), material("Orange", (0.8, 0.35, 0.05))),
        (0.9, -0.2, 0.5),
    )
    cube.rotation_euler = (0, 0, math.radians(30))
    camera((0.0, -6.0, 3.0), (0.0, 0.0, 0.5), lens_mm=40.0)
    light(kind, (2.0, -2.0, 4.0), (0.0, 0.0, 0.3), **settings)
    save(f"light_{kind.lower()}")


def smooth_instances() -> None:
    """A smooth-shaded sphere and a flat cube in a collection, instanced on a 3x3 grid."""
    new_scene((0.2, 0.22, 0.25))
    plane("Floor", 12.0, (0, 0, 0), material("Floor", (0.7, 0.7, 0.7), roughness=1.0))
    source = bpy.data.collections.new("Props")
    ball = bpy.data.objects.new(
        "Ball",
        with_material(sphere_mesh("Ball", 0.4), material("Teal", (0.05, 0.5, 0.45), roughness=0.3)),
    )
    ball.location = (0, 0, 0.4)
    block = bpy.data.objects.new(
        "Block", with_material(cube_mesh("Block", 0.3), material("Plum", (0.45, 0.1, 0.4)))
    )
    block.location = (0.45, 0.0, 0.15)
    source.objects.link(ball)
    source.objects.link(block)
    for row in range(3):
        for column in range(3):
            instance = bpy.data.objects.new(f"Props.{row}{column}", None)
            instance.instance_type = "COLLECTION"
            instance.instance_collection = source
            instance.location = (1.6 * (column - 1), 1.6 * (row - 1), 0)
            instance.rotation_euler = (0, 0, math.radians(40 * (row * 3 + column)))
            bpy.context.scene.collection.objects.link(instance)
    camera((0.0, -6.5, 4.0), (0.0, 0.0, 0.3), lens_mm=35.0)
    light("SUN", (3, -3, 6), (0, 0, 0), energy=3.0, angle=math.radians(2.0))
    light("POINT", (-3.0, -2.0, 3.0), energy=300.0, shadow_soft_size=0.1)
    save("smooth_instances")


def focus_and_motion() -> None:
    """Depth of field and motion blur: three balls receding along a checkerboard, the camera
    focused on the middle one at f/0.3 (50 mm), a red ball rolling across behind it."""
    new_scene((0.3, 0.35, 0.45), 0.6)
    scene = bpy.context.scene
    ivory, slate = material("Ivory", (0.8, 0.78, 0.7)), material("Slate", (0.1, 0.12, 0.15))
    checkerboard("Floor", 16, 24.0, ivory, slate)
    coral, gold = material("Coral", (0.85, 0.3, 0.2), 0.0, 0.3), material("Gold", (0.9, 0.65, 0.1))
    sphere("NearBall", 0.5, (-1.1, -4.2, 0.5), coral)
    middle = sphere("FocusBall", 0.5, (0.0, 0.0, 0.5), gold)
    sphere("FarBall", 0.5, (2.2, 6.0, 0.5), material("Teal", (0.05, 0.5, 0.45), 0.0, 0.3))
    rolling = sphere("RollingBall", 0.35, (0.0, 0.0, 0.35), material("Red", (0.8, 0.05, 0.05)))
    for frame, x in ((0, -2.6), (2, 0.2)):  # Bezier keys, as an artist's would be
        rolling.location = (x, 1.8, 0.35)
        rolling.keyframe_insert("location", frame=frame)
    scene.frame_set(1)
    cam = camera((0.6, -8.0, 1.2), (0.1, 0.0, 0.6), lens_mm=50.0)
    cam.data.dof.use_dof = True
    cam.data.dof.focus_object = middle
    cam.data.dof.aperture_fstop = 0.3
    cam.data.dof.aperture_blades = 6
    scene.render.use_motion_blur = True
    scene.render.motion_blur_shutter = 0.5
    scene.whitted.samples, scene.whitted.shutter_instants = 16, 32
    light("SUN", (3, -4, 6), (0, 0, 0), energy=3.0, angle=math.radians(3.0))
    light("POINT", (-3.0, -4.0, 3.0), energy=400.0, shadow_soft_size=0.2)
    save("focus_and_motion")


def textured_material(name: str, texture_type: str, roughness: float = 0.5):
    """A Principled BSDF whose Base Color comes from a new texture node; returns both."""
    mat = material(name, (0.8, 0.8, 0.8), roughness=roughness)
    nodes = mat.node_tree.nodes
    texture = nodes.new(texture_type)
    mat.node_tree.links.new(texture.outputs["Color"], nodes["Principled BSDF"].inputs["Base Color"])
    return mat, texture


def textured() -> None:
    """Textures: a checker-textured floor (object coordinates through a turned Mapping), an
    image-textured globe (Blender's generated colour grid on its UV map) and a mirror ball
    that shows both."""
    new_scene((0.25, 0.28, 0.33), 0.5)
    floor_mat, checker = textured_material("CheckerFloor", "ShaderNodeTexChecker", 0.8)
    checker.inputs["Color1"].default_value = (0.75, 0.72, 0.65, 1.0)
    checker.inputs["Color2"].default_value = (0.12, 0.2, 0.3, 1.0)
    checker.inputs["Scale"].default_value = 1.0
    nodes, links = floor_mat.node_tree.nodes, floor_mat.node_tree.links
    coords, mapping = nodes.new("ShaderNodeTexCoord"), nodes.new("ShaderNodeMapping")
    mapping.inputs["Rotation"].default_value = (0.0, 0.0, math.radians(20.0))
    links.new(coords.outputs["Object"], mapping.inputs["Vector"])
    links.new(mapping.outputs["Vector"], checker.inputs["Vector"])
    plane("Floor", 16.0, (0, 0, 0), floor_mat)
    globe_mat, image_node = textured_material("Globe", "ShaderNodeTexImage", 0.4)
    grid = bpy.data.images.new("ColorGrid", 1024, 512)
    grid.generated_type = "COLOR_GRID"
    image_node.image = grid
    sphere("Globe", 1.0, (-0.9, 0.0, 1.0), globe_mat, uvs=True)
    sphere("MirrorBall", 0.7, (1.2, 0.9, 0.7), mirror())
    camera((1.0, -6.5, 2.6), (0.0, 0.3, 0.8), lens_mm=40.0)
    light("SUN", (3, -4, 6), (0, 0, 0), energy=3.0, angle=math.radians(2.0))
    light("POINT", (-3.0, -3.0, 3.0), energy=300.0, shadow_soft_size=0.1)
    bpy.context.scene.whitted.samples = 16
    save("textured")


def hair() -> None:
    """A furry ball on a floor: 2000 hair particles of Principled Hair (melanin), 0.35 m
    long with interpolated children, under a soft area light and a low sun."""
    new_scene((0.2, 0.22, 0.25), 0.5)
    plane("Floor", 10.0, (0, 0, 0), material("Floor", (0.6, 0.6, 0.6), roughness=0.8))
    fur = bpy.data.materials.new("Fur")
    nodes, links = fur.node_tree.nodes, fur.node_tree.links
    nodes.remove(nodes["Principled BSDF"])
    shader = nodes.new("ShaderNodeBsdfHairPrincipled")
    shader.parametrization = "MELANIN"
    shader.inputs["Melanin"].default_value = 0.5
    shader.inputs["Melanin Redness"].default_value = 0.6
    links.new(shader.outputs[0], nodes["Material Output"].inputs["Surface"])
    ball = sphere("Ball", 0.6, (0.0, 0.0, 0.6), material("Skin", (0.55, 0.35, 0.25)))
    ball.data.materials.append(fur)
    ball.modifiers.new("Fur", "PARTICLE_SYSTEM")
    settings = ball.particle_systems[0].settings
    settings.type, settings.count, settings.hair_length = "HAIR", 2000, 0.35
    settings.material = 2
    settings.radius_scale, settings.root_radius, settings.tip_radius = 0.01, 1.0, 0.2
    settings.use_advanced_hair = True
    settings.brownian_factor = 0.03
    settings.child_type = "INTERPOLATED"
    settings.child_percent = settings.rendered_child_count = 2
    camera((0.0, -4.0, 1.6), (0.0, 0.0, 0.6), lens_mm=50.0)
    light("AREA", (-2.0, -2.5, 3.5), (0.0, 0.0, 0.6), energy=300.0, size=1.5)
    light("SUN", (3, -1, 2), (0, 0, 0.6), energy=1.5, angle=math.radians(2.0))
    save("hair")


SCENES: dict[str, Callable[[], None]] = {
    "whitted_1980": whitted_1980,
    "cornell_box": cornell_box,
    "light_point": lambda: light_scene("POINT", energy=800.0, shadow_soft_size=0.0),
    "light_spot": lambda: light_scene(
        "SPOT", energy=1000.0, spot_size=math.radians(45.0), spot_blend=0.3, shadow_soft_size=0.0
    ),
    "light_sun": lambda: light_scene("SUN", energy=3.0, angle=0.0),
    "light_area": lambda: light_scene(
        "AREA", energy=200.0, shape="RECTANGLE", size=1.5, size_y=0.75
    ),
    "smooth_instances": smooth_instances,
    "focus_and_motion": focus_and_motion,
    "textured": textured,
    "hair": hair,
}


def main() -> None:
    """Build every scene, or those named on the command line."""
    load_addon()
    names = sys.argv[1:] or list(SCENES)
    for name in names:
        SCENES[name]()


if __name__ == "__main__":
    main()
