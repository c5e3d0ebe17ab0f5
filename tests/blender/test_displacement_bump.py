"""A material's displacement renders as Cycles' Bump Only method renders it: a bump every
shader of the material starts from, scaled with the object in object space."""

from __future__ import annotations

import math

import blender_support as bs
import bpy
import numpy as np
import pytest
from test_textured_materials import _write_png

SIZE = 48


def _waves(tmp_path):
    """A Non-Color image of waves along u (heights in [0, 1])."""
    u = (np.arange(64) + 0.5) / 64
    height = 0.5 + 0.5 * np.sin(2 * np.pi * 2 * u)[None, :].repeat(8, axis=0)
    rgba = np.concatenate(
        [np.round(height[..., None].repeat(3, -1) * 255), np.full((8, 64, 1), 255)], -1
    )
    _write_png(tmp_path / "waves.png", rgba)
    image = bpy.data.images.load(str(tmp_path / "waves.png"))
    image.colorspace_settings.name = "Non-Color"
    return image


def _displaced(tmp_path, scale: float, space: str = "OBJECT", bump: float = 0.0):
    """A rough grey Principled material displaced by waves along u through a Displacement
    node (midlevel 0.5); with ``bump`` a Bump node of that distance, fed by the same waves
    turned a quarter period, also bends the Principled's normal."""
    material, nodes, links, shader = bs.rough_principled("displaced")
    image = nodes.new("ShaderNodeTexImage")
    image.image = _waves(tmp_path)
    displacement = nodes.new("ShaderNodeDisplacement")
    displacement.space = space
    displacement.inputs["Scale"].default_value = scale
    links.new(image.outputs["Color"], displacement.inputs["Height"])
    links.new(displacement.outputs["Displacement"], nodes["Material Output"].inputs["Displacement"])
    if bump:
        turned = nodes.new("ShaderNodeTexImage")
        turned.image = image.image
        mapping = nodes.new("ShaderNodeMapping")
        mapping.inputs["Location"].default_value = (0.125, 0.0, 0.0)
        coordinates = nodes.new("ShaderNodeTexCoord")
        links.new(coordinates.outputs["UV"], mapping.inputs["Vector"])
        links.new(mapping.outputs["Vector"], turned.inputs["Vector"])
        node = nodes.new("ShaderNodeBump")
        node.inputs["Distance"].default_value = bump
        links.new(turned.outputs["Color"], node.inputs["Height"])
        links.new(node.outputs["Normal"], shader.inputs["Normal"])
    return material


def _lit_plane(make_material, scale=(2.0, 2.0, 1.0)):
    """A 4 m plane (a 2 m plane scaled by ``scale``) of the material ``make_material()``
    makes (after the new scene, which empties the file), under a sun 40 degrees off the
    view across the waves, seen from above."""
    scene = bs.new_scene(engine="WHITTED", size=(SIZE, SIZE))
    material = make_material()
    bs.add_camera(scene, location=(0, 0, 5), type="ORTHO", ortho_scale=4.0)
    sun = bs.add_light(scene, "SUN", (0, 0, 5), energy=3.0, angle=0.0)
    sun.rotation_euler = (0.0, math.radians(40.0), 0.0)
    plane = bs.add_mesh(scene, "plane", material, size=2.0)
    plane.scale = scale
    scene.whitted.samples = 16
    bs.use_box_filter(scene)
    return scene


def _against_cycles(scene, tmp_path) -> tuple[np.ndarray, np.ndarray]:
    whitted = bs.render(scene, tmp_path / "whitted.exr")["rgba"][..., 0]
    bs.use_cycles(scene, 64)
    cycles = bs.render(scene, tmp_path / "cycles.exr")["rgba"][..., 0]
    return whitted, cycles


def _assert_close(whitted, cycles) -> None:
    """Within 2 % (median) and 5 % (90 % of pixels), as the Bump node's parity test."""
    assert np.ptp(cycles) > 0.2 * cycles.mean()  # the waves show
    error = np.abs(whitted - cycles) / np.maximum(cycles, 1e-3)
    assert np.median(error) < 0.02 and np.quantile(error, 0.9) < 0.05, (
        np.median(error),
        np.quantile(error, 0.9),
    )


@pytest.mark.parametrize(
    "space, scale, object_scale",
    [
        ("WORLD", 0.2, (2.0, 2.0, 1.0)),
        ("OBJECT", 0.2, (2.0, 2.0, 1.0)),  # scaled 1 along the normal: as in world space
        ("OBJECT", 0.1, (2.0, 2.0, 2.0)),  # scaled 2 along the normal: twice as far
        ("OBJECT", 0.05, (2.0, 2.0, 4.0)),  # only along the normal
    ],
)
def test_a_displacement_shades_as_cycles_bump_only_method(
    addon, tmp_path, space, scale, object_scale
):
    scene = _lit_plane(lambda: _displaced(tmp_path, scale, space), object_scale)
    _assert_close(*_against_cycles(scene, tmp_path))


def test_a_bump_node_bends_the_displaced_normal_further_as_in_cycles(addon, tmp_path):
    scene = _lit_plane(lambda: _displaced(tmp_path, 0.2, bump=0.1))
    _assert_close(*_against_cycles(scene, tmp_path))


def test_a_normal_map_starts_from_the_undisplaced_normal_as_in_cycles(addon, tmp_path):
    """Cycles' tangent-space normal map reads the mesh's interpolated normal, not the one
    the displacement set: a flat normal map image on a displaced material shows no waves."""
    _write_png(tmp_path / "flat.png", np.array([[[128, 128, 255, 255]] * 4] * 4, float))

    def flat_mapped():
        material = _displaced(tmp_path, 0.2)
        nodes, links = material.node_tree.nodes, material.node_tree.links
        image = nodes.new("ShaderNodeTexImage")
        image.image = bpy.data.images.load(str(tmp_path / "flat.png"))
        image.image.colorspace_settings.name = "Non-Color"
        flat = nodes.new("ShaderNodeNormalMap")
        links.new(image.outputs["Color"], flat.inputs["Color"])
        links.new(flat.outputs["Normal"], nodes["Principled BSDF"].inputs["Normal"])
        return material

    scene = _lit_plane(flat_mapped)
    whitted, cycles = _against_cycles(scene, tmp_path)
    assert np.ptp(cycles) < 0.02 * cycles.mean()
    assert np.abs(whitted - cycles).max() < 0.02 * cycles.mean()


def test_a_displacement_reads_as_a_height_texture_with_its_scale_and_space(addon, tmp_path):
    from whitted.engine.sync.materials import MaterialTable

    table = MaterialTable([])
    row = table.rows[table.row_of(_displaced(tmp_path, 0.3, "WORLD"))]
    assert row["displacement_texture"] >= 0 and row["bump_texture"] == -1
    assert row["displacement_scale"] == pytest.approx(0.3) and not row["displacement_object"]


def test_a_flat_displacement_is_left_out_and_an_unread_one_noted(addon, tmp_path):
    from whitted.engine.sync.materials import MaterialTable

    flat, nodes, _, _ = bs.rough_principled("flat")
    node = nodes.new("ShaderNodeDisplacement")
    flat.node_tree.links.new(node.outputs[0], nodes["Material Output"].inputs["Displacement"])
    vector, nodes, _, _ = bs.rough_principled("vector")
    node = nodes.new("ShaderNodeVectorDisplacement")
    vector.node_tree.links.new(node.outputs[0], nodes["Material Output"].inputs["Displacement"])
    notes: list[str] = []
    table = MaterialTable(notes)
    assert table.rows[table.row_of(flat)]["displacement_texture"] == -1
    assert table.rows[table.row_of(vector)]["displacement_texture"] == -1
    assert any("displacement from Vector Displacement is not read" in n for n in notes), notes


@pytest.mark.parametrize("method, code", [("BUMP", 0), ("DISPLACEMENT", 1), ("BOTH", 2)])
def test_the_displacement_method_and_midlevel_are_read(addon, tmp_path, method, code):
    from whitted.engine.sync.materials import MaterialTable

    material = _displaced(tmp_path, 0.2)
    material.displacement_method = method
    material.node_tree.nodes["Displacement"].inputs["Midlevel"].default_value = 0.3
    table = MaterialTable([])
    row = table.rows[table.row_of(material)]
    assert row["displacement_method"] == code
    assert row["displacement_midlevel"] == pytest.approx(0.3)


def test_an_analytic_sphere_notes_that_it_is_not_displaced(addon, tmp_path):
    from whitted.engine.sync import sync_scene

    scene = bs.new_scene(size=(16, 16))
    bs.add_camera(scene)
    ball = bs.add_mesh(scene, "uv_sphere", _displaced(tmp_path, 0.2))
    ball.whitted.analytic_sphere = True
    notes: list[str] = []
    synced, _ = sync_scene(bpy.context.evaluated_depsgraph_get(), notes=notes)
    assert len(synced.spheres.radii) == 1
    assert any("displacement is ignored" in note for note in notes), notes


def test_a_custom_material_keeps_its_node_trees_displacement(addon, tmp_path):
    """The Whitted panel's coefficients shade; the node tree still shapes the surface."""
    from whitted.engine.sync.materials import MaterialTable

    material = _displaced(tmp_path, 0.2)
    material.whitted.source = "CUSTOM"
    table = MaterialTable([])
    row = table.rows[table.row_of(material)]
    assert row["displacement_texture"] >= 0 and row["displacement_scale"] == pytest.approx(0.2)


def test_a_constant_height_that_would_move_every_vertex_is_noted(addon):
    from whitted.engine.sync.materials import MaterialTable

    material, nodes, _, _ = bs.rough_principled("inflated")
    node = nodes.new("ShaderNodeDisplacement")
    node.inputs["Height"].default_value = 1.0
    material.node_tree.links.new(node.outputs[0], nodes["Material Output"].inputs["Displacement"])
    material.displacement_method = "DISPLACEMENT"
    notes: list[str] = []
    table = MaterialTable(notes)
    assert table.rows[table.row_of(material)]["displacement_texture"] == -1
    assert any("would move every vertex by 0.005" in note for note in notes), notes
