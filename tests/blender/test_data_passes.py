"""The Mist, Position, Object Index and Material Index passes through Blender, against
Cycles 5.3 rendering the same scene."""

from __future__ import annotations

import blender_support as bs
import numpy as np
import pytest

PASSES = ("Mist.Z", "Object Index.X", "Material Index.X", "Position.X", "Position.Y", "Position.Z")


def fogged_scene(engine: str):
    """A floor (object index 3, material index 5) 10 m below a perspective camera and a
    half-transparent cube (object index 7) 5 to 7 m from it; mist from 5 m over 10 m."""
    import bpy

    scene = bs.new_scene(engine, (40, 20))
    if engine == "CYCLES":
        bs.use_cycles(scene, 16)
    bs.add_camera(scene, location=(0.0, 0.0, 10.0))
    floor_material = bs.principled("floor", Base_Color=(0.5, 0.5, 0.5, 1.0))
    floor_material.pass_index = 5
    bs.add_mesh(scene, "plane", floor_material, size=20.0).pass_index = 3
    half = bs.principled("half", Alpha=0.5)
    bs.add_mesh(scene, "cube", half, size=2.0, location=(-3.0, 0.0, 4.0)).pass_index = 7
    bs.add_light(scene, "SUN", (0.0, 0.0, 5.0))
    mist = scene.world.mist_settings
    mist.start, mist.depth, mist.falloff = 5.0, 10.0, "QUADRATIC"
    layer = scene.view_layers[0]
    for toggle in ("mist", "object_index", "material_index", "position"):
        setattr(layer, f"use_pass_{toggle}", True)
    assert bpy.context.scene is scene
    return scene


@pytest.fixture(scope="module")
def cycles_passes(addon, tmp_path_factory):
    path = tmp_path_factory.mktemp("cycles") / "passes.exr"
    return bs.render_passes(fogged_scene("CYCLES"), path)


def test_data_passes_match_cycles_away_from_outlines(addon, cycles_passes, tmp_path):
    ours = bs.render_passes(fogged_scene("WHITTED"), tmp_path / "passes.exr")
    index = ours["ViewLayer.Object Index.X"]
    np.testing.assert_array_equal(index, cycles_passes["ViewLayer.Object Index.X"])
    np.testing.assert_array_equal(
        ours["ViewLayer.Material Index.X"], cycles_passes["ViewLayer.Material Index.X"]
    )
    assert set(np.unique(index)) == {3.0, 7.0}
    inside = ~bs.edge_pixels(index == 7.0)
    # both from the pixel centre; 1 mm covers float32 rays grazing the cube's sides
    for channel in ("Position.X", "Position.Y", "Position.Z"):
        np.testing.assert_allclose(
            ours[f"ViewLayer.{channel}"], cycles_passes[f"ViewLayer.{channel}"], atol=1e-3
        )
    mist, theirs = ours["ViewLayer.Mist.Z"], cycles_passes["ViewLayer.Mist.Z"]
    on_floor, on_cube = inside & (index == 3.0), inside & (index == 7.0)
    np.testing.assert_allclose(mist[on_floor], theirs[on_floor], atol=0.01)
    # Cycles' transparency is stochastic (its cube is noisy at 16 samples): compare means.
    assert on_cube.sum() > 20
    assert abs(mist[on_cube].mean() - theirs[on_cube].mean()) < 0.02
    assert (mist[on_cube] < mist[on_floor].min()).all()


def test_data_passes_are_written_only_when_the_view_layer_asks(addon, tmp_path):
    scene = fogged_scene("WHITTED")
    layer = scene.view_layers[0]
    for toggle in ("mist", "object_index", "material_index", "position"):
        setattr(layer, f"use_pass_{toggle}", False)
    channels = bs.render_passes(scene, tmp_path / "combined.exr")
    assert not any(name.startswith(("ViewLayer.Mist", "ViewLayer.Object")) for name in channels)
    layer.use_pass_mist = True
    channels = bs.render_passes(scene, tmp_path / "mist.exr")
    assert "ViewLayer.Mist.Z" in channels and "ViewLayer.Position.X" not in channels


def test_instances_take_the_instanced_objects_pass_index_as_in_cycles(addon, tmp_path):
    scene = bs.new_scene(size=(48, 16))
    bs.add_camera(scene, location=(0, 0, 10), type="ORTHO", ortho_scale=12.0)
    cube = bs.add_mesh(scene, "cube", size=1.0)
    cube.pass_index = 2
    bs.instance_collection(scene, cube, [(x, 0.0, 0.0) for x in (-4.0, 0.0, 4.0)])
    for obj in scene.objects:
        if obj.type == "EMPTY":
            obj.pass_index = 9  # Cycles reads the instanced object's index, not the empty's
    scene.view_layers[0].use_pass_object_index = True
    index = bs.render_passes(scene, tmp_path / "instances.exr")["ViewLayer.Object Index.X"]
    np.testing.assert_array_equal(index[8, ::4], [0, 0, 2, 0, 0, 0, 2, 0, 0, 0, 2, 0])


def test_custom_materials_keep_their_material_pass_index(addon, tmp_path):
    scene = bs.new_scene(size=(8, 8))
    bs.add_camera(scene, location=(0, 0, 10), type="ORTHO", ortho_scale=1.0)
    material = bs.principled("custom")
    material.whitted.source, material.pass_index = "CUSTOM", 4
    bs.add_mesh(scene, "plane", material, size=4.0)
    scene.view_layers[0].use_pass_material_index = True
    channels = bs.render_passes(scene, tmp_path / "custom.exr")
    assert (channels["ViewLayer.Material Index.X"] == 4.0).all()
