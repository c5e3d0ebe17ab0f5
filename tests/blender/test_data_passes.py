"""The Mist, Position, Object Index and Material Index passes through Blender, against
Cycles 5.3 rendering the same scene."""

from __future__ import annotations

import importlib

import blender_support as bs
import numpy as np
import pytest

PASSES = ("Mist.Z", "Object Index.X", "Material Index.X", "Position.X", "Position.Y", "Position.Z")


def fogged_scene(engine: str, falloff: str = "QUADRATIC"):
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
    mist.start, mist.depth, mist.falloff = 5.0, 10.0, falloff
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
    assert "ViewLayer.Mist.Z" in channels
    assert not any(
        name.startswith(("ViewLayer.Position", "ViewLayer.Material")) for name in channels
    )


@pytest.mark.parametrize("falloff", ["LINEAR", "INVERSE_QUADRATIC"])
def test_every_mist_falloff_matches_cycles_on_the_floor(addon, tmp_path, falloff):
    passes = {
        engine: bs.render_passes(fogged_scene(engine, falloff), tmp_path / f"{engine}.exr")
        for engine in ("CYCLES", "WHITTED")
    }
    index = passes["WHITTED"]["ViewLayer.Object Index.X"]
    floor = ~bs.edge_pixels(index == 7.0) & (index == 3.0)
    ours, theirs = passes["WHITTED"]["ViewLayer.Mist.Z"], passes["CYCLES"]["ViewLayer.Mist.Z"]
    np.testing.assert_allclose(ours[floor], theirs[floor], atol=0.01)


def test_without_a_world_mist_runs_linearly_over_100_m_from_the_camera_as_in_cycles(
    addon, tmp_path
):
    scene = fogged_scene("WHITTED")
    scene.world = None
    mist = bs.render_passes(scene, tmp_path / "no_world.exr")["ViewLayer.Mist.Z"]
    assert abs(float(mist[10, 20]) - 10.0 / 100.0) < 1e-3  # the floor 10 m below, face on


def test_a_moving_camera_measures_depth_and_mist_from_where_it_is_at_the_frame(addon, tmp_path):
    """Cycles blurs neither pass: they are measured from the frame's camera."""
    scene = fogged_scene("WHITTED")
    scene.frame_set(1)
    bs.key_linearly(scene.camera, "location", {0: (0.0, 0.0, 9.0), 2: (0.0, 0.0, 11.0)})
    scene.render.use_motion_blur, scene.render.motion_blur_shutter = True, 1.0
    scene.view_layers[0].use_pass_z = True
    passes = bs.render_passes(scene, tmp_path / "moving.exr")
    index = passes["ViewLayer.Object Index.X"]
    outline = bs.edge_pixels(index == 7.0)
    floor = ~(outline | bs.edge_pixels(outline)) & (index == 3.0)  # 2 px from the cube
    # Pixel centres on the 36 mm sensor (0.9 mm per pixel), 50 mm from the lens.
    sensor_mm = np.hypot(*np.meshgrid((np.arange(40) - 19.5) * 0.9, (np.arange(20) - 9.5) * 0.9))
    np.testing.assert_allclose(passes["ViewLayer.Depth.Z"][floor], 10.0, rtol=1e-5)
    distance = 10.0 * np.hypot(1.0, sensor_mm / 50.0)
    expected = np.clip((distance - 5.0) / 10.0, 0.0, 1.0) ** 2
    mist = passes["ViewLayer.Mist.Z"][floor]  # the mean of jittered samples: near the centre's
    np.testing.assert_allclose(mist, expected[floor], atol=5e-3)
    assert abs(float((mist - expected[floor]).mean())) < 1e-3


def test_material_previews_trace_the_passes_their_view_layer_asks_for(addon):
    import bpy

    scene = fogged_scene("WHITTED")
    sync = importlib.import_module(addon.__name__ + ".engine.sync")
    _, settings = sync.sync_scene(bpy.context.evaluated_depsgraph_get(), is_preview=True)
    assert set(settings.passes) == {"mist", "object_index", "material_index", "position"}
    assert scene.view_layers[0].use_pass_mist


def test_a_cropped_border_covers_the_pixels_blender_gives_it(addon, tmp_path):
    """0.7 x 40 px is 28 in Blender's float32 arithmetic (27.9999995 in float64): the last
    column of the cropped result is rendered, not left empty."""
    scene = bs.new_scene(size=(40, 20))
    bs.add_camera(scene, location=(0, 0, 10), type="ORTHO", ortho_scale=1.0)
    bs.add_mesh(scene, "plane", size=4.0)
    render = scene.render
    render.use_border, render.use_crop_to_border = True, True
    render.border_min_x, render.border_max_x = 0.3, 0.7
    render.border_min_y, render.border_max_y = 0.0, 1.0
    rgba = bs.render(scene, tmp_path / "cropped.exr")["rgba"]
    assert rgba.shape[1] == 16
    assert (rgba[..., 3] == 1.0).all()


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


def test_the_uv_pass_matches_cycles(addon, tmp_path):
    """The active UV map at each sample's first hit, (u, v, 1) averaged, as in Cycles: the
    third channel is the share of samples that saw a surface."""

    def uv_scene(engine: str):
        scene = bs.new_scene(engine, (32, 32))
        if engine == "CYCLES":
            bs.use_cycles(scene, 16)
        bs.add_camera(scene, location=(0, 0, 10), type="ORTHO", ortho_scale=3.0)
        plane = bs.add_mesh(scene, "plane", size=2.0)
        plane.rotation_euler = (0.0, 0.0, 0.3)
        scene.view_layers[0].use_pass_uv = True
        return scene

    ours = bs.render_passes(uv_scene("WHITTED"), tmp_path / "w.exr")
    theirs = bs.render_passes(uv_scene("CYCLES"), tmp_path / "c.exr")
    seen = theirs["ViewLayer.UV.A"] > 0.5
    inside = seen & ~bs.edge_pixels(seen)
    for channel in "UVA":  # means of differently jittered samples: U, V change 0.05 a pixel
        name = f"ViewLayer.UV.{channel}"
        np.testing.assert_allclose(ours[name][inside], theirs[name][inside], atol=0.02)
        assert abs(float((ours[name][inside] - theirs[name][inside]).mean())) < 2e-3
    assert np.ptp(ours["ViewLayer.UV.U"][inside]) > 0.5  # the map varies across the plane
    assert (ours["ViewLayer.UV.A"][~seen & ~bs.edge_pixels(seen)] == 0.0).all()


def test_the_normal_pass_of_a_face_seen_from_behind_points_at_the_camera(addon, tmp_path):
    """Cycles turns the shading normal toward the viewer before it writes the pass: a
    plane facing away from the camera shows (0, 0, -1) in both engines."""
    normals = []
    for engine in ("WHITTED", "CYCLES"):
        scene = bs.new_scene(engine, (16, 16))
        if engine == "CYCLES":
            bs.use_cycles(scene, 4)
        bs.add_camera(scene, location=(0.0, 0.0, -5.0), rotation=(np.pi, 0.0, 0.0))
        bs.add_mesh(scene, "plane", size=20.0)  # its normal +Z, away from the camera below
        scene.view_layers[0].use_pass_normal = True
        channels = bs.render_passes(scene, tmp_path / f"{engine}.exr")
        normals.append([channels[f"ViewLayer.Normal.{axis}"][8, 8] for axis in "XYZ"])
    whitted, cycles = normals
    np.testing.assert_allclose(cycles, (0.0, 0.0, -1.0), atol=1e-5)
    np.testing.assert_allclose(whitted, cycles, atol=1e-5)
