"""Panoramic cameras frame the scene as Cycles frames it (engine.tracer.panorama): six
glowing walls around the camera, one colour each, seen through every panorama type."""

from __future__ import annotations

import blender_support as bs
import bpy
import numpy as np
import pytest

WALLS = {  # the wall's direction from the camera, and its colour
    (1, 0, 0): (1.0, 0.0, 0.0),
    (-1, 0, 0): (0.0, 1.0, 0.0),
    (0, 1, 0): (0.0, 0.0, 1.0),
    (0, -1, 0): (1.0, 1.0, 0.0),
    (0, 0, 1): (0.0, 1.0, 1.0),
    (0, 0, -1): (1.0, 0.0, 1.0),
}
PANORAMAS = {  # case: (panorama type, camera settings, image size)
    "equirectangular": ("EQUIRECTANGULAR", {"latitude_min": -1.2, "longitude_max": 2.5}, (64, 40)),
    "equirectangular, shifted": ("EQUIRECTANGULAR", {"shift_x": 0.1, "shift_y": -0.05}, (64, 40)),
    "fisheye equidistant": ("FISHEYE_EQUIDISTANT", {"fisheye_fov": np.radians(200.0)}, (64, 40)),
    "fisheye equisolid": (
        "FISHEYE_EQUISOLID",
        {"fisheye_lens": 8.0, "fisheye_fov": np.radians(180.0)},
        (64, 40),
    ),
    "fisheye equisolid, portrait, vertical fit": (
        "FISHEYE_EQUISOLID",
        {"fisheye_lens": 6.0, "fisheye_fov": np.radians(160.0), "sensor_fit": "VERTICAL"},
        (40, 64),
    ),
    "fisheye lens polynomial": (
        "FISHEYE_LENS_POLYNOMIAL",
        {"fisheye_fov": np.radians(190.0), "fisheye_polynomial_k1": -0.08},
        (64, 40),
    ),
    "mirror ball": ("MIRRORBALL", {}, (48, 48)),
    "equiangular cubemap face": ("EQUIANGULAR_CUBEMAP_FACE", {}, (48, 48)),
    "central cylindrical": (
        "CENTRAL_CYLINDRICAL",
        {
            "central_cylindrical_radius": 2.0,
            "central_cylindrical_range_v_max": 3.0,
            "central_cylindrical_range_u_min": -2.0,
        },
        (64, 40),
    ),
}


def _glowing(color) -> bpy.types.Material:
    material = bpy.data.materials.new(f"glow {color}")
    nodes, links = material.node_tree.nodes, material.node_tree.links
    nodes.remove(nodes["Principled BSDF"])
    emission = nodes.new("ShaderNodeEmission")
    emission.inputs["Color"].default_value = (*color, 1.0)
    links.new(emission.outputs[0], nodes["Material Output"].inputs["Surface"])
    return material


def _walled_in(engine: str, panorama: str, settings: dict, size=(64, 40)):
    scene = bs.engine_scene(engine, size, cycles_samples=32, whitted_samples=32)
    camera = bs.add_camera(scene, location=(0, 0, 0), rotation=(np.radians(80), 0, 0.3))
    camera.data.type, camera.data.panorama_type = "PANO", panorama
    for name, value in settings.items():
        setattr(camera.data, name, value)
    for direction, color in WALLS.items():
        wall = bs.add_mesh(scene, "plane", _glowing(color), size=8.0)
        wall.location = 4.0 * np.array(direction, float)
        wall.rotation_euler = wall.location.to_track_quat("Z", "Y").to_euler()
    return scene


@pytest.mark.parametrize("case", list(PANORAMAS))
def test_a_panoramic_camera_sees_the_walls_where_cycles_does(addon, tmp_path, case):
    """Away from the walls' edges (where Cycles' 3x3 neighbourhood is one colour) the
    colour equals Cycles' within 0.02 on 99 % of the pixels, and over the whole image the
    mean difference is below 0.01 (measured 0.001 to 0.006; an image one pixel off gives
    several times that)."""
    panorama, settings, size = PANORAMAS[case]
    out = []
    for engine in ("WHITTED", "CYCLES"):
        scene = _walled_in(engine, panorama, settings, size)
        out.append(bs.render(scene, tmp_path / f"{engine}.exr")["rgba"])
    whitted, cycles = out
    padded = np.pad(cycles, ((1, 1), (1, 1), (0, 0)), mode="edge")
    spread = np.zeros(cycles.shape[:2])
    for dy in range(3):
        for dx in range(3):
            shifted = padded[dy : dy + cycles.shape[0], dx : dx + cycles.shape[1]]
            spread = np.maximum(spread, np.abs(shifted - cycles).max(axis=2))
    inside = spread < 0.01
    assert inside.mean() > 0.5
    close = np.abs(whitted - cycles).max(axis=2) < 0.02
    assert close[inside].mean() > 0.99
    assert np.abs(whitted - cycles).mean() < 0.01


def test_a_fisheye_leaves_what_it_does_not_cover_opaque_black(addon, tmp_path):
    """A 180 degree fisheye over an open floor on a transparent film: the world seen above
    the horizon is transparent, the corners outside the circle opaque black, in both."""
    out = []
    for engine in ("WHITTED", "CYCLES"):
        scene = bs.engine_scene(engine, (48, 32), cycles_samples=16, whitted_samples=16)
        camera = bs.add_camera(scene, location=(0, 0, 1.0), rotation=(np.pi / 2, 0, 0))
        camera.data.type, camera.data.panorama_type = "PANO", "FISHEYE_EQUIDISTANT"
        camera.data.fisheye_fov = np.pi
        bs.add_mesh(scene, "plane", _glowing((0.2, 0.6, 0.3)), size=50.0)
        scene.world.node_tree.nodes["Background"].inputs["Strength"].default_value = 1.0
        scene.render.film_transparent = True
        out.append(bs.render(scene, tmp_path / f"{engine}.exr")["rgba"])
    whitted, cycles = out
    corner, sky, floor = (2, 2), (28, 24), (4, 24)  # rows from the bottom
    for image in (whitted, cycles):
        np.testing.assert_allclose(image[corner], (0.0, 0.0, 0.0, 1.0), atol=1e-6)
        assert image[sky][3] == 0.0
        np.testing.assert_allclose(image[floor], (0.2, 0.6, 0.3, 1.0), atol=1e-3)


def test_a_panoramic_depth_pass_is_the_distance_from_the_camera(addon, tmp_path):
    """Cycles' depth pass of a panorama: the distance, 4 m straight ahead on the wall
    the view axis meets and 4 / cos(angle) beside it."""
    scene = _walled_in("WHITTED", "EQUIRECTANGULAR", {})
    scene.camera.rotation_euler = (np.pi / 2, 0, 0)  # the axis at the +y wall's centre
    scene.view_layers[0].use_pass_z = True
    depth = bs.render_passes(scene, tmp_path / "depth.exr")["ViewLayer.Depth.Z"]
    height, width = depth.shape
    # the pixel right of and above the centre: half a pixel off the axis both ways
    along = np.cos(np.pi / width) * np.cos(0.5 * np.pi / height)
    assert depth[height // 2, width // 2] == pytest.approx(4.0 / along, rel=1e-4)


def test_a_panoramas_depth_of_field_blurs_as_in_cycles(addon, tmp_path):
    """An equirectangular camera at f/0.05 focused 0.5 m away, inside the walls 4 m off:
    the walls blur; the image stays within a fifth of what the blur changes from Cycles'
    (the blur itself moves the image by 0.1 on average)."""
    images = {}
    for engine in ("WHITTED", "CYCLES"):
        for blurred in (False, True):
            scene = _walled_in(engine, "EQUIRECTANGULAR", {}, (48, 32))
            dof = scene.camera.data.dof
            dof.use_dof, dof.aperture_fstop, dof.focus_distance = blurred, 0.05, 0.5
            path = tmp_path / f"{engine}{blurred}.exr"
            images[engine, blurred] = bs.render(scene, path)["rgba"][..., :3]
    blur = np.abs(images["CYCLES", True] - images["CYCLES", False]).mean()
    assert blur > 0.05
    assert np.abs(images["WHITTED", True] - images["CYCLES", True]).mean() < 0.2 * blur
