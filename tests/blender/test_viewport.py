"""Rendered shading in the viewport: the view's image, restarts, and drawing it on the GPU.

Background Blender has no 3D viewport, so these build the View a viewport would give
(its matrices from the camera's own ``calc_matrix_camera``) and drive the session as
``view_update`` and ``view_draw`` do.
"""

from __future__ import annotations

import math
import subprocess
import sys
import textwrap
import time

import blender_support as bs
import bpy
import numpy as np
import pytest
from mathutils import Matrix


def _scene(samples: int = 4):
    scene = bs.engine_scene("WHITTED", (48, 32), 0, samples)
    scene.whitted.viewport_samples = samples
    floor = bs.add_mesh(scene, "plane", bs.principled("floor", Base_Color=(0.8, 0.5, 0.3, 1)))
    floor.scale = (6.0, 6.0, 1.0)
    bs.add_mesh(
        scene,
        "uv_sphere",
        bs.principled("ball", Metallic=1.0, Roughness=0.0),
        location=(0.0, 0.0, 1.0),
    )
    bs.add_light(scene, "POINT", (2.0, -2.0, 4.0), energy=800.0)
    camera = bs.add_camera(scene, (6.0, -6.0, 4.0), lens=40.0, shift_x=0.05)
    bs.look_at(camera, (0.0, 0.0, 0.7))
    return scene


def _view(viewport, scene, through_camera: bool = True):
    """The View of a viewport whose region shows exactly the scene camera's frame."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    camera = scene.camera.evaluated_get(depsgraph)
    width, height = scene.render.resolution_x, scene.render.resolution_y
    projection = camera.calc_matrix_camera(depsgraph, x=width, y=height)
    view_to_world = camera.matrix_world.normalized()
    return viewport.View(
        viewport.flat_matrix(view_to_world),
        viewport.flat_matrix(projection),
        width,
        height,
        through_camera,
    )


def _finished(session, view, timeout_s: float = 120.0):
    session.draw(view)
    deadline = time.monotonic() + timeout_s
    while session.refining and time.monotonic() < deadline:
        time.sleep(0.01)
        session.draw(view)
    assert not session.refining
    return session.draw(view)


def _updated(session, camera_object, tag_scene: bool = True) -> None:
    """Evaluate the changes made since the last evaluation and hand them to the session as
    Blender's ``view_update`` does: with the depsgraph whose ``updates`` list them.
    ``tag_scene`` tags the scene as the UI does when a setting changes (the tag also
    updates the objects, so changes that update the scene alone are made without it)."""

    def view_update(_scene, depsgraph) -> None:
        session.update(depsgraph, camera_object)

    bpy.app.handlers.depsgraph_update_post.append(view_update)
    if tag_scene:  # editing a setting in the UI tags the scene; setting it from Python not
        bpy.context.scene.update_tag()
    try:
        bpy.context.evaluated_depsgraph_get().update()
    finally:
        bpy.app.handlers.depsgraph_update_post.remove(view_update)


def _session(addon, camera_object):
    """The viewport module and a new session synced with the current scene, as the first
    ``view_update`` syncs it (the view may look through ``camera_object``)."""
    from whitted.engine import viewport

    session = viewport.ViewportSession()
    session.update(bpy.context.evaluated_depsgraph_get(), camera_object)
    return viewport, session


def test_viewport_through_the_camera_shows_the_final_render(addon, tmp_path):
    scene = _scene()
    scene.camera.data.dof.use_dof = True
    scene.camera.data.dof.focus_distance, scene.camera.data.dof.aperture_fstop = 8.0, 1.4
    final = bs.render(scene, tmp_path / "final.exr")["rgba"]
    viewport, session = _session(addon, scene.camera)
    snapshot = _finished(session, _view(viewport, scene))
    assert snapshot.error is None and snapshot.samples == 4
    assert session.status() == "Whitted | Sample 4/4"
    difference = np.abs(snapshot.rgba - final)
    assert final[..., :3].std() > 0.05  # an image, not a flat colour
    # Blender's projection matrix is float32: a ray may graze an edge the other way
    assert np.mean(difference.max(axis=-1) < 1e-4) > 0.995
    assert difference.mean() < 1e-4


def test_viewport_away_from_the_camera_has_no_depth_of_field(addon):
    scene = _scene()
    viewport, session = _session(addon, scene.camera)
    sharp = _finished(session, _view(viewport, scene)).rgba
    scene.camera.data.dof.use_dof = True
    scene.camera.data.dof.focus_distance, scene.camera.data.dof.aperture_fstop = 1.0, 0.5
    session.update(bpy.context.evaluated_depsgraph_get(), scene.camera)
    assert np.array_equal(_finished(session, _view(viewport, scene, False)).rgba, sharp)
    blurred = _finished(session, _view(viewport, scene, True)).rgba
    assert np.abs(blurred - sharp).max() > 0.1


def test_viewport_renders_a_scene_without_a_camera(addon):
    scene = _scene()
    viewport, session = _session(addon, scene.camera)
    view = _view(viewport, scene)
    with_camera = _finished(session, view).rgba
    bpy.data.objects.remove(scene.camera)
    _updated(session, None)
    assert session.error is None
    assert np.array_equal(_finished(session, view).rgba, with_camera)


def _orthographic(viewport, near: float, far: float) -> object:
    """A side view 4 m wide centred on the ball's centre, looking along +Y."""
    view_to_world = Matrix.Translation((0.0, 0.0, 1.0)) @ Matrix.Rotation(math.pi / 2, 4, "X")
    projection = Matrix(
        (
            (0.5, 0, 0, 0),
            (0, 0.75, 0, 0),
            (0, 0, -2 / (far - near), -(far + near) / (far - near)),
            (0, 0, 0, 1),
        )
    )
    return viewport.View(
        viewport.flat_matrix(view_to_world), viewport.flat_matrix(projection), 48, 32, False
    )


def test_orthographic_view_sees_what_lies_behind_its_centre(addon):
    _scene()
    bpy.data.objects["Sphere"].data.materials[0] = bs.principled("red", Base_Color=(1, 0, 0, 1))
    viewport, session = _session(addon, None)
    # Blender's orthographic viewport clips from -clip_end / 2 to clip_end / 2 around the
    # view's centre: here the ball's centre, so its lit front lies behind the centre
    outside = _finished(session, _orthographic(viewport, -50.0, 50.0)).rgba[16, 24]
    assert outside[0] > 0.1 and outside[1] < 0.2 * outside[0] and outside[3] == 1.0
    # clipped at the centre, the rays start inside the ball and see its unlit far side
    inside = _finished(session, _orthographic(viewport, 0.0, 50.0)).rgba[16, 24]
    assert inside[0] < 0.01 and inside[3] == 1.0


def test_only_changes_to_what_is_traced_restart_the_viewport(addon):
    scene = _scene()
    viewport, session = _session(addon, scene.camera)
    view = _view(viewport, scene)
    session.draw(view)
    assert session.restarts == 1
    session.draw(view)
    bpy.data.objects["Sphere"].select_set(True)
    _updated(session, scene.camera)
    assert session.restarts == 1  # selecting traces nothing new
    bpy.data.objects["Sphere"].location.x += 0.5
    _updated(session, scene.camera)
    assert session.restarts == 2
    scene.whitted.viewport_samples = 8
    _updated(session, scene.camera)
    assert session.restarts == 3
    moved = viewport.View(view.view_to_world, view.projection, 40, 32, True)
    session.draw(moved)
    assert session.restarts == 4
    assert _finished(session, moved).rgba.shape == (32, 40, 4)


def test_settings_only_final_renders_read_restart_nothing(addon):
    scene = _scene()
    viewport, session = _session(addon, scene.camera)
    session.draw(_view(viewport, scene))
    scene.render.resolution_x, scene.whitted.samples, scene.whitted.tile_size = 64, 9, 16
    scene.render.use_border = True
    bpy.context.view_layer.use_pass_cryptomatte_object = True
    _updated(session, scene.camera)
    assert session.restarts == 1
    scene.whitted.max_depth = 2  # traced: restarts, from the settings alone
    _updated(session, scene.camera)
    assert session.restarts == 2 and session.synced.settings.max_depth == 2
    scene.render.film_transparent = True  # the world, read again with the settings
    _updated(session, scene.camera)
    assert session.restarts == 3 and not session.synced.scene.world.camera_sees_background


def test_the_view_through_a_panoramic_camera_says_it_shows_perspective(addon):
    """The viewport draws a camera's frame in perspective; a panorama renders with F12."""
    scene = _scene()
    scene.camera.data.type = "PANO"
    viewport, session = _session(addon, scene.camera)
    free = _finished(session, _view(viewport, scene, through_camera=False))
    assert free.rgba is not None and free.error is None
    assert session.status() == "Whitted | Sample 4/4"
    through = _finished(session, _view(viewport, scene, through_camera=True))
    assert through.rgba is not None
    assert session.status().endswith(viewport.PANORAMIC_VIEW)


def test_a_paused_viewport_renders_what_changed_when_it_resumes(addon):
    scene = _scene()
    viewport, session = _session(addon, scene.camera)
    view = _view(viewport, scene)
    before = _finished(session, view).rgba
    session.pause()
    session.resume()
    assert session.restarts == 1  # finished and unchanged: nothing to do
    session.pause()
    bpy.data.objects["Sphere"].location.z += 1.0
    _updated(session, scene.camera)
    assert not session.refining and session.restarts == 1
    assert "Paused" in session.status()
    session.resume()
    assert session.restarts == 2
    assert np.abs(_finished(session, view).rgba - before).max() > 0.1


def test_a_new_view_keeps_the_last_image_until_its_own_comes(addon):
    scene = _scene()
    scene.whitted.viewport_samples = 4096
    viewport, session = _session(addon, scene.camera)
    view = _view(viewport, scene)
    session.draw(view)
    deadline = time.monotonic() + 60
    while session.draw(view).rgba is None and time.monotonic() < deadline:
        time.sleep(0.01)
    moved = viewport.View(view.view_to_world, view.projection, 40, 32, True)
    shapes = set()
    while time.monotonic() < deadline:  # every draw shows an image: the old, then the new
        rgba = session.draw(moved).rgba
        assert rgba is not None
        shapes.add(rgba.shape)
        if rgba.shape == (32, 40, 4):
            break
    assert (32, 40, 4) in shapes
    session.close()


DRAW = textwrap.dedent("""
    import sys
    sys.path.insert(0, sys.argv[1])
    import bpy, gpu, numpy as np
    import blender_support
    from mathutils import Matrix
    try:
        gpu.init()
    except SystemError as error:
        print("NO GPU", error)
        raise SystemExit(0)
    blender_support.load_addon()
    from whitted.engine.display import Display
    from whitted.engine.tracer.progressive import Snapshot

    rgba = np.random.default_rng(1).uniform(0.0, 4.0, (6, 10, 4)).astype(np.float32)
    rgba[..., 3] = 1.0
    rgba[0, 0] = (0.25, 0.5, 0.75, 0.5)  # premultiplied: drawn over black as it is
    display = Display()
    for scale in (1, 3):
        height, width = 6 * scale, 10 * scale
        offscreen = gpu.types.GPUOffScreen(width, height, format="RGBA32F")
        with offscreen.bind():
            gpu.state.active_framebuffer_get().clear(color=(0.0, 0.0, 0.0, 0.0))
            with gpu.matrix.push_pop():
                gpu.matrix.load_matrix(Matrix.Identity(4))
                gpu.matrix.load_projection_matrix(Matrix(((2 / width, 0, 0, -1),
                    (0, 2 / height, 0, -1), (0, 0, 1, 0), (0, 0, 0, 1))))
                display.draw(Snapshot(1, rgba, 1, 1), width, height)
            drawn = np.array(offscreen.texture_color.read().to_list(), np.float32)
        offscreen.free()
        drawn = drawn.reshape(height, width, 4)
        centres = drawn[scale // 2 :: scale, scale // 2 :: scale]
        assert np.allclose(centres, rgba, atol=1e-5), np.abs(centres - rgba).max()
    print("DRAWN")
""")


def test_viewport_image_is_drawn_scene_linear_over_the_region(addon):
    run = subprocess.run(
        [sys.executable, "-c", DRAW, str(bs.ROOT / "tests")],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    if "NO GPU" in run.stdout:
        pytest.skip(f"this machine cannot start Blender's GPU module: {run.stdout.strip()}")
    assert run.returncode == 0 and "DRAWN" in run.stdout, run.stdout + run.stderr


def test_holding_out_a_collection_restarts_the_viewport_and_selecting_does_not(addon):
    """Both update the scene alone: what shows tells them apart."""
    scene = _scene()
    sphere = bpy.data.objects["Sphere"]
    collection = bpy.data.collections.new("held")
    scene.collection.children.link(collection)
    scene.collection.objects.unlink(sphere)
    collection.objects.link(sphere)
    viewport, session = _session(addon, scene.camera)
    session.draw(_view(viewport, scene))
    layer = bpy.context.view_layer.layer_collection.children["held"]
    layer.holdout = True
    _updated(session, scene.camera, tag_scene=False)
    assert session.restarts == 2
    assert session.synced.scene.materials.holdout.any()
    layer.holdout = False
    _updated(session, scene.camera, tag_scene=False)
    assert session.restarts == 3 and not session.synced.scene.materials.holdout.any()
    sphere.select_set(True)
    _updated(session, scene.camera, tag_scene=False)
    assert session.restarts == 3


def test_a_collected_session_ends_its_render_thread(addon):
    import gc
    import threading

    def viewport_threads() -> set:
        return {t for t in threading.enumerate() if t.name == "whitted-viewport"}

    before = viewport_threads()
    scene = _scene()
    viewport, session = _session(addon, scene.camera)
    _finished(session, _view(viewport, scene))
    (ours,) = viewport_threads() - before
    del session
    gc.collect()
    ours.join(timeout=30)
    assert not ours.is_alive()


def _tiny_scene_view(viewport, distance: float):
    """A perspective view of an 8 cm scene from ``distance`` metres along -Y."""
    view_to_world = Matrix.Translation((0.0, -distance, 0.04)) @ Matrix.Rotation(
        math.pi / 2, 4, "X"
    )
    near, far = 0.001, 1000.0
    lens = 2.0 * distance / 0.12  # the view 12 cm wide at the scene
    projection = Matrix(
        (
            (lens, 0, 0, 0),
            (0, lens * 48 / 32, 0, 0),
            (0, 0, -(far + near) / (far - near), -2 * far * near / (far - near)),
            (0, 0, -1, 0),
        )
    )
    return viewport.View(
        viewport.flat_matrix(view_to_world), viewport.flat_matrix(projection), 48, 32, False
    )


def test_a_view_far_closer_than_the_first_one_bakes_around_itself(addon):
    scene = bs.engine_scene("WHITTED", (48, 32), 0, 4)
    scene.whitted.viewport_samples = 4
    ball = bs.add_mesh(
        scene,
        "uv_sphere",
        bs.principled("m", Metallic=1.0, Roughness=0.0),
        radius=0.03,
        location=(0.0, 0.0, 0.04),
    )
    ball.data.polygons.foreach_set("use_smooth", [True] * len(ball.data.polygons))
    bs.add_mesh(scene, "plane", bs.principled("f"), size=0.08)
    bs.add_light(scene, "POINT", (0.05, -0.05, 0.1), energy=0.5, shadow_soft_size=0.0)
    viewport, session = _session(addon, None)
    _finished(session, _tiny_scene_view(viewport, 300.0))
    near = _finished(session, _tiny_scene_view(viewport, 0.3)).rgba
    fresh_viewport, fresh = _session(addon, None)
    alone = _finished(fresh, _tiny_scene_view(fresh_viewport, 0.3)).rgba
    assert np.array_equal(near, alone)


def test_changing_the_hair_tubes_sides_rebuilds_the_hair_in_the_viewport(addon):
    """The sides are a scene setting, but they change the hair's triangles."""
    scene = _scene()
    curves = bpy.data.hair_curves.new("strand")
    curves.add_curves([3])
    positions = np.array([[0, 0, 0], [0, 0, 0.5], [0, 0.1, 1.0]], np.float32)
    curves.attributes["position"].data.foreach_set("vector", positions.ravel())
    scene.collection.objects.link(bpy.data.objects.new("strand", curves))
    scene.whitted.hair_sides = 3
    viewport, session = _session(addon, scene.camera)
    session.draw(_view(viewport, scene))
    triangles = sum(len(m.triangles) for m in session.synced.scene.meshes)
    scene.whitted.hair_sides = 6
    _updated(session, scene.camera)
    assert session.restarts == 2
    assert sum(len(m.triangles) for m in session.synced.scene.meshes) > triangles
