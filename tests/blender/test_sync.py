"""sync_scene turns Blender data into the tracer's arrays (checked without rendering)."""

from __future__ import annotations

import math
import time

import blender_support as bs
import bpy
import numpy as np
import pytest


@pytest.fixture
def sync(addon):
    from whitted.engine.sync import sync_scene

    def run(notes=None):
        return sync_scene(bpy.context.evaluated_depsgraph_get(), notes=notes)

    return run


@pytest.fixture
def scene(addon):
    scene = bs.new_scene(size=(32, 24))
    bs.add_camera(scene)
    return scene


def _only_mesh(tracer_scene):
    assert len(tracer_scene.meshes) == 1
    return tracer_scene.meshes[0]


def test_flat_mesh_has_no_corner_normals(scene, sync):
    bs.add_mesh(scene, "ico_sphere")
    mesh = _only_mesh(sync()[0])
    assert mesh.corner_normals is None
    assert mesh.triangles.shape == (80, 3) and mesh.vertices.dtype == np.float64


def test_smooth_mesh_corner_normals_are_vertex_normals(scene, sync):
    obj = bs.add_mesh(scene, "ico_sphere")
    bpy.ops.object.shade_smooth()
    mesh = _only_mesh(sync()[0])
    corners = mesh.corner_normals
    positions = mesh.vertices[mesh.triangles]
    expected = positions / np.linalg.norm(positions, axis=2, keepdims=True)
    assert corners.shape == (80, 3, 3)
    assert np.allclose(corners, expected, atol=1e-3), obj.name


def test_smooth_by_angle_smooths_the_sides_and_keeps_the_caps_flat(scene, sync):
    bs.add_mesh(scene, "cylinder", vertices=16)
    bpy.ops.object.shade_auto_smooth(angle=math.radians(30))
    mesh = _only_mesh(sync()[0])
    normals = mesh.corner_normals
    caps = np.abs(normals[:, :, 2]).min(axis=1) > 0.999
    assert caps.sum() == 2 * 14  # two 16-gons, 14 triangles each, flat
    sides = normals[~caps]
    assert np.allclose(sides[:, :, 2], 0.0, atol=1e-6)
    assert not np.allclose(sides[:, 0], sides[:, 1], atol=1e-3)  # smooth: corners differ


def test_custom_normals_reach_the_tracer(scene, sync):
    obj = bs.add_mesh(scene, "plane")
    tilted = (0.0, 0.6, 0.8)
    obj.data.normals_split_custom_set([tilted] * len(obj.data.loops))
    mesh = _only_mesh(sync()[0])
    assert np.allclose(mesh.corner_normals.reshape(-1, 3), tilted, atol=1e-3)


def test_material_index_maps_each_triangle_to_its_slot_material(scene, sync):
    obj = bs.add_mesh(scene, "cube")
    red = bs.principled("red", Base_Color=(1, 0, 0, 1))
    blue = bs.principled("blue", Base_Color=(0, 0, 1, 1))
    obj.data.materials.append(red)
    obj.data.materials.append(blue)
    obj.data.polygons[0].material_index = 1
    tracer_scene, _ = sync()
    mesh = _only_mesh(tracer_scene)
    names = np.array(tracer_scene.materials.names)[mesh.material_ids]
    assert (names == "blue").sum() == 2 and (names == "red").sum() == 10


def test_instances_share_one_mesh_with_one_matrix_each(scene, sync):
    cube = bs.add_mesh(scene, "cube")
    bs.instance_collection(scene, cube, [(x, 0.0, 0.0) for x in (-3.0, 0.0, 3.0)])
    linked = bpy.data.objects.new("linked", cube.data)
    linked.location = (0.0, 5.0, 0.0)
    scene.collection.objects.link(linked)
    mesh = _only_mesh(sync()[0])
    assert mesh.instances.shape == (4, 4, 4)
    assert sorted(mesh.instances[:, 0, 3].round(6)) == [-3.0, 0.0, 0.0, 3.0]


def test_ray_visibility_flags_reach_the_mesh(scene, sync):
    obj = bs.add_mesh(scene, "cube")
    obj.visible_camera, obj.visible_shadow = False, False
    obj.visible_glossy, obj.visible_transmission = False, True
    mesh = _only_mesh(sync()[0])
    assert (mesh.visible_to_camera, mesh.casts_shadows) == (False, False)
    assert (mesh.visible_to_glossy, mesh.visible_to_transmission) == (False, True)


def test_analytic_sphere_uses_origin_and_scaled_bounding_radius(scene, sync):
    obj = bs.add_mesh(scene, "uv_sphere", radius=0.5, location=(1, 2, 3))
    obj.scale = (2.0, 3.0, 1.0)
    obj.whitted.analytic_sphere = True
    tracer_scene, _ = sync()
    assert tracer_scene.meshes == []
    assert np.allclose(tracer_scene.spheres.centers, [[1, 2, 3]])
    assert tracer_scene.spheres.radii == pytest.approx([1.5], rel=1e-5)


def test_ray_visibility_flags_reach_each_analytic_sphere(scene, sync):
    for x, flags in ((-2.0, (False, True, False, True)), (2.0, (True, False, True, False))):
        obj = bs.add_mesh(scene, "uv_sphere", radius=0.5, location=(x, 0, 0))
        obj.whitted.analytic_sphere = True
        (obj.visible_camera, obj.visible_shadow, obj.visible_glossy, obj.visible_transmission) = (
            flags
        )
    spheres = sync()[0].spheres
    order = np.argsort(spheres.centers[:, 0])
    assert spheres.visible_to_camera[order].tolist() == [False, True]
    assert spheres.casts_shadows[order].tolist() == [True, False]
    assert spheres.visible_to_glossy[order].tolist() == [False, True]
    assert spheres.visible_to_transmission[order].tolist() == [True, False]


def test_million_triangle_mesh_syncs_in_about_a_second(scene, sync):
    import bmesh  # importable only once bpy is

    mesh = bpy.data.meshes.new("big")
    bm = bmesh.new()
    bmesh.ops.create_grid(bm, x_segments=708, y_segments=708, size=1.0)
    bm.to_mesh(mesh)
    bm.free()
    mesh.shade_smooth()
    obj = bpy.data.objects.new("big", mesh)
    scene.collection.objects.link(obj)
    sync()  # the depsgraph evaluates the new mesh once
    started = time.perf_counter()
    synced = _only_mesh(sync()[0])
    seconds = time.perf_counter() - started
    assert len(synced.triangles) >= 1_000_000
    assert seconds < 2.5, f"sync took {seconds:.2f} s"


def test_lights_carry_cycles_units(scene, sync):
    bs.add_light(
        scene,
        "POINT",
        (0, 0, 2),
        energy=100.0,
        color=(1.0, 0.5, 0.25),
        exposure=1.0,
        shadow_soft_size=0.1,
    )
    bs.add_light(
        scene, "SPOT", (0, 0, 2), energy=50.0, spot_size=1.0, spot_blend=0.3, use_shadow=False
    )
    bs.add_light(scene, "SUN", (0, 0, 2), energy=3.0, angle=0.1)
    bs.add_light(
        scene,
        "AREA",
        (0, 0, 2),
        energy=10.0,
        shape="RECTANGLE",
        size=2.0,
        size_y=0.5,
        normalize=False,
    )
    from whitted.engine.tracer.scene import AreaShape, LightType

    lights = {light.type: light for light in sync()[0].lights}
    point, spot = lights[LightType.POINT], lights[LightType.SPOT]
    assert point.color == pytest.approx((2.0, 1.0, 0.5)) and point.power_w == 100.0
    assert point.radius_m == pytest.approx(0.1)
    assert (spot.spot_size_rad, spot.spot_blend, spot.casts_shadows) == pytest.approx(
        (1.0, 0.3, False)
    )
    assert lights[LightType.SUN].power_w == 3.0
    assert lights[LightType.SUN].angle_rad == pytest.approx(0.1)
    area = lights[LightType.AREA]
    assert area.shape == AreaShape.RECTANGLE and (area.size_x_m, area.size_y_m) == (2.0, 0.5)
    assert area.power_w == pytest.approx(10.0 * 2.0 * 0.5)  # normalize off: power x area


def test_camera_data_and_pixel_aspect_reach_the_tracer(scene, sync):
    camera = scene.camera.data
    camera.type, camera.ortho_scale, camera.sensor_fit = "ORTHO", 4.0, "VERTICAL"
    camera.shift_x, camera.clip_start = 0.25, 0.5
    scene.render.pixel_aspect_x = 2.0
    scene.render.resolution_percentage = 50
    from whitted.engine.tracer.scene import Projection, SensorFit

    tracer_scene, settings = sync()
    cam = tracer_scene.camera
    assert cam.projection == Projection.ORTHOGRAPHIC and cam.sensor_fit == SensorFit.VERTICAL
    assert (cam.ortho_scale, cam.shift_x, cam.clip_start) == (4.0, 0.25, 0.5)
    assert np.allclose(cam.matrix[:3, 3], (0, 0, 10))
    assert (settings.width, settings.height, settings.pixel_aspect_x) == (16, 12, 2.0)


def test_world_background_is_color_times_strength_and_lights_ambient(scene, sync):
    background = scene.world.node_tree.nodes["Background"]
    background.inputs["Color"].default_value = (0.2, 0.4, 0.6, 1.0)
    background.inputs["Strength"].default_value = 2.0
    scene.whitted.ambient_factor = 0.5
    world = sync()[0].world
    assert world.background == pytest.approx((0.4, 0.8, 1.2))
    assert world.ambient == pytest.approx((0.2, 0.4, 0.6))
    scene.world.cycles_visibility.diffuse = False
    assert sync()[0].world.ambient == (0.0, 0.0, 0.0)


def test_film_transparent_hides_the_background_from_the_camera(scene, sync):
    scene.render.film_transparent = True
    assert sync()[0].world.camera_sees_background is False


def test_render_border_becomes_a_pixel_region(scene, sync):
    scene.render.use_border = True
    scene.render.border_min_x, scene.render.border_max_x = 0.25, 0.75
    scene.render.border_min_y, scene.render.border_max_y = 0.0, 0.5
    assert sync()[1].region == (8, 0, 24, 12)


def test_material_previews_take_few_samples_and_a_low_depth(scene, addon):
    from whitted.engine.sync.render_settings import PREVIEW, sync_render_settings

    scene.render.use_border = True
    scene.render.border_max_x = 0.5
    settings = sync_render_settings(scene, is_preview=True)
    assert (settings.samples, settings.max_depth) == (PREVIEW["samples"], PREVIEW["max_depth"])
    assert settings.region is None


def test_quality_knobs_reach_the_tracer_settings(scene, sync):
    knobs = scene.whitted
    knobs.samples, knobs.adaptive_threshold, knobs.shadow_samples = 16, 0.05, 8
    knobs.max_depth, knobs.min_contribution = 3, 0.02
    settings = sync()[1]
    assert (settings.samples, settings.shadow_samples, settings.max_depth) == (16, 8, 3)
    assert settings.adaptive_threshold == pytest.approx(0.05)
    assert settings.min_contribution == pytest.approx(0.02)


@pytest.mark.parametrize(
    "position, interval", [("START", (10.0, 10.4)), ("CENTER", (9.8, 10.2)), ("END", (9.6, 10.0))]
)
def test_the_shutter_opens_around_the_frame_as_blender_places_it(scene, position, interval):
    from whitted.engine.sync.motion import shutter_interval

    scene.render.motion_blur_shutter, scene.render.motion_blur_position = 0.4, position
    assert shutter_interval(scene.render, 10.0) == pytest.approx(interval)


def test_depth_of_field_follows_the_cameras_f_stop_and_focus_distance(scene, sync):
    camera = scene.camera.data
    assert sync()[0].camera.depth_of_field is None
    camera.dof.use_dof = True
    camera.lens, camera.dof.aperture_fstop, camera.dof.focus_distance = 85.0, 2.0, 3.5
    camera.dof.aperture_blades, camera.dof.aperture_rotation = 6, 0.25
    camera.dof.aperture_ratio = 1.5
    dof = sync()[0].camera.depth_of_field
    assert dof.radius == pytest.approx(0.085 / (2 * 2.0))  # Cycles: lens in metres / 2N
    assert dof.focus_distance == pytest.approx(3.5)
    assert (dof.blades, dof.rotation, dof.ratio) == (6, pytest.approx(0.25), pytest.approx(1.5))
    camera.type, camera.dof.aperture_fstop = "ORTHO", 4.0
    assert sync()[0].camera.depth_of_field.radius == pytest.approx(1 / 8)


def test_a_focus_object_sets_the_focus_at_its_distance_along_the_view_axis(scene, sync):
    scene.camera.location, scene.camera.rotation_euler = (1.0, 2.0, 10.0), (0.0, 0.0, 0.0)
    target = bpy.data.objects.new("target", None)
    scene.collection.objects.link(target)
    target.location = (4.0, -3.0, 2.5)  # 7.5 m below the camera, off its axis
    camera = scene.camera.data
    camera.dof.use_dof, camera.dof.focus_object, camera.dof.focus_distance = True, target, 1.0
    assert sync()[0].camera.depth_of_field.focus_distance == pytest.approx(7.5)
    notes: list[str] = []
    target.location = (1.0, 2.0, 10.0)  # at the camera: raised to Cycles' floor, said so
    assert sync(notes)[0].camera.depth_of_field.focus_distance == pytest.approx(1e-5)
    assert any("focus distance" in n for n in notes)


def test_a_focus_bone_sets_the_focus_at_its_head(scene, sync):
    armature = bpy.data.armatures.new("rig")
    rig = bpy.data.objects.new("rig", armature)
    scene.collection.objects.link(rig)
    rig.location = (0.0, 0.0, 4.0)  # 6 m below the camera at z = 10
    bpy.context.view_layer.objects.active = rig
    bpy.ops.object.mode_set(mode="EDIT")
    bone = armature.edit_bones.new("aim")
    bone.head, bone.tail = (0.0, 0.0, -2.0), (0.0, 0.0, -1.0)  # head 2 m lower still
    bpy.ops.object.mode_set(mode="OBJECT")
    dof = scene.camera.data.dof
    dof.use_dof, dof.focus_object, dof.focus_subtarget = True, rig, "aim"
    assert sync()[0].camera.depth_of_field.focus_distance == pytest.approx(8.0)
    dof.focus_subtarget = ""
    assert sync()[0].camera.depth_of_field.focus_distance == pytest.approx(6.0)


def _tracer_scene_at(x: float):
    """A tracer scene whose one sphere sits at (x, 0, 0)."""
    from whitted.engine.tracer.scene import Camera, Materials, Scene, Spheres, default_material

    spheres = Spheres(np.array([[x, 0.0, 0.0]]), np.array([0.5]), np.zeros(1, np.int32))
    return Scene(Camera(np.eye(4)), Materials.from_rows([default_material()]), spheres=spheres)


class _Timeline:
    """frame_set and sync_at for sync_shutter over a sphere at x = position(time)."""

    def __init__(self, position):
        self.position, self.time, self.visited = position, 0.0, []

    def frame_set(self, frame: int, subframe: float) -> None:
        self.time = frame + subframe
        self.visited.append(self.time)

    def sync_at(self):
        return _tracer_scene_at(self.position(self.time))


@pytest.mark.parametrize(
    "moving, instants",
    [
        (lambda t: 0.0, 1),  # still: the frame's scene alone
        (lambda t: max(0.0, 9.9 - t), 8),  # moves only as the shutter opens
        (lambda t: max(0.0, t - 10.1), 8),  # only as it closes
        (lambda t: 0.2 * t, 8),
    ],
)
def test_the_shutter_is_synced_at_every_instant_unless_nothing_moves(scene, moving, instants):
    from whitted.engine.sync.motion import sync_shutter

    scene.render.motion_blur_shutter, scene.render.motion_blur_position = 0.5, "CENTER"
    timeline = _Timeline(moving)
    at_frame = _tracer_scene_at(moving(10.0))
    notes: list[str] = []
    scenes = sync_shutter(
        timeline.frame_set, timeline.sync_at, scene.render, 10.0, 8, at_frame, notes
    )
    assert len(scenes) == instants
    assert timeline.visited[-1] == 10.0  # the evaluation is back at the frame
    if instants == 1:
        assert scenes[0] is at_frame and any("nothing moves" in n for n in notes)
    else:
        centres = [s.spheres.centers[0, 0] for s in scenes]
        want = [moving(9.75 + 0.5 * (k + 0.5) / 8) for k in range(8)]
        np.testing.assert_allclose(centres, want)


def test_the_shutter_keeps_the_frames_focus_and_can_be_stopped(scene):
    import dataclasses

    from whitted.engine.sync.motion import sync_shutter
    from whitted.engine.tracer.errors import RenderAborted
    from whitted.engine.tracer.scene import DepthOfField

    timeline = _Timeline(lambda t: t)
    at_frame = _tracer_scene_at(10.0)
    focus = DepthOfField(radius=0.01, focus_distance=3.0)
    at_frame.camera = dataclasses.replace(at_frame.camera, depth_of_field=focus)
    scenes = sync_shutter(timeline.frame_set, timeline.sync_at, scene.render, 10.0, 4, at_frame, [])
    assert all(s.camera.depth_of_field == focus for s in scenes)  # Cycles: the frame's focus
    for s in scenes:  # the frame's lights, world and shaders (no emitters here)
        assert len(s.lights) == len(at_frame.lights)
        assert all(a is b for a, b in zip(s.lights, at_frame.lights, strict=True))
        assert s.world is at_frame.world and s.materials is at_frame.materials
    calls = iter([False, False, True])
    with pytest.raises(RenderAborted):
        sync_shutter(
            timeline.frame_set,
            timeline.sync_at,
            scene.render,
            10.0,
            4,
            at_frame,
            [],
            lambda: next(calls),
        )
    assert timeline.visited[-1] == 10.0


def test_the_shutter_curve_places_the_instants(scene):
    from whitted.engine.sync.motion import shutter_times

    render = scene.render
    render.motion_blur_shutter, render.motion_blur_position = 1.0, "START"
    assert shutter_times(render, 10.0, 4) == pytest.approx([10.125, 10.375, 10.625, 10.875])
    points = render.motion_blur_shutter_curve.curves[0].points
    points[0].location, points[2].location = (0.0, 1.0), (1.0, 0.0)  # closing as time runs
    points.remove(points[1])
    # no update() here: the sync calls it, as Cycles does
    times = shutter_times(render, 10.0, 4)
    assert times == sorted(times) and times[-1] < 10.75  # crowded towards the opening
    assert times[0] - 10.0 < 0.1


@pytest.mark.parametrize("memory_instants, instants", [(100, 8), (5, 5), (1.5, 1)])
def test_the_shutter_takes_only_the_instants_memory_holds(
    scene, monkeypatch, memory_instants, instants
):
    from whitted.engine.sync import motion
    from whitted.engine.tracer.memory import BAKED_TRIANGLE_BYTES, MEMORY_SHARE
    from whitted.engine.tracer.shutter import scene_triangles

    def with_plane(x):
        import dataclasses

        from whitted.engine.tracer.scene import Mesh

        plane = Mesh(
            np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float),
            np.array([[0, 1, 2]], np.int32),
            np.zeros(1, np.int32),
            instances=np.stack([np.eye(4)] * 1000),
        )
        return dataclasses.replace(_tracer_scene_at(x), meshes=[plane])

    at_frame = with_plane(10.0)
    per_instant = BAKED_TRIANGLE_BYTES * scene_triangles(at_frame)
    assert scene_triangles(at_frame) == 1000 + 12  # the plane 1000 times, the sphere's box
    available = int(memory_instants * per_instant / MEMORY_SHARE)
    monkeypatch.setattr(motion, "available_memory", lambda: available)
    timeline = _Timeline(lambda t: t)
    timeline.sync_at = lambda: with_plane(timeline.time)
    notes: list[str] = []
    scenes = motion.sync_shutter(
        timeline.frame_set, timeline.sync_at, scene.render, 10.0, 8, at_frame, notes
    )
    assert len(scenes) == instants
    if instants < 8:
        assert any("half the available memory holds" in n for n in notes)
        if instants > 1:  # spread over the whole shutter, not its first instants
            np.testing.assert_allclose(
                [s.spheres.centers[0, 0] for s in scenes],
                [9.75 + 0.5 * (k + 0.5) / instants for k in range(instants)],
            )


def test_emissive_surfaces_become_one_mesh_light(scene, sync):
    """Two instances of an emissive plane and an emissive cube sharing one material, and a
    dimmer emissive plane: one light with all their triangles, each with its material's
    radiance (colour x strength); none for the floor."""
    from whitted.engine.tracer.scene import LightType

    glow = bpy.data.materials.new("glow")
    nodes = glow.node_tree.nodes
    nodes.remove(nodes["Principled BSDF"])
    emission = nodes.new("ShaderNodeEmission")
    emission.inputs["Color"].default_value, emission.inputs["Strength"].default_value = (
        (1.0, 0.5, 0.25, 1.0),
        2.0,
    )
    glow.node_tree.links.new(emission.outputs[0], nodes["Material Output"].inputs["Surface"])
    bs.add_mesh(scene, "plane", bs.principled("floor"), size=10.0)
    panel = bs.add_mesh(scene, "plane", glow, size=1.0, location=(0.0, 0.0, 2.0))
    twin = panel.copy()
    twin.location = (2.0, 0.0, 2.0)
    scene.collection.objects.link(twin)
    bs.add_mesh(scene, "cube", glow, size=0.5, location=(-2.0, 0.0, 1.0))
    dim = bs.principled("dim", Emission_Color=(1, 1, 1, 1), Emission_Strength=0.5)
    bs.add_mesh(scene, "plane", dim, size=1.0, location=(0.0, 3.0, 2.0))
    (light,) = [light for light in sync()[0].lights if light.type == LightType.MESH]
    assert light.triangles.shape == (2 + 2 + 12 + 2, 3, 3)
    by_radiance = {tuple(r) for r in np.round(light.triangle_radiance, 6).tolist()}
    assert by_radiance == {(2.0, 1.0, 0.5), (0.5, 0.5, 0.5)}
    centres = light.triangles.mean(axis=1)
    assert np.isclose(centres[:, 0], 2.0, atol=0.5).sum() == 2  # the twin, placed


def _full_shutter_instants(scene, instants: int) -> list:
    """The scene synced at ``instants`` instants of a shutter open from frame 1 to 2."""
    from whitted.engine.sync import sync_render

    scene.render.use_motion_blur, scene.render.motion_blur_shutter = True, 1.0
    scene.render.motion_blur_position = "START"
    scene.frame_set(1)
    scenes, _ = sync_render(
        bpy.context.evaluated_depsgraph_get(),
        lambda frame, subframe: scene.frame_set(frame, subframe=subframe),
        instants=instants,
    )
    return scenes


def test_shutter_instants_take_emitters_where_their_surfaces_are(scene):
    """Lamps keep the frame's placement; an emissive surface is geometry and moves, with the
    frame's emission (Cycles does not blur shaders)."""
    from whitted.engine.tracer.scene import LightType

    glow = bs.principled("glow", Emission_Color=(1, 1, 1, 1), Emission_Strength=5.0)
    panel = bs.add_mesh(scene, "plane", glow, size=1.0, location=(0.0, 0.0, 2.0))
    bs.key_linearly(panel, "location", {1: (0.0, 0.0, 2.0), 2: (1.0, 0.0, 2.0)})
    strength = glow.node_tree.nodes["Principled BSDF"].inputs["Emission Strength"]
    for frame, value in ((1, 5.0), (2, 10.0)):  # shaders are not blurred: the frame's 5
        strength.default_value = value
        strength.keyframe_insert("default_value", frame=frame)
    scenes = _full_shutter_instants(scene, 4)
    for instant in scenes:
        (emitter,) = [light for light in instant.lights if light.type == LightType.MESH]
        placed = instant.meshes[0].instances[0][:3, 3]
        np.testing.assert_allclose(emitter.triangles.mean(axis=(0, 1))[:2], placed[:2], atol=1e-6)
        np.testing.assert_allclose(emitter.triangle_radiance, 5.0)
    xs = [s.meshes[0].instances[0][0, 3] for s in scenes]
    assert len(set(np.round(xs, 6))) == 4


def test_shutter_instants_keep_the_frames_emission_for_sphere_lights(scene):
    """An emissive analytic sphere moving with animated emission: every instant's sphere
    light glows with the frame's strength, as its mesh twin would."""
    from whitted.engine.tracer.scene import LightType

    glow = bs.principled("glow", Emission_Color=(1, 1, 1, 1), Emission_Strength=5.0)
    ball = bs.add_mesh(scene, "uv_sphere", glow, radius=0.5, location=(0.0, 0.0, 2.0))
    ball.whitted.analytic_sphere = True
    bs.key_linearly(ball, "location", {1: (0.0, 0.0, 2.0), 2: (1.0, 0.0, 2.0)})
    strength = glow.node_tree.nodes["Principled BSDF"].inputs["Emission Strength"]
    for frame, value in ((1, 5.0), (2, 10.0)):
        strength.default_value = value
        strength.keyframe_insert("default_value", frame=frame)
    for instant in _full_shutter_instants(scene, 4):
        (sphere,) = [light for light in instant.lights if light.type == LightType.SPHERE]
        np.testing.assert_allclose(sphere.color, 5.0)


def _emitters(sync, notes=None):
    from whitted.engine.tracer.scene import LightType

    return [light for light in sync(notes)[0].lights if light.type == LightType.MESH]


def test_an_emitter_hidden_from_diffuse_glossy_and_transmission_rays_lights_nothing(scene, sync):
    """Cycles uses an emissive object as a light only if one of those rays can see it."""
    glow = bs.principled("glow", Emission_Color=(1, 1, 1, 1), Emission_Strength=5.0)
    panel = bs.add_mesh(scene, "plane", glow, size=1.0, location=(0.0, 0.0, 2.0))
    assert len(_emitters(sync)) == 1
    panel.visible_diffuse = panel.visible_glossy = panel.visible_transmission = False
    assert _emitters(sync) == []
    panel.visible_glossy = True
    assert len(_emitters(sync)) == 1


def test_glowing_glass_emits(scene, sync):
    """Emission is added whatever the opacity: a transmissive Principled still glows."""
    glow = bs.principled(
        "glass", Transmission_Weight=1.0, Emission_Color=(1, 0.5, 0.25, 1), Emission_Strength=4.0
    )
    bs.add_mesh(scene, "plane", glow, size=1.0, location=(0.0, 0.0, 2.0))
    (light,) = _emitters(sync)
    np.testing.assert_allclose(light.triangle_radiance, [[4.0, 2.0, 1.0]] * 2)
    materials = sync()[0].materials
    np.testing.assert_allclose(materials.emission[materials.names.index("glass")], (4, 2, 1))


def test_a_textured_emission_glows_and_lights_with_its_mean_colour(scene, sync):
    """A checker of red and blue on the emission: one radiance, its mean, and a note."""
    material = bs.principled("screen", Emission_Strength=2.0)
    nodes = material.node_tree.nodes
    checker = nodes.new("ShaderNodeTexChecker")
    checker.inputs["Color1"].default_value = (1.0, 0.0, 0.0, 1.0)
    checker.inputs["Color2"].default_value = (0.0, 0.0, 1.0, 1.0)
    material.node_tree.links.new(
        checker.outputs["Color"], nodes["Principled BSDF"].inputs["Emission Color"]
    )
    bs.add_mesh(scene, "plane", material, size=1.0, location=(0.0, 0.0, 2.0))
    notes: list[str] = []
    (light,) = _emitters(sync, notes)
    np.testing.assert_allclose(light.triangle_radiance, [[1.0, 0.0, 1.0]] * 2)
    assert any("lights the scene with its mean colour" in note for note in notes)


def _normal_mapped(name: str, space: str = "TANGENT", node: str = "ShaderNodeNormalMap"):
    material = bs.principled(name)
    nodes, links = material.node_tree.nodes, material.node_tree.links
    image = nodes.new("ShaderNodeTexImage")
    image.image = bpy.data.images.new(name, 4, 4)
    bend = nodes.new(node)
    if node == "ShaderNodeNormalMap":
        bend.space = space
        links.new(image.outputs["Color"], bend.inputs["Color"])
    links.new(bend.outputs["Normal"], nodes["Principled BSDF"].inputs["Normal"])
    return material


def test_only_normal_mapped_meshes_carry_tangents(scene, sync):
    bs.add_mesh(scene, "uv_sphere", _normal_mapped("bumpy"))
    bs.add_mesh(scene, "cube", bs.principled("plain"), location=(3, 0, 0))
    traced = sync()[0]
    tangents = {mesh.name: mesh.corner_tangents for mesh in traced.meshes}
    bumpy = next(t for name, t in tangents.items() if name.startswith("Sphere"))
    plain = next(t for name, t in tangents.items() if name.startswith("Cube"))
    assert plain is None and bumpy.shape[1:] == (3, 4)
    np.testing.assert_allclose(np.linalg.norm(bumpy[..., :3], axis=-1), 1.0, atol=1e-5)
    assert set(np.unique(bumpy[..., 3])) <= {-1.0, 1.0}
    materials = traced.materials
    assert materials.normal_texture[materials.names.index("bumpy")] >= 0


def test_a_mesh_with_ngons_gets_per_triangle_tangents_and_a_note(scene, sync):
    bs.add_mesh(scene, "circle", _normal_mapped("disc"), fill_type="NGON", vertices=12)
    notes: list[str] = []
    (mesh,) = sync(notes)[0].meshes
    assert any("per-triangle tangents" in note for note in notes)
    np.testing.assert_allclose(np.linalg.norm(mesh.corner_tangents[..., :3], axis=-1), 1.0)


@pytest.mark.parametrize("space", ["OBJECT", "WORLD"])
def test_other_normal_map_spaces_are_noted_and_ignored(scene, sync, space):
    bs.add_mesh(scene, "plane", _normal_mapped("other", space))
    notes: list[str] = []
    traced = sync(notes)[0]
    assert (traced.materials.normal_texture == -1).all()
    assert any("ignored" in note for note in notes)


def test_a_bump_of_a_height_texture_reaches_the_tracer_and_a_flat_one_does_not(scene, sync):
    bumpy = _normal_mapped("bumpy", node="ShaderNodeBump")
    nodes, links = bumpy.node_tree.nodes, bumpy.node_tree.links
    links.new(nodes["Image Texture"].outputs["Color"], nodes["Bump"].inputs["Height"])
    bs.add_mesh(scene, "plane", bumpy)
    bs.add_mesh(scene, "cube", _normal_mapped("flat", node="ShaderNodeBump"), location=(3, 0, 0))
    traced = sync()[0]
    rows = {name: i for i, name in enumerate(traced.materials.names)}
    assert traced.materials.bump_texture[rows["bumpy"]] >= 0
    assert traced.materials.bump_texture[rows["flat"]] == -1
    bumped = next(mesh for mesh in traced.meshes if mesh.name.startswith("Plane"))
    assert bumped.corner_uvs is not None  # the height image reads the UV map


def test_a_roughness_texture_reaches_the_tracer_with_a_note(scene, sync):
    material = bs.principled("scratched", Roughness=0.3)
    nodes = material.node_tree.nodes
    image = nodes.new("ShaderNodeTexImage")
    image.image = bpy.data.images.new("rough", 4, 4)
    material.node_tree.links.new(
        image.outputs["Color"], nodes["Principled BSDF"].inputs["Roughness"]
    )
    bs.add_mesh(scene, "plane", material)
    notes: list[str] = []
    traced = sync(notes)[0]
    row = traced.materials.names.index("scratched")
    assert traced.materials.roughness_texture[row] >= 0
    assert traced.meshes[0].corner_uvs is not None  # the texture reads the UV map
    assert any("Roughness texture" in note for note in notes)


def test_a_mix_gives_the_roughness_texture_to_the_stronger_highlight(scene, sync):
    """Mix at Fac 1 of a checker-rough Glossy and a plain Glossy: only the plain one shows,
    so no roughness texture; the mirror decision of a textured one takes the mean."""
    material = bpy.data.materials.new("mixed")
    nodes, links = material.node_tree.nodes, material.node_tree.links
    nodes.remove(nodes["Principled BSDF"])
    textured, plain = nodes.new("ShaderNodeBsdfGlossy"), nodes.new("ShaderNodeBsdfGlossy")
    plain.inputs["Roughness"].default_value = 0.7
    textured.inputs["Roughness"].default_value = 0.05  # hidden by the link: not the mirror's
    checker = nodes.new("ShaderNodeTexChecker")
    checker.inputs["Color1"].default_value = (0.4, 0.4, 0.4, 1.0)
    checker.inputs["Color2"].default_value = (0.6, 0.6, 0.6, 1.0)
    links.new(checker.outputs["Color"], textured.inputs["Roughness"])
    mix = nodes.new("ShaderNodeMixShader")
    links.new(textured.outputs[0], mix.inputs[1])
    links.new(plain.outputs[0], mix.inputs[2])
    links.new(mix.outputs[0], nodes["Material Output"].inputs["Surface"])
    bs.add_mesh(scene, "plane", material)
    mix.inputs["Fac"].default_value = 1.0
    traced = sync()[0]
    row = traced.materials.names.index("mixed")
    assert traced.materials.roughness_texture[row] == -1
    mix.inputs["Fac"].default_value = 0.0
    traced = sync()[0]
    assert traced.materials.roughness_texture[row] >= 0
    assert not traced.materials.mirror[row].any()  # mean roughness 0.5, not the socket's 0.05


def test_shadow_catchers_take_one_catcher_row_of_their_material(scene, sync):
    floor = bs.principled("floor", Base_Color=(0.3, 0.6, 0.9, 1))
    obj = bs.add_mesh(scene, "plane", floor)
    twin = obj.copy()
    scene.collection.objects.link(twin)
    obj.is_shadow_catcher = twin.is_shadow_catcher = True
    bs.add_mesh(scene, "plane", floor, location=(0.0, 0.0, 1.0))  # an ordinary one
    notes: list[str] = []
    synced = sync(notes)[0]
    materials = synced.materials
    (catcher,) = np.flatnonzero(materials.shadow_catcher)
    (plain,) = [i for i, name in enumerate(materials.names) if name == "floor" and i != catcher]
    np.testing.assert_array_equal(materials.kd[catcher], materials.kd[plain])
    used = sorted({int(r) for mesh in synced.meshes for r in np.unique(mesh.material_ids)})
    assert used == sorted([catcher, plain])
    instances = {int(mesh.material_ids[0]): len(mesh.instances) for mesh in synced.meshes}
    assert instances[catcher] == 2 and instances[plain] == 1
    assert not any("catcher" in note for note in notes)


def test_an_emissive_analytic_sphere_becomes_a_sphere_light(scene, sync):
    from whitted.engine.tracer.scene import LightType

    glow = bs.principled("glow", Emission_Color=(1, 0.5, 0.25, 1), Emission_Strength=2.0)
    ball = bs.add_mesh(scene, "uv_sphere", glow, radius=0.5, location=(1.0, 2.0, 3.0))
    ball.whitted.analytic_sphere = True
    (light,) = [light for light in sync()[0].lights if light.type == LightType.SPHERE]
    np.testing.assert_allclose(light.position, (1.0, 2.0, 3.0))
    assert light.radius_m == pytest.approx(0.5, rel=1e-3)
    np.testing.assert_allclose(np.multiply(light.color, light.power_w), (2.0, 1.0, 0.5))


def test_shutter_instants_take_sphere_lights_where_their_spheres_are(scene):
    from whitted.engine.tracer.scene import LightType

    glow = bs.principled("glow", Emission_Color=(1, 1, 1, 1), Emission_Strength=5.0)
    ball = bs.add_mesh(scene, "uv_sphere", glow, radius=0.3, location=(0.0, 0.0, 2.0))
    ball.whitted.analytic_sphere = True
    bs.key_linearly(ball, "location", {1: (0.0, 0.0, 2.0), 2: (1.0, 0.0, 2.0)})
    scenes = _full_shutter_instants(scene, 3)
    for instant in scenes:
        (light,) = [light for light in instant.lights if light.type == LightType.SPHERE]
        np.testing.assert_allclose(light.position, instant.spheres.centers[0])
    assert len({round(float(s.spheres.centers[0][0]), 6) for s in scenes}) == 3


def test_light_linking_includes_a_child_collection_minus_an_excluded_object(scene, sync):
    """Included and excluded together: the included child collection's objects minus the
    excluded one; an unlinked light reaches all; a blocker collection names the casters."""
    a = bs.add_mesh(scene, "cube", location=(-3, 0, 0))
    b = bs.add_mesh(scene, "cube", location=(0, 0, 0))
    c = bs.add_mesh(scene, "cube", location=(3, 0, 0))
    linked = bs.add_light(scene, "POINT", (0, 0, 5))
    bs.add_light(scene, "POINT", (0, 0, 6))
    group = bpy.data.collections.new("group")
    for obj in (a, b):
        group.objects.link(obj)
    receivers = bpy.data.collections.new("receivers")
    receivers.children.link(group)
    receivers.objects.link(b)
    receivers.collection_objects[0].light_linking.link_state = "EXCLUDE"
    linked.light_linking.receiver_collection = receivers
    linked.light_linking.blocker_collection = group
    notes: list[str] = []
    traced = sync(notes)[0]
    number = {
        mesh.name: int(mesh.instance_objects[0]) for mesh in traced.meshes
    }  # one instance each
    lights = {light.name: light for light in traced.lights}
    mask = lights[linked.name].receivers
    reached = {name for name, n in number.items() if mask[n]}
    assert reached == {a.data.name}
    assert sum(light.receivers is None for light in traced.lights) == 1
    blockers = lights[linked.name].blockers  # the group, included: a and b cast its shadows
    assert {name for name, n in number.items() if blockers[n]} == {a.data.name, b.data.name}
    assert c.data.name in number


def test_link_states_resolve_in_blenders_order(scene, sync):
    """A child collection excluding a and b, then a included directly: a is included (the
    later state wins), so the light reaches a only (include mode)."""
    a = bs.add_mesh(scene, "cube", location=(-3, 0, 0))
    b = bs.add_mesh(scene, "cube", location=(3, 0, 0))
    light = bs.add_light(scene, "POINT", (0, 0, 5))
    group = bpy.data.collections.new("group")
    for obj in (a, b):
        group.objects.link(obj)
    receivers = bpy.data.collections.new("receivers")
    receivers.children.link(group)
    receivers.collection_children[0].light_linking.link_state = "EXCLUDE"
    receivers.objects.link(a)
    light.light_linking.receiver_collection = receivers
    traced = sync()[0]
    number = {mesh.name: int(mesh.instance_objects[0]) for mesh in traced.meshes}
    (linked,) = traced.lights
    assert {name for name, n in number.items() if linked.receivers[n]} == {a.data.name}


def test_a_linked_light_placed_by_a_collection_instance_syncs(scene, sync):
    """A light inside an instanced collection keeps its receivers (it once crashed)."""
    cube = bs.add_mesh(scene, "cube")
    light = bs.add_light(scene, "POINT", (0, 0, 5))
    receivers = bpy.data.collections.new("receivers")
    receivers.objects.link(cube)
    light.light_linking.receiver_collection = receivers
    bs.instance_collection(scene, light, [(0.0, 0.0, 0.0)])
    (placed,) = sync()[0].lights
    assert placed.receivers is not None and placed.receivers.any()


def test_shutter_instants_link_lights_by_their_own_numbering(scene):
    """Under motion blur each instant numbers its objects itself; its lamps' receivers name
    the same object at every instant."""
    a = bs.add_mesh(scene, "cube", location=(-3, 0, 0))
    b = bs.add_mesh(scene, "cube", location=(3, 0, 0))
    bs.key_linearly(b, "location", {1: (3.0, 0.0, 0.0), 2: (4.0, 0.0, 0.0)})
    light = bs.add_light(scene, "POINT", (0, 0, 5))
    receivers = bpy.data.collections.new("receivers")
    receivers.objects.link(a)
    light.light_linking.receiver_collection = receivers
    for instant in _full_shutter_instants(scene, 4):
        number = {mesh.name: int(mesh.instance_objects[0]) for mesh in instant.meshes}
        (lamp,) = instant.lights
        assert lamp.receivers[number[a.data.name]] and not lamp.receivers[number[b.data.name]]


def test_geometry_nodes_points_render_as_spheres_at_the_vertices(scene, sync):
    """Geometry Nodes' Mesh to Points makes a point cloud: a sphere of Mesh to Points'
    radius (0.05 m by default) at each vertex of the ico sphere, with nothing noted."""
    ball = bs.add_mesh(scene, "ico_sphere")
    tree = bpy.data.node_groups.new("points", "GeometryNodeTree")
    tree.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    to_points = tree.nodes.new("GeometryNodeMeshToPoints")
    tree.links.new(tree.nodes.new("NodeGroupInput").outputs[0], to_points.inputs["Mesh"])
    tree.links.new(to_points.outputs[0], tree.nodes.new("NodeGroupOutput").inputs[0])
    vertices = np.array([v.co for v in ball.data.vertices])
    ball.modifiers.new("points", "NODES").node_group = tree
    notes: list[str] = []
    synced, _ = sync(notes)
    assert len(synced.spheres) == len(vertices)
    np.testing.assert_allclose(
        np.sort(synced.spheres.centers, axis=0), np.sort(vertices, axis=0), atol=1e-6
    )
    np.testing.assert_allclose(synced.spheres.radii, 0.05, rtol=1e-6)
    assert not [note for note in notes if "point cloud" in note], notes
