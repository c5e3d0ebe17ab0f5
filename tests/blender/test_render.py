"""Rendering through bpy.ops.render.render with the WHITTED engine, read back from EXR."""

from __future__ import annotations

import math

import blender_support as bs
import bpy
import numpy as np
import pytest


@pytest.fixture
def lit_floor(addon):
    """A 32x32 top-down orthographic view of a grey Lambert floor under a 100 W point light."""
    scene = bs.new_scene(size=(32, 32))
    bs.add_camera(scene, location=(0, 0, 5), type="ORTHO", ortho_scale=4.0)
    bs.add_light(scene, "POINT", (0, 0, 2), energy=100.0, shadow_soft_size=0.0)
    floor = bs.principled("floor", Base_Color=(0.5, 0.5, 0.5, 1), Roughness=1.0,
                          Specular_IOR_Level=0.0)
    bs.add_mesh(scene, "plane", floor, size=20)
    scene.whitted.samples = 1
    return scene


def test_render_writes_cycles_lambert_radiance_to_the_exr(lit_floor, tmp_path):
    rgba = bs.render(lit_floor, tmp_path / "floor.exr")["rgba"]
    assert rgba.shape == (32, 32, 4)
    centre = rgba[15:17, 15:17, 0].mean()
    assert centre == pytest.approx(bs.lambert_point(0.5, 100.0, 2.0), rel=0.01)
    assert np.all(rgba[..., 3] == 1.0)
    assert rgba[0, 0, 0] < centre  # falls off towards the corners


def test_resolution_percentage_scales_the_image(lit_floor, tmp_path):
    lit_floor.render.resolution_percentage = 50
    assert bs.render(lit_floor, tmp_path / "half.exr")["rgba"].shape == (16, 16, 4)


def test_border_render_fills_only_the_border(lit_floor, tmp_path):
    render = lit_floor.render
    render.use_border, render.use_crop_to_border = True, False
    render.border_min_x, render.border_max_x = 0.25, 0.75
    render.border_min_y, render.border_max_y = 0.0, 0.5
    rgba = bs.render(lit_floor, tmp_path / "border.exr")["rgba"]
    inside = np.zeros((32, 32), bool)
    inside[0:16, 8:24] = True  # rows bottom-up
    assert np.all(rgba[inside, 3] == 1.0) and np.all(rgba[~inside, 3] == 0.0)
    render.use_crop_to_border = True
    cropped = bs.render(lit_floor, tmp_path / "cropped.exr")["rgba"]
    assert cropped.shape == (16, 16, 4)
    assert np.allclose(cropped, rgba[0:16, 8:24], atol=1e-6)


def test_film_transparent_leaves_the_background_at_zero_alpha(addon, tmp_path):
    scene = bs.new_scene(size=(32, 32))
    scene.world.node_tree.nodes["Background"].inputs["Strength"].default_value = 1.0
    bs.add_camera(scene, location=(0, 0, 5), type="ORTHO", ortho_scale=4.0)
    bs.add_mesh(scene, "plane", size=1.0)
    scene.render.film_transparent = True
    rgba = bs.render(scene, tmp_path / "transparent.exr")["rgba"]
    assert rgba[16, 16, 3] == pytest.approx(1.0) and rgba[0, 0, 3] == 0.0
    assert np.all(rgba[0, 0, :3] == 0.0)
    scene.render.film_transparent = False
    opaque = bs.render(scene, tmp_path / "opaque.exr")["rgba"]
    assert opaque[0, 0, 3] == 1.0 and opaque[0, 0, :3] == pytest.approx((0.05,) * 3, rel=0.01)


def test_depth_and_normal_passes_are_written_when_the_view_layer_asks(lit_floor, tmp_path):
    layer = lit_floor.view_layers[0]
    layer.use_pass_z, layer.use_pass_normal = True, True
    channels = bs.render_passes(lit_floor, tmp_path / "passes.exr")
    assert np.allclose(channels["ViewLayer.Depth.Z"], 5.0, atol=1e-4)
    assert np.allclose(channels["ViewLayer.Normal.Z"], 1.0, atol=1e-5)
    layer.use_pass_z, layer.use_pass_normal = False, False
    assert "ViewLayer.Depth.Z" not in bs.render_passes(lit_floor, tmp_path / "combined.exr")


def test_every_instance_of_a_collection_renders(addon, tmp_path):
    scene = bs.new_scene(size=(48, 16))
    scene.render.film_transparent = True
    bs.add_camera(scene, location=(0, 0, 10), type="ORTHO", ortho_scale=12.0)
    cube = bs.add_mesh(scene, "cube", size=1.0)
    collection = bpy.data.collections.new("cubes")
    collection.objects.link(cube)
    scene.collection.objects.unlink(cube)
    for x in (-4.0, 0.0, 4.0):
        empty = bpy.data.objects.new(f"copy{x}", None)
        empty.instance_type, empty.instance_collection = "COLLECTION", collection
        empty.location.x = x
        scene.collection.objects.link(empty)
    alpha = bs.render(scene, tmp_path / "instances.exr")["rgba"][8, :, 3]
    for x in (-4.0, 0.0, 4.0):
        assert alpha[round(24 + x * 4)] == 1.0
    assert alpha[24 + 2 * 4] == 0.0


def test_objects_hidden_for_render_do_not_render(addon, tmp_path):
    scene = bs.new_scene(size=(16, 16))
    scene.render.film_transparent = True
    bs.add_camera(scene, location=(0, 0, 10), type="ORTHO", ortho_scale=4.0)
    cube = bs.add_mesh(scene, "cube", size=1.0)
    cube.hide_render = True
    assert np.all(bs.render(scene, tmp_path / "hidden.exr")["rgba"][..., 3] == 0.0)
    cube.hide_render = False
    assert bs.render(scene, tmp_path / "shown.exr")["rgba"][8, 8, 3] == 1.0


def test_the_frame_being_rendered_places_animated_objects(addon, tmp_path):
    scene = bs.new_scene(size=(32, 8))
    scene.render.film_transparent = True
    bs.add_camera(scene, location=(0, 0, 10), type="ORTHO", ortho_scale=8.0)
    cube = bs.add_mesh(scene, "cube", size=1.0)
    for frame, x in ((1, -3.0), (10, 3.0)):
        cube.location.x = x
        cube.keyframe_insert("location", frame=frame)
    scene.frame_set(10)
    alpha = bs.render(scene, tmp_path / "frame10.exr")["rgba"][4, :, 3]
    assert alpha[28] == 1.0 and alpha[4] == 0.0


def test_the_active_camera_is_the_one_rendered(addon, tmp_path):
    scene = bs.new_scene(size=(16, 16))
    scene.render.film_transparent = True
    bs.add_mesh(scene, "cube", size=1.0)
    bs.add_camera(scene, location=(0, 0, 10), type="ORTHO", ortho_scale=4.0)
    away = bs.add_camera(scene, location=(0, 0, 10), rotation=(math.pi, 0, 0))
    scene.camera = away
    assert np.all(bs.render(scene, tmp_path / "away.exr")["rgba"][..., 3] == 0.0)


def test_cancel_stops_new_tiles_and_keeps_the_finished_ones(lit_floor):
    """Esc cannot be pressed headless (test_break is always False in background mode), so
    the session's tile loop is driven with a should_stop callback that says stop at once."""
    from whitted.engine.session import load_renderer, run_tiles
    from whitted.engine.sync import sync_scene

    tracer_scene, settings = sync_scene(bpy.context.evaluated_depsgraph_get())
    settings.tile_size, settings.threads = 8, 1
    renderer = load_renderer()(tracer_scene, settings)
    tiles = renderer.tiles()
    written = []
    done = run_tiles(renderer, tiles, written.append, should_stop=lambda: True)
    assert len(tiles) == 16 and 1 <= done < len(tiles) and len(written) == done
    assert all(tile.rgba[..., 3].min() == 1.0 for tile in written)


def test_scene_without_camera_reports_an_error(lit_floor):
    from whitted.engine.sync import sync_scene
    from whitted.engine.tracer.errors import SceneError

    lit_floor.camera = None
    with pytest.raises(RuntimeError, match="no camera"):  # Blender refuses before the engine
        bpy.ops.render.render()
    with pytest.raises(SceneError, match="no active camera"):
        sync_scene(bpy.context.evaluated_depsgraph_get())


def test_broken_material_reports_an_error_naming_it(lit_floor):
    node = bpy.data.materials["floor"].node_tree.nodes["Principled BSDF"]
    node.inputs["Base Color"].default_value = (math.nan, 0.5, 0.5, 1.0)
    with pytest.raises(RuntimeError, match="material 'floor'"):
        bpy.ops.render.render()
