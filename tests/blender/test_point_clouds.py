"""Point clouds render as Cycles renders them: each point a sphere of its radius
attribute (0.01 m without one) in the object's space, with the material of its material
index (engine.sync.points)."""

from __future__ import annotations

import blender_support as bs
import bpy
import numpy as np
import pytest

POINTS = [(-1.0, -1.0, 0.0), (1.0, -1.0, 0.0), (-1.0, 1.0, 0.0), (1.0, 1.0, 0.0)]


def _cloud(scene, radii=None, material_index=None, materials=(), scale=1.0):
    cloud = bpy.data.pointclouds.new("cloud")
    cloud.resize(len(POINTS))
    cloud.attributes["position"].data.foreach_set("vector", np.ravel(POINTS).astype(np.float32))
    if radii is not None:
        radius = cloud.attributes.new("radius", "FLOAT", "POINT")
        radius.data.foreach_set("value", np.asarray(radii, np.float32))
    if material_index is not None:
        index = cloud.attributes.new("material_index", "INT", "POINT")
        index.data.foreach_set("value", np.asarray(material_index, np.int32))
    for material in materials:
        cloud.materials.append(material)
    obj = bpy.data.objects.new("cloud", cloud)
    obj.scale = (scale,) * 3
    scene.collection.objects.link(obj)
    return obj


def _synced_spheres():
    from whitted.engine.sync import sync_scene

    scene, _ = sync_scene(bpy.context.evaluated_depsgraph_get())
    return scene.spheres, scene.materials


def test_a_clouds_points_become_spheres_of_their_radius_placed_by_the_object(addon):
    scene = bs.new_scene()
    bs.add_camera(scene, location=(0, 0, 10))
    _cloud(scene, radii=[0.1, 0.2, 0.3, 0.4], scale=2.0)
    spheres, _ = _synced_spheres()
    np.testing.assert_allclose(spheres.centers, 2.0 * np.array(POINTS))
    np.testing.assert_allclose(spheres.radii, [0.2, 0.4, 0.6, 0.8], rtol=1e-6)
    assert spheres.frame_index.tolist() == [0, 0, 0, 0]  # one frame: the object's
    assert spheres.object_matrices.shape == (1, 4, 4)


def test_points_without_a_radius_are_a_centimetre_as_in_cycles(addon):
    scene = bs.new_scene()
    bs.add_camera(scene, location=(0, 0, 10))
    _cloud(scene)
    spheres, _ = _synced_spheres()
    np.testing.assert_allclose(spheres.radii, 0.01, rtol=1e-6)


def test_each_point_takes_the_material_of_its_index(addon):
    scene = bs.new_scene()
    bs.add_camera(scene, location=(0, 0, 10))
    red = bs.principled("red", Base_Color=(1, 0, 0, 1))
    blue = bs.principled("blue", Base_Color=(0, 0, 1, 1))
    _cloud(scene, radii=[0.3] * 4, material_index=[0, 1, 1, 5], materials=(red, blue))
    spheres, materials = _synced_spheres()
    names = [materials.names[row] for row in spheres.material_ids]
    assert names == ["red", "blue", "blue", "blue"]  # past the last slot: the last


def test_an_emitting_cloud_lights_nothing_and_says_so(addon):
    scene = bs.new_scene()
    bs.add_camera(scene, location=(0, 0, 10))
    glow = bs.principled("glow", Emission_Color=(1, 1, 1, 1), Emission_Strength=5.0)
    _cloud(scene, radii=[0.3] * 4, materials=(glow,))
    from whitted.engine.sync import sync_scene

    notes: list[str] = []
    synced, _ = sync_scene(bpy.context.evaluated_depsgraph_get(), notes=notes)
    assert not synced.lights
    assert any("emitting point cloud" in note for note in notes)


def test_a_lit_point_cloud_renders_as_in_cycles(addon, tmp_path):
    """Four diffuse spheres of radii 0.3 to 0.6 on a floor under a sun, seen from above:
    the image within 1 % of Cycles on the whole and 0.01 per pixel on average, the spheres'
    outlines in place."""
    out = []
    for engine in ("WHITTED", "CYCLES"):
        scene = bs.engine_scene(engine, (48, 48), cycles_samples=64, whitted_samples=16)
        bs.add_camera(scene, location=(0, 0, 8), type="ORTHO", ortho_scale=5.0)
        bs.add_light(scene, "SUN", (0, 0, 5), energy=3.0, angle=0.0)
        grey = bs.principled("grey", Base_Color=(0.8, 0.8, 0.8, 1.0), Roughness=1.0)
        bs.add_mesh(scene, "plane", grey, size=10.0, location=(0, 0, -0.6))
        _cloud(scene, radii=[0.3, 0.4, 0.5, 0.6], materials=(grey,))
        out.append(bs.render(scene, tmp_path / f"{engine}.exr")["rgba"][..., :3].mean(axis=2))
    whitted, cycles = out
    assert whitted.mean() == pytest.approx(cycles.mean(), rel=0.01)
    assert np.abs(whitted - cycles).mean() < 0.01  # per pixel
    lit = cycles > 0.5 * cycles.max()  # sphere tops facing the sun
    assert (whitted > 0.5 * whitted.max())[lit].mean() > 0.95
