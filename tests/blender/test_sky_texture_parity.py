"""A Sky Texture world renders as in Cycles: the sky seen along each view, its sun's disc
seen by the camera, and the sun lighting surfaces as a sun light of the disc's size, for
Blender 5's Multiple Scattering and the Single Scattering (Nishita) model."""

from __future__ import annotations

import math

import blender_support as bs
import bpy
import numpy as np
import pytest
from test_light_passes_parity import ask_for_light_passes, channel

MODELS = ["MULTIPLE_SCATTERING", "SINGLE_SCATTERING"]


def _sky_scene(size, model, elevation_deg=15.0, rotation_deg=0.0, disc=True):
    """A new scene whose world is a Sky Texture of ``model`` at strength 1."""
    scene = bs.new_scene(engine="WHITTED", size=size)
    nodes, links = scene.world.node_tree.nodes, scene.world.node_tree.links
    background = nodes["Background"]
    background.inputs["Strength"].default_value = 1.0
    sky = nodes.new("ShaderNodeTexSky")
    sky.sky_type = model
    sky.sun_elevation, sky.sun_rotation = map(math.radians, (elevation_deg, rotation_deg))
    sky.sun_disc = disc
    links.new(sky.outputs["Color"], background.inputs["Color"])
    return scene, sky


def _both(scene, tmp_path, whitted_samples=4, cycles_samples=16):
    """(Whitted's RGB, Cycles' RGB) of ``scene``."""
    scene.render.engine = "WHITTED"
    scene.whitted.samples = whitted_samples
    whitted = bs.render(scene, tmp_path / "whitted.exr")["rgba"][..., :3]
    bs.use_cycles(scene, cycles_samples)
    return whitted, bs.render(scene, tmp_path / "cycles.exr")["rgba"][..., :3]


VIEWS = {  # camera rotations (Euler XYZ, degrees): the sun's side, the other, up, the ground
    "toward the sun": (85.0, 0.0, 0.0),
    "away from the sun": (80.0, 0.0, 180.0),
    "sideways and up": (60.0, 0.0, -90.0),
    "straight up": (180.0, 0.0, 0.0),
}


def _pixel_heights(camera, size) -> np.ndarray:
    """(h, w) the world z of the unit view direction through each pixel centre, bottom row
    first as the renders are read."""
    w, h = size
    frame = [np.array(corner) for corner in camera.data.view_frame(scene=bpy.context.scene)]
    right, left = frame[0][0], frame[2][0]
    top, bottom = frame[0][1], frame[1][1]
    x = left + (right - left) * (np.arange(w) + 0.5) / w
    y = bottom + (top - bottom) * (np.arange(h) + 0.5) / h
    local = np.stack(np.broadcast_arrays(x[None, :], y[:, None], frame[0][2]), axis=-1)
    world = local @ np.array(camera.matrix_world.to_3x3()).T
    return world[..., 2] / np.linalg.norm(world, axis=-1)


@pytest.mark.parametrize("view", VIEWS)
@pytest.mark.parametrize("model", MODELS)
def test_the_sky_seen_along_a_view_matches_cycles(addon, tmp_path, model, view):
    """A wide view (18 mm) from the ground: the mean within 2.5 % of Cycles per channel
    (3.5 % for Single Scattering, whose spectral data are physical, not Cycles' tables:
    its horizon is up to 2.5 % bluer); half the pixels within as much, above the horizon
    and below it, where Single Scattering fades the horizon's colour to black."""
    size = (48, 32)
    scene, _ = _sky_scene(size, model, disc=False)  # the disc: see the telephoto test
    rotation = tuple(map(math.radians, VIEWS[view]))
    camera = bs.add_camera(scene, location=(0, 0, 0), rotation=rotation, lens=18)
    scene.whitted.adaptive_threshold = 0.0  # every sample: the horizon's band is steep
    whitted, cycles = _both(scene, tmp_path, whitted_samples=16, cycles_samples=64)
    tolerance = 0.035 if model == "SINGLE_SCATTERING" else 0.025
    np.testing.assert_allclose(whitted.mean(axis=(0, 1)), cycles.mean(axis=(0, 1)), rtol=tolerance)
    z = _pixel_heights(camera, size)
    rel = np.abs(whitted - cycles) / np.maximum(cycles, 1e-3)
    assert np.median(rel[z > 0.02]) < tolerance
    below = (z < -0.02) & (z > -0.25)  # above the fade's last, dim and steep, rows
    if below.any():
        assert np.median(rel[below]) < tolerance


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("elevation_deg", [10.0, 45.0, 80.0])
def test_the_skys_sun_lights_a_floor_as_in_cycles(addon, tmp_path, model, elevation_deg):
    """The light the sun adds to a grey floor (the disc on, less the disc off) within 1 %
    of Cycles' per channel: a sun light of the disc's size and limb-darkened radiance."""
    scene, sky = _sky_scene((8, 8), model, elevation_deg, 30.0)
    bs.add_camera(scene, location=(0, 0, 5), type="ORTHO", ortho_scale=1.0)
    bs.add_mesh(scene, "plane", bs.rough_principled("floor")[0], size=4.0)
    lit = [part.mean(axis=(0, 1)) for part in _both(scene, tmp_path, cycles_samples=64)]
    sky.sun_disc = False
    unlit = [part.mean(axis=(0, 1)) for part in _both(scene, tmp_path, cycles_samples=64)]
    whitted, cycles = lit[0] - unlit[0], lit[1] - unlit[1]
    assert cycles.min() > 0.5
    np.testing.assert_allclose(whitted, cycles, rtol=0.01)


@pytest.mark.parametrize(("rotation_deg", "facing"), [(30.0, 1.0), (60.0, 1.0), (30.0, -1.0)])
def test_the_skys_sun_comes_from_its_rotation(addon, tmp_path, rotation_deg, facing):
    """A wall facing +X (or -X) takes the sun's light by the sun's azimuth: within 2 % of
    Cycles' sun share where it faces the sun, none where it faces away."""
    scene, sky = _sky_scene((8, 8), "MULTIPLE_SCATTERING", 30.0, rotation_deg)
    camera = bs.add_camera(scene, location=(5 * facing, 0, 0), type="ORTHO", ortho_scale=1.0)
    bs.look_at(camera)
    wall = bs.add_mesh(scene, "plane", bs.rough_principled("wall")[0], size=4.0)
    wall.rotation_euler = (0.0, math.radians(90.0 * facing), 0.0)
    lit = [part.mean(axis=(0, 1)) for part in _both(scene, tmp_path, cycles_samples=64)]
    sky.sun_disc = False
    unlit = [part.mean(axis=(0, 1)) for part in _both(scene, tmp_path, cycles_samples=64)]
    whitted, cycles = lit[0] - unlit[0], lit[1] - unlit[1]
    if facing > 0:
        assert cycles.min() > 0.5
        np.testing.assert_allclose(whitted, cycles, rtol=0.02)
    else:
        assert np.abs(whitted).max() < 1e-6 and np.abs(cycles).max() < 0.05


def _sun_share_on_a_wall(tmp_path, scene, sky, cycles_samples=64):
    """(Whitted's, Cycles') mean light the sky's sun adds to the scene's view (the disc on,
    less the disc off)."""
    lit = [part.mean(axis=(0, 1)) for part in _both(scene, tmp_path, cycles_samples=cycles_samples)]
    sky.sun_disc = False
    unlit = [
        part.mean(axis=(0, 1)) for part in _both(scene, tmp_path, cycles_samples=cycles_samples)
    ]
    sky.sun_disc = True
    return lit[0] - unlit[0], lit[1] - unlit[1]


def _wall_facing_the_sun(model, elevation_deg):
    """A grey wall facing the sun's azimuth (+Y) seen head on, under a sky of ``model``."""
    scene, sky = _sky_scene((8, 8), model, elevation_deg, 0.0)
    camera = bs.add_camera(scene, location=(0, 5, 0), type="ORTHO", ortho_scale=1.0)
    bs.look_at(camera)
    wall = bs.add_mesh(scene, "plane", bs.rough_principled("wall")[0], size=4.0)
    wall.rotation_euler = (math.radians(-90.0), 0.0, 0.0)
    return scene, sky


@pytest.mark.parametrize(
    ("model", "elevation_deg"),
    [("MULTIPLE_SCATTERING", 0.0), ("MULTIPLE_SCATTERING", -0.2), ("SINGLE_SCATTERING", -0.2)],
)
def test_a_setting_sun_lights_with_the_part_of_its_disc_above_the_earths_edge(
    addon, tmp_path, model, elevation_deg
):
    """At sunset (the disc's centre at or below the horizon, its top above the Earth's edge
    seen from 100 m) the red light on a wall facing the sun within 4 % of Cycles'."""
    scene, sky = _wall_facing_the_sun(model, elevation_deg)
    whitted, cycles = _sun_share_on_a_wall(tmp_path, scene, sky)
    assert cycles[0] > 0.3
    assert whitted[0] == pytest.approx(cycles[0], rel=0.04)


def test_a_sky_through_colour_nodes_lights_through_them(addon, tmp_path):
    """A Mix of the sky with black at 0.5 before the Background halves the sun's light, as
    in Cycles: within 2 %."""
    scene, sky = _wall_facing_the_sun("MULTIPLE_SCATTERING", 30.0)
    nodes, links = scene.world.node_tree.nodes, scene.world.node_tree.links
    mix = nodes.new("ShaderNodeMix")
    mix.data_type, mix.blend_type = "RGBA", "MIX"
    sockets = {socket.identifier: socket for socket in mix.inputs}
    sockets["Factor_Float"].default_value = 0.5
    sockets["B_Color"].default_value = (0.0, 0.0, 0.0, 1.0)
    links.new(sky.outputs["Color"], sockets["A_Color"])
    result = {socket.identifier: socket for socket in mix.outputs}["Result_Color"]
    links.new(result, nodes["Background"].inputs["Color"])
    whitted, cycles = _sun_share_on_a_wall(tmp_path, scene, sky)
    assert cycles.min() > 0.3
    np.testing.assert_allclose(whitted, cycles, rtol=0.02)


@pytest.mark.parametrize("transparent", [False, True])
def test_the_disc_seen_goes_to_the_environment_pass(addon, tmp_path, transparent):
    """As in Cycles the disc the camera sees is the world's: in the Environment pass (also
    behind transparent film, where Combined is clear), not in Emission."""
    scene, _ = _sky_scene((16, 16), "MULTIPLE_SCATTERING", 20.0, 0.0)
    camera = bs.add_camera(scene, location=(0, 0, 0), lens=800)
    bs.look_at(camera, (0.0, math.cos(math.radians(20.0)), math.sin(math.radians(20.0))))
    scene.render.film_transparent = transparent
    scene.whitted.samples, scene.whitted.adaptive_threshold = 16, 0.0
    ask_for_light_passes(scene)
    passes = bs.render_passes(scene, tmp_path / "passes.exr")
    environment, emission = channel(passes, "Environment"), channel(passes, "Emission")
    combined = channel(passes, "Combined")
    assert environment.max() > 1e5 and emission.max() == 0.0
    if transparent:
        assert combined.max() == 0.0
    else:
        np.testing.assert_allclose(combined.sum(), environment.sum(), rtol=1e-5)


@pytest.mark.parametrize("model", MODELS)
def test_the_camera_sees_the_suns_disc_with_the_suns_light(addon, tmp_path, model):
    """A telephoto view (800 mm, 0.08 degrees a pixel) of the sun: the image's sum times a
    pixel's solid angle, the sun's irradiance, within 1.5 % of Cycles' (adaptive sampling
    off: a disc of millions saturates the display either way)."""
    elevation, rotation = math.radians(20.0), math.radians(30.0)
    scene, _ = _sky_scene((32, 32), model, 20.0, 30.0)
    camera = bs.add_camera(scene, location=(0, 0, 0), lens=800)
    toward = (
        math.sin(rotation) * math.cos(elevation),
        math.cos(rotation) * math.cos(elevation),
        math.sin(elevation),
    )
    bs.look_at(camera, toward)
    scene.whitted.adaptive_threshold = 0.0
    whitted, cycles = _both(scene, tmp_path, whitted_samples=64, cycles_samples=256)
    pixel = (36.0 / 32 / 800) ** 2
    assert cycles.sum(axis=(0, 1)).min() * pixel > 50.0
    np.testing.assert_allclose(whitted.sum(axis=(0, 1)), cycles.sum(axis=(0, 1)), rtol=0.015)


def test_a_transparent_film_hides_the_sky_and_its_disc_but_keeps_their_light(addon, tmp_path):
    scene, _ = _sky_scene((8, 8), "MULTIPLE_SCATTERING", 45.0)
    bs.add_camera(scene, location=(0, 0, 5), type="ORTHO", ortho_scale=1.0)
    bs.add_mesh(scene, "plane", bs.rough_principled("floor")[0], size=0.5)  # the centre only
    scene.whitted.samples = 4
    opaque = bs.render(scene, tmp_path / "opaque.exr")["rgba"]
    scene.render.film_transparent = True
    clear = bs.render(scene, tmp_path / "clear.exr")["rgba"]
    assert clear[0, 0, 3] == 0.0 and clear[0, 0, :3].max() == 0.0  # the sky, not the floor
    np.testing.assert_allclose(clear[4, 4], opaque[4, 4], rtol=1e-6)  # the floor, lit alike


@pytest.mark.parametrize(
    ("turbidity", "sun"),
    [(2.2, (0.3, 0.5, 0.6)), (6.0, (0.8, 0.1, 0.1))],
    ids=["clear", "hazy_low"],
)
@pytest.mark.parametrize("view", VIEWS)
def test_a_preetham_sky_matches_cycles(addon, tmp_path, turbidity, sun, view):
    """Preetham's model (engine.tracer.preetham) along wide views, a clear sky with a high
    sun and a hazy one with a low sun: every channel's mean within 0.5 % of Cycles, and
    pixels within 1 % on average (the table's interpolation). It used to be read as
    Multiple Scattering, 3 times as bright."""
    size = (24, 24)
    scene, sky = _sky_scene(size, "PREETHAM", disc=False)
    sky.turbidity, sky.sun_direction = turbidity, sun
    rotation = tuple(map(math.radians, VIEWS[view]))
    bs.add_camera(scene, location=(0, 0, 0), rotation=rotation, lens=18)
    whitted, cycles = _both(scene, tmp_path)
    np.testing.assert_allclose(whitted.mean(axis=(0, 1)), cycles.mean(axis=(0, 1)), rtol=0.005)
    assert (np.abs(whitted - cycles) / np.maximum(cycles, 1e-3)).mean() < 0.01


def test_a_preetham_sky_has_its_sun_along_its_direction_and_no_disc(addon):
    from whitted.engine.sync import sync_scene
    from whitted.engine.tracer.sky import sky_radiance

    scene, sky = _sky_scene((8, 8), "PREETHAM")
    sky.sun_direction = (0.0, -0.6, 0.8)
    bs.add_camera(scene)
    notes: list[str] = []
    synced, _ = sync_scene(bpy.context.evaluated_depsgraph_get(), notes=notes)
    assert not [note for note in notes if "Preetham" in note or "PREETHAM" in note], notes
    table = synced.world.background_texture.table
    np.testing.assert_allclose(table.sun_direction, (0.0, -0.6, 0.8), atol=1e-9)
    assert synced.world.sun is None  # Preetham's sky has no disc
    toward, away = sky_radiance(table, np.array([[0.0, -0.6, 0.8], [0.0, 0.6, 0.8]]))
    assert toward.sum() > 2.0 * away.sum()


def test_a_hosek_wilkie_sky_is_read_as_multiple_scattering_and_noted(addon):
    from whitted.engine.sync import sync_scene

    scene, _ = _sky_scene((8, 8), "HOSEK_WILKIE")
    bs.add_camera(scene)
    notes: list[str] = []
    sync_scene(bpy.context.evaluated_depsgraph_get(), notes=notes)
    assert any("Hosek-Wilkie sky read as Multiple Scattering" in note for note in notes), notes
