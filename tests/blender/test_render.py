"""Rendering through bpy.ops.render.render with the WHITTED engine, read back from EXR."""

from __future__ import annotations

import math

import blender_support as bs
import bpy
import numpy as np
import pytest


def _floor_under_a_point_light(pixels: int, light_height_m: float):
    """A top-down orthographic view (4 m across) of a grey Lambert floor under a 100 W point
    light straight above its centre; one sample per pixel."""
    scene = bs.new_scene(size=(pixels, pixels))
    bs.add_camera(scene, location=(0, 0, 5), type="ORTHO", ortho_scale=4.0)
    bs.add_light(scene, "POINT", (0, 0, light_height_m), energy=100.0, shadow_soft_size=0.0)
    floor = bs.principled(
        "floor", Base_Color=(0.5, 0.5, 0.5, 1), Roughness=1.0, Specular_IOR_Level=0.0
    )
    bs.add_mesh(scene, "plane", floor, size=20)
    scene.whitted.samples = 1
    return scene


@pytest.fixture
def lit_floor(addon):
    """32x32 pixels of a grey Lambert floor 2 m under a 100 W point light."""
    return _floor_under_a_point_light(32, 2.0)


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


def test_border_render_fills_only_the_border_with_the_full_renders_pixels(lit_floor, tmp_path):
    lit_floor.whitted.samples = 4  # several jittered samples: each pixel keeps its own
    full = bs.render(lit_floor, tmp_path / "full.exr")["rgba"]
    render = lit_floor.render
    render.use_border, render.use_crop_to_border = True, False
    render.border_min_x, render.border_max_x = 0.25, 0.75
    render.border_min_y, render.border_max_y = 0.375, 0.875
    rows, columns = slice(12, 28), slice(8, 24)  # rows bottom-up
    rgba = bs.render(lit_floor, tmp_path / "border.exr")["rgba"]
    inside = np.zeros((32, 32), bool)
    inside[rows, columns] = True
    assert np.all(rgba[inside, 3] == 1.0) and np.all(rgba[~inside] == 0.0)
    assert np.allclose(rgba[rows, columns], full[rows, columns], rtol=0.0, atol=1e-6)
    render.use_crop_to_border = True
    cropped = bs.render(lit_floor, tmp_path / "cropped.exr")["rgba"]
    assert cropped.shape == (16, 16, 4)
    assert np.allclose(cropped, full[rows, columns], rtol=0.0, atol=1e-6)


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
    bs.instance_collection(scene, cube, [(x, 0.0, 0.0) for x in (-4.0, 0.0, 4.0)])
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


def _keyed_cube_scene(moves: bool):
    """A cube keyed from x = -1 at frame 0 to x = 1 (or to -1 again) at frame 2, at frame 1
    with motion blur on."""
    scene = bs.new_scene(size=(32, 8))
    scene.render.film_transparent = True
    bs.add_camera(scene, location=(0, 0, 10), type="ORTHO", ortho_scale=8.0)
    cube = bs.add_mesh(scene, "cube", size=1.0)
    bs.key_linearly(cube, "location", {0: (-1.0, 0, 0), 2: (1.0 if moves else -1.0, 0, 0)})
    scene.frame_set(1)
    scene.render.use_motion_blur = True
    scene.whitted.samples, scene.whitted.shutter_instants = 16, 4
    bs.use_box_filter(scene)
    return scene, cube


def test_motion_blur_renders_the_instants_and_returns_to_the_frame(addon, tmp_path):
    from whitted.engine.session import LAST_STATS

    scene, cube = _keyed_cube_scene(moves=True)
    alpha = bs.render(scene, tmp_path / "blurred.exr")["rgba"][4, :, 3]
    assert "motion blur: on, 4 instants of the shutter" in LAST_STATS["plan"]
    # 4 px per metre: the 1 m cube sweeps 0.5 m (2 px) during the half-frame shutter,
    # seen at 4 instants 0.125 m apart; it always covers pixels 15 and 16, pixels 13 to
    # 18 part of the time, never 12 or 19.
    assert (alpha[15:17] == 1.0).all()
    assert all(0.0 < alpha[i] < 1.0 for i in (13, 14, 17, 18))
    assert alpha[12] == 0.0 and alpha[19] == 0.0
    assert scene.frame_current == 1 and scene.frame_subframe == 0.0
    assert cube.matrix_world.translation.x == pytest.approx(0.0)


def test_motion_blur_takes_one_instant_when_nothing_moves(addon, tmp_path):
    from whitted.engine.session import LAST_STATS

    scene, _ = _keyed_cube_scene(moves=False)
    bs.render(scene, tmp_path / "still.exr")
    assert "motion blur: off, one instant" in LAST_STATS["plan"]


def test_motion_blur_keeps_the_frames_camera_where_markers_switch_cameras(addon, tmp_path):
    from whitted.engine.session import LAST_STATS

    scene = bs.new_scene(size=(16, 16))
    bs.add_mesh(scene, "cube", size=1.0, location=(2.0, 0.0, 0.0))
    left = bs.add_camera(scene, location=(-2.0, 0.0, 10.0), type="ORTHO", ortho_scale=3.0)
    right = bs.add_camera(scene, location=(2.0, 0.0, 10.0), type="ORTHO", ortho_scale=3.0)
    for frame, camera in ((1, left), (10, right)):
        scene.timeline_markers.new(camera.name, frame=frame).camera = camera
    scene.frame_set(10)
    assert scene.camera == right
    sharp = bs.render(scene, tmp_path / "sharp.exr")["rgba"]
    scene.render.use_motion_blur, scene.render.motion_blur_shutter = True, 1.0
    blurred = bs.render(scene, tmp_path / "blurred.exr")["rgba"]
    assert "motion blur: off, one instant" in LAST_STATS["plan"]  # nothing moves
    np.testing.assert_array_equal(blurred, sharp)


def _partly_covered(alpha: np.ndarray) -> int:
    """Pixels neither empty nor fully covered: the blurred ones."""
    return int(((alpha > 0.0) & (alpha < 1.0)).sum())


def test_an_object_with_cycles_motion_blur_off_stays_sharp(addon, tmp_path):
    scene, cube = _keyed_cube_scene(moves=True)
    cube.cycles.use_motion_blur = False
    alpha = bs.render(scene, tmp_path / "held.exr")["rgba"][4, :, 3]
    assert _partly_covered(alpha) == 0 and alpha.sum() == 4.0  # 4 px, at the frame's place
    assert (alpha[14:18] == 1.0).all()
    cube.cycles.use_motion_blur = True
    assert _partly_covered(bs.render(scene, tmp_path / "blur.exr")["rgba"][4, :, 3]) >= 4


def test_deformation_blur_follows_the_objects_deformation_switch(addon, tmp_path):
    """A cube widened by an animated shape key (1 m to 2 m over two frames) blurs at its
    sides; with Cycles' Deformation off it keeps the frame's shape, sharp."""
    scene = bs.new_scene(size=(32, 8))
    scene.render.film_transparent = True
    bs.add_camera(scene, location=(0, 0, 10), type="ORTHO", ortho_scale=8.0)
    cube = bs.add_mesh(scene, "cube", size=1.0)
    cube.shape_key_add(name="basis")
    wide = cube.shape_key_add(name="wide")
    for point in wide.data:
        point.co.x *= 2.0
    bs.key_linearly(wide, "value", {0: 0.0, 2: 1.0})
    scene.frame_set(1)
    scene.render.use_motion_blur = True
    scene.whitted.samples, scene.whitted.shutter_instants = 16, 4
    bs.use_box_filter(scene)
    blurred = bs.render(scene, tmp_path / "deformed.exr")["rgba"][4, :, 3]
    assert _partly_covered(blurred) >= 2
    cube.cycles.use_deform_motion = False
    held = bs.render(scene, tmp_path / "held.exr")["rgba"][4, :, 3]
    assert _partly_covered(held) == 0 and held.sum() == 6.0  # 1.5 m: 6 px, sharp


def test_lights_do_not_blur_as_in_cycles(lit_floor, tmp_path):
    from whitted.engine.session import LAST_STATS

    light = next(o for o in lit_floor.objects if o.type == "LIGHT")
    bs.key_linearly(light, "location", {0: (-4.0, 0.0, 2.0), 2: (4.0, 0.0, 2.0)})
    lit_floor.frame_set(1)
    still = bs.render(lit_floor, tmp_path / "still.exr")["rgba"]
    lit_floor.render.use_motion_blur, lit_floor.render.motion_blur_shutter = True, 1.0
    blurred = bs.render(lit_floor, tmp_path / "blurred.exr")["rgba"]
    assert "motion blur: off, one instant" in LAST_STATS["plan"]
    np.testing.assert_array_equal(blurred, still)


def test_the_active_camera_is_the_one_rendered(addon, tmp_path):
    scene = bs.new_scene(size=(16, 16))
    scene.render.film_transparent = True
    bs.add_mesh(scene, "cube", size=1.0)
    bs.add_camera(scene, location=(0, 0, 10), type="ORTHO", ortho_scale=4.0)
    away = bs.add_camera(scene, location=(0, 0, 10), rotation=(math.pi, 0, 0))
    scene.camera = away
    assert np.all(bs.render(scene, tmp_path / "away.exr")["rgba"][..., 3] == 0.0)


@pytest.fixture
def sphere_over_floor(addon):
    """64x64 pixels (16 px/m) of a red analytic sphere (r 0.5 m, centre 1 m up) over the grey
    floor, lit from 4 m straight above: its shadow on the floor (r 0.68 m) reaches past its
    silhouette (r 0.5 m)."""
    scene = _floor_under_a_point_light(64, 4.0)
    red = bs.principled("red", Base_Color=(1.0, 0.0, 0.0, 1), Roughness=1.0, Specular_IOR_Level=0.0)
    sphere = bs.add_mesh(scene, "uv_sphere", red, radius=0.5, location=(0, 0, 1))
    sphere.whitted.analytic_sphere = True
    bs.use_box_filter(scene)
    return scene, sphere


# Pixels (row, column; rows bottom-up) of the sphere-over-floor view.
SPHERE_CENTRE = (31, 31)  # 0.04 m from the axis: the sphere's top, or the floor under it
IN_PENUMBRA_RING = (31, 41)  # 0.6 m from the axis: outside the silhouette, inside the shadow


def test_camera_invisible_analytic_sphere_is_not_seen_but_casts_its_shadow(
    sphere_over_floor, tmp_path
):
    scene, sphere = sphere_over_floor
    shown = bs.render(scene, tmp_path / "shown.exr")["rgba"]
    assert shown[SPHERE_CENTRE][0] > 0.1 and shown[SPHERE_CENTRE][1] == 0.0  # red sphere top
    assert shown[IN_PENUMBRA_RING][0] == 0.0  # its shadow
    sphere.visible_camera = False
    hidden = bs.render(scene, tmp_path / "camera_invisible.exr")["rgba"]
    assert hidden[SPHERE_CENTRE][:3].tolist() == [0.0, 0.0, 0.0]  # the floor, in shadow
    assert hidden[IN_PENUMBRA_RING][:3].tolist() == [0.0, 0.0, 0.0]
    assert hidden[SPHERE_CENTRE][3] == 1.0  # the floor is seen there instead
    assert hidden[31, 60][0] > 0.0  # the floor away from the shadow is lit


def test_shadow_invisible_analytic_sphere_is_seen_but_casts_no_shadow(sphere_over_floor, tmp_path):
    scene, sphere = sphere_over_floor
    sphere.visible_shadow = False
    rgba = bs.render(scene, tmp_path / "shadow_invisible.exr")["rgba"]
    assert rgba[SPHERE_CENTRE][0] > 0.1 and rgba[SPHERE_CENTRE][1] == 0.0  # red sphere top
    r_m = math.hypot(0.5 / 16, 9.5 / 16)  # the ring pixel's centre, from the axis
    distance_m = math.hypot(4.0, r_m)
    expected = bs.lambert_point(0.5, 100.0, distance_m, cos=4.0 / distance_m)
    assert rgba[IN_PENUMBRA_RING][0] == pytest.approx(expected, rel=0.01)


def test_worker_processes_render_what_one_thread_renders(lit_floor, tmp_path):
    """Workers started from Blender's Python import the tracer under the add-on's name."""
    from whitted.engine.render_engine import LAST_STATS

    lit_floor.whitted.threads, lit_floor.whitted.tile_size = 1, 8
    one = bs.render(lit_floor, tmp_path / "one.exr")["rgba"]
    assert LAST_STATS["workers"] == "1 thread"
    lit_floor.whitted.threads, lit_floor.whitted.workers = 2, "PROCESSES"
    two = bs.render(lit_floor, tmp_path / "two.exr")["rgba"]
    assert LAST_STATS["workers"] == "2 processes"
    np.testing.assert_array_equal(two, one)


@pytest.mark.parametrize("workers", [1, 2])
def test_cancel_stops_new_tiles_and_keeps_the_finished_ones(lit_floor, workers):
    """Esc cannot be pressed headless (test_break is always False in background mode), so
    the session's tile loop is driven with a should_stop callback that says stop once the
    first tile is written; after that at most one more tile per worker (those already
    running) may be written."""
    from whitted.engine.session import load_renderer, run_tiles
    from whitted.engine.sync import sync_scene

    tracer_scene, settings = sync_scene(bpy.context.evaluated_depsgraph_get())
    settings.tile_size, settings.threads = 8, workers
    renderer = load_renderer()(tracer_scene, settings)
    tiles = renderer.tiles()
    written = []
    written_when_stopped = []

    def should_stop() -> bool:
        if written and not written_when_stopped:
            written_when_stopped.append(len(written))
        return bool(written_when_stopped)

    done = run_tiles(renderer, tiles, written.append, should_stop=should_stop)
    assert len(tiles) == 16 and 1 <= done < len(tiles) and len(written) == done
    assert written_when_stopped, "should_stop was never asked after a tile was written"
    assert done - written_when_stopped[0] <= workers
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
