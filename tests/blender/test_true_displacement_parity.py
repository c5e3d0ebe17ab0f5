"""True displacement against Cycles: Displacement Only and Displacement and Bump move a
subdivided mesh's vertices as Cycles does, and shade it as Cycles shades it."""

from __future__ import annotations

import math

import blender_support as bs
import bpy
import numpy as np
import pytest
from test_displacement_bump import _displaced


def _grid_scene(tmp_path, method: str, space: str, smooth: bool, scale):
    """A 48 x 48 grid displaced by the waves (scale 0.3), turned 30 degrees and scaled by
    ``scale``, seen at a slant under a sun 40 degrees off the vertical."""
    scene = bs.new_scene(engine="WHITTED", size=(64, 48))
    camera = bs.add_camera(scene, location=(0, -6, 2.5))
    bs.look_at(camera, (0, 0, 0))
    sun = bs.add_light(scene, "SUN", (0, 0, 5), energy=3.0, angle=0.0)
    sun.rotation_euler = (0.0, math.radians(40.0), 0.0)
    material = _displaced(tmp_path, 0.3, space)
    material.displacement_method = method
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=48, y_subdivisions=48, size=4.0)
    grid = bpy.context.object
    grid.data.materials.append(material)
    grid.rotation_euler = (0.0, 0.0, math.radians(30.0))
    grid.scale = scale
    if smooth:
        bpy.ops.object.shade_smooth()
    scene.whitted.samples = 16
    bs.use_box_filter(scene)
    return scene


def _noise_scene(eye, scale: float):
    """A 64 x 64 scene on transparent film seen from ``eye`` toward the origin under a sun,
    and a rough material moved (Displacement Only) by a noise of its object coordinates
    times ``scale``, for the object the caller adds."""
    scene = bs.new_scene(engine="WHITTED", size=(64, 64))
    scene.render.film_transparent = True
    camera = bs.add_camera(scene, location=eye)
    bs.look_at(camera, (0, 0, 0))
    sun = bs.add_light(scene, "SUN", (0, 0, 5), energy=3.0, angle=0.0)
    sun.rotation_euler = (math.radians(30.0), math.radians(40.0), 0.0)
    material, nodes, links, _ = bs.rough_principled("noisy")
    noise = nodes.new("ShaderNodeTexNoise")
    noise.inputs["Scale"].default_value = 3.0
    links.new(nodes.new("ShaderNodeTexCoord").outputs["Object"], noise.inputs["Vector"])
    displacement = nodes.new("ShaderNodeDisplacement")
    displacement.inputs["Scale"].default_value = scale
    links.new(noise.outputs["Fac"], displacement.inputs["Height"])
    links.new(displacement.outputs[0], nodes["Material Output"].inputs["Displacement"])
    material.displacement_method = "DISPLACEMENT"
    scene.whitted.samples = 16
    bs.use_box_filter(scene)
    return scene, material


def _renders(scene, tmp_path) -> tuple[np.ndarray, np.ndarray]:
    whitted = bs.render(scene, tmp_path / "whitted.exr")["rgba"]
    bs.use_cycles(scene, 64)
    return whitted, bs.render(scene, tmp_path / "cycles.exr")["rgba"]


@pytest.mark.parametrize(
    "method, space, smooth, scale",
    [
        ("DISPLACEMENT", "OBJECT", True, (1.0, 1.0, 1.0)),
        ("DISPLACEMENT", "OBJECT", True, (1.0, 1.0, 1.5)),
        ("DISPLACEMENT", "WORLD", True, (1.0, 1.0, 1.5)),
        ("DISPLACEMENT", "OBJECT", False, (1.0, 1.0, 1.5)),
        ("BOTH", "OBJECT", True, (1.0, 1.0, 1.0)),
        ("BOTH", "OBJECT", False, (1.0, 1.0, 1.0)),
        ("BOTH", "OBJECT", True, (1.0, 1.0, 1.5)),  # Cycles bends it in object space
        ("BOTH", "WORLD", True, (1.0, 1.0, 1.5)),
    ],
)
def test_a_displaced_grid_shades_as_in_cycles(addon, tmp_path, method, space, smooth, scale):
    """The lit slopes and the shadows the waves cast on each other: the mean within 1 %,
    90 % of pixels within 4 % (of at least 0.01)."""
    whitted, cycles = _renders(_grid_scene(tmp_path, method, space, smooth, scale), tmp_path)
    w, c = whitted[..., 0], cycles[..., 0]
    assert (c < 0.01).mean() > 0.2 and np.ptp(c) > 0.5  # shadows and slopes show
    error = np.abs(w - c) / np.maximum(c, 0.01)
    assert abs(w.mean() - c.mean()) < 0.01 * c.mean(), (w.mean(), c.mean())
    assert np.quantile(error, 0.9) < 0.04, np.quantile(error, 0.9)


def test_a_displaced_sphere_shows_cycles_silhouette(addon, tmp_path):
    """An icosphere displaced by a noise of its object coordinates: its outline (alpha on
    transparent film) and its shading agree with Cycles; the lit side within 4 % (90 % of
    pixels), everywhere within 0.02 (90 %). Near the terminator (below 0.1) the bumps'
    shadows on each other differ more: Cycles lifts shadow rays off smooth faceted surfaces
    by its own shadow-terminator offset."""
    scene, material = _noise_scene((0.0, -6.0, 0.5), 0.4)
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=5, radius=1.0)
    sphere = bpy.context.object
    sphere.data.materials.append(material)
    bpy.ops.object.shade_smooth()
    sphere.rotation_euler = (0.3, 0.2, 0.1)
    whitted, cycles = _renders(scene, tmp_path)
    outline = np.abs(whitted[..., 3] - cycles[..., 3])
    assert outline.sum() < 0.02 * cycles[..., 3].sum(), (outline.sum(), cycles[..., 3].sum())
    inside = (whitted[..., 3] > 0.99) & (cycles[..., 3] > 0.99)
    w, c = whitted[..., 0][inside], cycles[..., 0][inside]
    assert abs(w.mean() - c.mean()) < 0.01 * c.mean(), (w.mean(), c.mean())
    lit = c >= 0.1
    assert np.quantile(np.abs(w - c)[lit] / c[lit], 0.9) < 0.04
    assert np.quantile(np.abs(w - c), 0.9) < 0.02


@pytest.mark.parametrize("shading, worst", [("flat", 0.04), ("smooth", 0.02), ("by_angle", 0.02)])
def test_a_displaced_cube_keeps_its_sharp_edges_as_in_cycles(addon, tmp_path, shading, worst):
    """A cube cut 15 times, displaced by a noise of its object coordinates: flat, smooth
    (one normal per vertex) and smooth by angle (split normals keep the cube's edges
    sharp) shade as in Cycles: the mean within 1 %, 90 % of pixels within 0.02 (0.04 when
    flat: facets a pixel or two wide alias differently under the two samplers)."""
    scene, material = _noise_scene((4.0, -5.0, 3.5), 0.3)
    bpy.ops.mesh.primitive_cube_add(size=2)
    cube = bpy.context.object
    bpy.ops.object.mode_set(mode="EDIT")
    bpy.ops.mesh.subdivide(number_cuts=15)
    bpy.ops.object.mode_set(mode="OBJECT")
    cube.data.materials.append(material)
    if shading == "smooth":
        bpy.ops.object.shade_smooth()
    elif shading == "by_angle":
        bpy.ops.object.shade_smooth_by_angle(angle=math.radians(30.0))
    whitted, cycles = _renders(scene, tmp_path)
    assert np.abs(whitted[..., 3] - cycles[..., 3]).sum() < 0.02 * cycles[..., 3].sum()
    inside = (whitted[..., 3] > 0.99) & (cycles[..., 3] > 0.99)
    w, c = whitted[..., 0][inside], cycles[..., 0][inside]
    assert abs(w.mean() - c.mean()) < 0.01 * c.mean(), (w.mean(), c.mean())
    assert np.quantile(np.abs(w - c), 0.9) < worst, np.quantile(np.abs(w - c), 0.9)


def test_a_displaced_emitter_lights_the_floor_from_where_it_was_moved_as_in_cycles(addon, tmp_path):
    """A glowing grid facing down 2 m over a floor, hidden from the camera, its vertices
    moved up to 1 m down by the waves: the floor under it is lit as in Cycles (the
    emitter's light triangles move with it; left where they were, its own surface would
    block them)."""
    scene = bs.new_scene(engine="WHITTED", size=(48, 48))
    bs.add_camera(scene, location=(0, 0, 6), type="ORTHO", ortho_scale=6.0)
    bs.add_mesh(scene, "plane", bs.rough_principled("floor")[0], size=6.0)
    glow = _displaced(tmp_path, 1.0)
    glow.displacement_method = "DISPLACEMENT"
    glow.node_tree.nodes["Displacement"].inputs["Midlevel"].default_value = 0.0
    shader = glow.node_tree.nodes["Principled BSDF"]
    shader.inputs["Emission Color"].default_value = (1.0, 1.0, 1.0, 1.0)
    shader.inputs["Emission Strength"].default_value = 5.0
    shader.inputs["Base Color"].default_value = (0.0, 0.0, 0.0, 1.0)
    bpy.ops.mesh.primitive_grid_add(
        x_subdivisions=32, y_subdivisions=32, size=1.0, location=(0, 0, 2), rotation=(math.pi, 0, 0)
    )
    emitter = bpy.context.object
    emitter.data.materials.append(glow)
    emitter.visible_camera = False
    scene.whitted.samples = 64
    bs.use_box_filter(scene)
    whitted, cycles = _renders(scene, tmp_path)
    w, c = whitted[..., 0], cycles[..., 0]
    assert abs(w.mean() - c.mean()) < 0.02 * c.mean(), (w.mean(), c.mean())
    centre = (slice(20, 28), slice(20, 28))
    assert abs(w[centre].mean() - c[centre].mean()) < 0.02 * c[centre].mean()


def test_the_viewport_builds_new_triangles_when_a_displacement_changes(addon, tmp_path):
    """The viewport keeps its Embree scenes while the meshes stay the same; a displacement
    that moves vertices is part of the geometry too: a new Scale is other triangles, a
    new base colour is not."""
    from whitted.engine.sync import sync_scene
    from whitted.engine.viewport import same_geometry

    scene = _grid_scene(tmp_path, "DISPLACEMENT", "OBJECT", True, (1.0, 1.0, 1.0))
    material = bpy.data.materials["displaced"]

    def synced():
        scene.update_tag()
        return sync_scene(bpy.context.evaluated_depsgraph_get())[0]

    before = synced()
    material.node_tree.nodes["Principled BSDF"].inputs["Base Color"].default_value = (1, 0, 0, 1)
    recoloured = synced()
    material.node_tree.nodes["Displacement"].inputs["Scale"].default_value = 0.8
    rescaled = synced()
    assert same_geometry(recoloured, before)
    assert not same_geometry(rescaled, recoloured)


def test_a_displaced_holdout_clears_the_film_where_its_moved_surface_is(addon, tmp_path):
    """A grid moved by the waves (scale 0.6) seen edge-on before a wall, as a holdout on
    transparent film: the clear pixels follow its displaced outline, as in Cycles."""
    scene = bs.new_scene(engine="WHITTED", size=(64, 48))
    scene.render.film_transparent = True
    camera = bs.add_camera(scene, location=(0, -8, 0.3))
    bs.look_at(camera, (0, 0, 0.3))
    bs.add_light(scene, "SUN", (0, 0, 5), energy=3.0, angle=0.0)
    material = _displaced(tmp_path, 0.6)
    material.displacement_method = "DISPLACEMENT"
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=48, y_subdivisions=48, size=4.0)
    grid = bpy.context.object
    grid.data.materials.append(material)
    grid.is_holdout = True
    bpy.ops.mesh.primitive_plane_add(size=30, location=(0, 6, 0), rotation=(math.pi / 2, 0, 0))
    scene.whitted.samples = 16
    bs.use_box_filter(scene)
    whitted, cycles = _renders(scene, tmp_path)
    clear_w, clear_c = whitted[..., 3] < 0.5, cycles[..., 3] < 0.5
    assert clear_c.sum() > 100
    assert (clear_w ^ clear_c).sum() <= 0.05 * clear_c.sum(), (
        (clear_w ^ clear_c).sum(),
        clear_c.sum(),
    )
