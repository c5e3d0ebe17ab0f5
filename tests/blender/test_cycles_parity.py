"""The same scene rendered by Whitted and by Cycles (direct light only) agrees."""

from __future__ import annotations

import math

import blender_support as bs
import numpy as np
import pytest

LIGHTS = {
    "point": ("POINT", (0.5, 0.3, 2.0), {"energy": 100.0, "shadow_soft_size": 0.0}),
    "spot": (
        "SPOT",
        (0.0, 0.0, 2.5),
        {
            "energy": 300.0,
            "spot_size": math.radians(60),
            "spot_blend": 0.4,
            "shadow_soft_size": 0.0,
        },
    ),
    "sun": ("SUN", (0.0, 0.0, 5.0), {"energy": 3.0, "angle": 0.0}),
    "sized point": ("POINT", (0.5, 0.3, 2.0), {"energy": 100.0, "shadow_soft_size": 0.5}),
    "sized sun": ("SUN", (0.0, 0.0, 5.0), {"energy": 3.0, "angle": math.radians(10)}),
    "area": ("AREA", (0.0, 0.0, 1.5), {"energy": 60.0, "size": 1.0}),
}

# A sized light's irradiance on an unoccluded floor equals that of a point (a sphere above the
# horizon) or of a zero-angle sun, so these cases also put a 1 m card (seen by shadow rays
# only) between light and floor: its penumbra shows the light's size.
SOFT_SHADOW_CARDS = {"sized point": (0.4, 0.2, 1.0), "sized sun": (0.0, 0.0, 2.5)}


def _floor_scene(kind: str, location, data: dict):
    scene = bs.new_scene(engine="WHITTED", size=(32, 32))
    bs.add_camera(scene, location=(0, 0, 5), type="ORTHO", ortho_scale=6.0)
    floor = bs.principled(
        "floor", Base_Color=(0.5, 0.5, 0.5, 1), Roughness=1.0, Specular_IOR_Level=0.0
    )
    bs.add_mesh(scene, "plane", floor, size=40)
    light = bs.add_light(scene, kind, location, **data)
    bs.look_at(light, (0.6, -0.4, 0.0) if kind == "SPOT" else (0.3, 0.2, 0.0))
    if kind == "SUN":
        bs.look_at(light, (1.5, 1.0, 0.0))
    scene.whitted.samples, scene.whitted.shadow_samples = 16, 64
    return scene


def _both(scene, tmp_path, cycles_samples: int) -> tuple[np.ndarray, np.ndarray]:
    bs.use_box_filter(scene)
    whitted = bs.render(scene, tmp_path / "whitted.exr")["rgba"]
    bs.use_cycles(scene, cycles_samples)
    cycles = bs.render(scene, tmp_path / "cycles.exr")["rgba"]
    return whitted, cycles


@pytest.mark.parametrize("name", sorted(LIGHTS))
def test_light_units_match_cycles_on_a_lambert_floor(addon, tmp_path, name):
    kind, location, data = LIGHTS[name]
    scene = _floor_scene(kind, location, data)
    if name in SOFT_SHADOW_CARDS:
        card = bs.add_mesh(scene, "plane", size=1.0, location=SOFT_SHADOW_CARDS[name])
        card.visible_camera = False
    sized = kind == "AREA" or name in SOFT_SHADOW_CARDS
    whitted, cycles = _both(scene, tmp_path, 256 if sized else 16)  # sized lights: noisier
    lit = cycles[..., 0] > 1e-3
    lit &= ~bs.edge_pixels(lit)  # a spot cone's rim is anti-aliasing, not light units
    assert lit.sum() > 100
    error = np.abs(whitted[..., :3] - cycles[..., :3])[lit] / cycles[..., :3][lit]
    assert error.mean() < 0.02, f"{name}: mean relative error {error.mean():.4f}"


CAMERAS = {
    "perspective shift auto fit": ((48, 32), {"shift_x": 0.1, "shift_y": -0.05}, {}),
    "perspective horizontal fit": ((32, 48), {"sensor_fit": "HORIZONTAL", "lens": 35.0}, {}),
    "perspective vertical fit": (
        (48, 32),
        {"sensor_fit": "VERTICAL", "sensor_height": 20.0, "shift_y": 0.1},
        {},
    ),
    "orthographic": ((40, 32), {"type": "ORTHO", "ortho_scale": 6.0, "shift_x": 0.1}, {}),
    "non-square pixels": ((48, 32), {}, {"pixel_aspect_x": 2.0}),
}


@pytest.mark.parametrize("name", list(CAMERAS))
def test_camera_framing_matches_cycles_silhouettes(addon, tmp_path, name):
    size, camera_data, render_data = CAMERAS[name]
    scene = bs.new_scene(size=size)
    scene.render.film_transparent = True
    for key, value in render_data.items():
        setattr(scene.render, key, value)
    camera = bs.add_camera(scene, location=(0.5, -7.0, 2.5), **camera_data)
    bs.look_at(camera, (0.0, 0.0, 0.0))
    cube = bs.add_mesh(scene, "cube", size=1.6, location=(-1.2, 0.0, 0.0))
    cube.rotation_euler.z = math.radians(30)
    bs.add_mesh(scene, "uv_sphere", radius=0.9, location=(1.3, 0.5, 0.2))
    scene.whitted.samples = 4
    whitted, cycles = _both(scene, tmp_path, 4)
    mask_w, mask_c = whitted[..., 3] > 0.5, cycles[..., 3] > 0.5
    assert mask_c.sum() > 50
    wrong = mask_w != mask_c
    assert not np.any(wrong & ~bs.edge_pixels(mask_c)), f"{name}: {wrong.sum()} pixels differ"


def test_flat_smooth_and_custom_normals_shade_as_in_cycles(addon, tmp_path):
    import bpy

    scene = bs.new_scene(size=(48, 32))
    bs.add_camera(scene, location=(0, 0, 10), type="ORTHO", ortho_scale=6.0)
    sun = bs.add_light(scene, "SUN", (0, 0, 5), energy=2.0)
    bs.look_at(sun, (1.0, 0.8, -3.0))
    grey = bs.principled(
        "grey", Base_Color=(0.7, 0.7, 0.7, 1), Roughness=1.0, Specular_IOR_Level=0.0
    )
    bs.add_mesh(scene, "ico_sphere", grey, subdivisions=2, radius=1.0, location=(-1.5, 0.6, 0))
    bs.add_mesh(scene, "ico_sphere", grey, subdivisions=2, radius=1.0, location=(1.5, 0.6, 0))
    bpy.ops.object.shade_smooth()
    plane = bs.add_mesh(scene, "plane", grey, size=0.8, location=(0, -1.4, 0))
    plane.data.normals_split_custom_set([(0.3, 0.3, 0.9055)] * len(plane.data.loops))
    scene.whitted.samples = 64
    whitted, cycles = _both(scene, tmp_path, 64)
    lit = cycles[..., 0] > 0.1 * cycles[..., 0].max()
    regions = {"flat": np.s_[:, :20], "custom": np.s_[:, 20:28], "smooth": np.s_[:, 28:]}
    for name, region in regions.items():
        w, c, mask = whitted[region][..., 0], cycles[region][..., 0], lit[region]
        error = np.abs(w - c)[mask] / c[mask]
        assert mask.sum() > 20 and error.mean() < 0.02, f"{name}: {error.mean():.4f}"


# The default Principled BSDF (Base Color 0.8, Specular IOR Level 0.5, Roughness 0.5): the
# dielectric layer takes its albedo from the diffuse below and adds its own (see
# docs/materials.md). The old mapping (Kd = c, Ks = Ka_glossy = F0) was 4-5% too bright on both.
# Tolerances: (mean per-pixel relative error, overall brightness); per pixel, the point light's
# Blinn-Phong highlight differs in shape from Cycles' GGX one.
DEFAULT_PRINCIPLED_LIGHTING = {"point light": (0.03, 0.015), "uniform world": (0.015, 0.01)}


@pytest.mark.parametrize("lighting", list(DEFAULT_PRINCIPLED_LIGHTING))
def test_default_principled_brightness_matches_cycles(addon, tmp_path, lighting):
    scene = bs.new_scene(size=(32, 32))
    bs.add_camera(scene, location=(0, 0, 5), type="ORTHO", ortho_scale=6.0)
    material = bs.principled(
        "default", Base_Color=(0.8, 0.8, 0.8, 1), Roughness=0.5, Specular_IOR_Level=0.5
    )
    bs.add_mesh(scene, "plane", material, size=40)
    if lighting == "point light":
        bs.add_light(scene, "POINT", (0.5, 0.3, 2.0), energy=100.0, shadow_soft_size=0.0)
    else:
        background = scene.world.node_tree.nodes["Background"]
        background.inputs["Color"].default_value = (1.0, 1.0, 1.0, 1.0)
        background.inputs["Strength"].default_value = 1.0
    scene.whitted.samples = 4
    whitted, cycles = _both(scene, tmp_path, 16 if lighting == "point light" else 64)
    w, c = whitted[..., :3].mean(axis=2), cycles[..., :3].mean(axis=2)
    error = np.abs(w - c) / c
    per_pixel, overall = DEFAULT_PRINCIPLED_LIGHTING[lighting]
    assert error.mean() < per_pixel, f"{lighting}: mean relative error {error.mean():.4f}"
    bias = w.sum() / c.sum() - 1.0
    assert abs(bias) < overall, f"{lighting}: overall brightness off by {bias:+.4f}"


def _bokeh_moments(image: np.ndarray) -> tuple[float, np.ndarray, np.ndarray, complex]:
    """Total intensity, centroid (x, y), variance along x and y, and the fifth complex
    moment (its angle is five times the orientation of a five-fold shape)."""
    w = image[..., 0].astype(np.float64)
    j, i = np.mgrid[0 : w.shape[0], 0 : w.shape[1]] + 0.5
    total = w.sum()
    cx, cy = (w * i).sum() / total, (w * j).sum() / total
    variance = np.array([(w * (i - cx) ** 2).sum(), (w * (j - cy) ** 2).sum()]) / total
    fifth = (w * ((i - cx) + 1j * (j - cy)) ** 5).sum() / total
    return total, np.array([cx, cy]), variance, fifth


BOKEH_CAMERAS = {
    # f/0.5 at 50 mm: a 5 cm aperture radius
    "perspective": ({"type": "PERSP"}, 0.5, 0.008),
    # orthographic: 1 / (2 f-stop) = 12.5 cm, 48 px per metre
    "orthographic": ({"type": "ORTHO", "ortho_scale": 1.0}, 4.0, 0.027),
}


@pytest.mark.parametrize("camera", list(BOKEH_CAMERAS))
def test_depth_of_field_blurs_a_near_point_into_cycles_bokeh(addon, tmp_path, camera):
    """A glowing bead 0.5 m away, in focus at 10 m, through a five-bladed anamorphic lens:
    a turned, squeezed pentagon about 6 px across, upside down (in front of the plane of
    focus)."""
    camera_data, fstop, bead_radius = BOKEH_CAMERAS[camera]
    scene = bs.new_scene(size=(48, 48))
    dof = bs.add_camera(scene, location=(0.0, 0.0, 0.0), **camera_data).data.dof
    dof.use_dof, dof.focus_distance, dof.aperture_fstop = True, 10.0, fstop
    dof.aperture_blades, dof.aperture_rotation, dof.aperture_ratio = 5, 0.3, 1.5
    glow = bs.principled(
        "glow", Base_Color=(0, 0, 0, 1), Emission_Color=(1, 1, 1, 1), Emission_Strength=1.0
    )
    bs.add_mesh(scene, "uv_sphere", glow, radius=bead_radius, location=(0.0, 0.0, -0.5))
    scene.world.color = (0.0, 0.0, 0.0)
    scene.whitted.samples, scene.whitted.adaptive_threshold = 512, 0.0
    whitted, cycles = _both(scene, tmp_path, 512)
    total_w, centre_w, variance_w, fifth_w = _bokeh_moments(whitted)
    total_c, centre_c, variance_c, fifth_c = _bokeh_moments(cycles)
    assert total_w == pytest.approx(total_c, rel=0.05)
    np.testing.assert_allclose(centre_w, centre_c, atol=0.2)
    assert variance_c[1] > 1.8 * variance_c[0]  # squeezed in x by the ratio
    np.testing.assert_allclose(variance_w, variance_c, rtol=0.08)
    turn = np.degrees(np.angle(fifth_w / fifth_c))  # 5x the pentagons' relative turn
    # 30 degrees: 6 of the aperture's turn (noise of 512 samples); a mirrored or inverted
    # pentagon turns by 36
    assert abs(turn) < 30.0, f"bokeh turned by {turn / 5:.1f} degrees against Cycles'"


def _moving_bead_scene(position: str):
    """A glowing bead crossing an orthographic view at 2 m (16 px) per frame, keyed
    linearly, rendered at frame 1 with a half-frame shutter at ``position``."""
    scene = bs.new_scene(size=(64, 32))
    bs.add_camera(scene, location=(0.0, 0.0, 5.0), type="ORTHO", ortho_scale=8.0)
    glow = bs.principled(
        "glow", Base_Color=(0, 0, 0, 1), Emission_Color=(1, 1, 1, 1), Emission_Strength=1.0
    )
    bead = bs.add_mesh(scene, "uv_sphere", glow, radius=0.15)
    bs.key_linearly(bead, "location", {0: (-2.0, 0.0, 0.0), 2: (2.0, 0.0, 0.0)})
    scene.frame_set(1)
    scene.world.color = (0.0, 0.0, 0.0)
    scene.render.use_motion_blur = True
    scene.render.motion_blur_shutter, scene.render.motion_blur_position = 0.5, position
    scene.whitted.samples, scene.whitted.adaptive_threshold = 256, 0.0
    return scene


def _streak(image: np.ndarray) -> tuple[float, float, float]:
    """Total intensity, centroid x and variance along x, in pixels."""
    column = image[..., 0].astype(np.float64).sum(axis=0)
    i = np.arange(column.shape[0]) + 0.5
    total = column.sum()
    centre = (column * i).sum() / total
    return total, centre, (column * (i - centre) ** 2).sum() / total


@pytest.mark.parametrize("position, centre_px", [("CENTER", 32.0), ("START", 36.0), ("END", 28.0)])
def test_motion_blur_streaks_a_keyed_object_as_cycles_does(addon, tmp_path, position, centre_px):
    """The shutter sees 1 m (8 px) of the path: centred on the frame's position, or
    starting there; Whitted's 8 instants spread it with variance 8^2 * 63 / (12 * 64)."""
    scene = _moving_bead_scene(position)
    scene.render.use_motion_blur = False
    sharp = _streak(bs.render(scene, tmp_path / "sharp.exr")["rgba"])
    scene.render.use_motion_blur = True
    whitted, cycles = _both(scene, tmp_path, 256)
    whitted, cycles = _streak(whitted), _streak(cycles)
    assert whitted[0] == pytest.approx(sharp[0], rel=0.04)  # no light gained or lost
    assert whitted[1] == pytest.approx(centre_px, abs=0.1)
    assert cycles[1] == pytest.approx(centre_px, abs=0.1)
    instants = 8.0**2 * 63 / (12 * 64)
    assert whitted[2] - sharp[2] == pytest.approx(instants, rel=0.05)
    assert whitted[2] == pytest.approx(cycles[2], rel=0.05)


@pytest.mark.parametrize("curve", ["open at the ends", "closing"])
def test_a_shaped_shutter_curve_streaks_as_in_cycles(addon, tmp_path, curve):
    """Blender's shutter curve: open at its ends and shut mid-way (a wider streak than the
    open shutter's), or closing as time runs (the streak's weight moves back along the path,
    which a curve read backwards would move forwards)."""
    scene = _moving_bead_scene("CENTER")
    points = scene.render.motion_blur_shutter_curve.curves[0].points
    if curve == "open at the ends":
        points[1].location = (0.5, 0.0)
    else:
        points[2].location = (1.0, 0.0)
        points.remove(points[1])
    scene.whitted.shutter_instants = 16
    whitted, cycles = _both(scene, tmp_path, 256)
    whitted, cycles = _streak(whitted), _streak(cycles)
    open_shutter = 8.0**2 / 12  # the 8 px path with the shutter open throughout
    if curve == "open at the ends":
        assert cycles[2] > 1.3 * open_shutter
        assert whitted[1] == pytest.approx(32.0, abs=0.1)  # symmetric about the frame
    else:
        assert cycles[1] < 32.0 - 1.0  # the bead moves +x: the weight stays behind
        assert whitted[1] == pytest.approx(cycles[1], abs=0.2)
    assert whitted[2] == pytest.approx(cycles[2], rel=0.05)


def _emission(strength: float, color=(1.0, 0.8, 0.6, 1.0)):
    import bpy

    material = bpy.data.materials.new("emission")
    nodes = material.node_tree.nodes
    nodes.remove(nodes["Principled BSDF"])
    shader = nodes.new("ShaderNodeEmission")
    shader.inputs["Strength"].default_value, shader.inputs["Color"].default_value = strength, color
    material.node_tree.links.new(shader.outputs[0], nodes["Material Output"].inputs["Surface"])
    return material


@pytest.mark.parametrize("facing", ["down", "up"])
def test_an_emissive_mesh_lights_the_floor_as_in_cycles(addon, tmp_path, facing):
    """Cycles lights the scene with emissive surfaces, from both of their sides."""
    scene = bs.new_scene(engine="WHITTED", size=(32, 32))
    bs.add_camera(scene, location=(0, 0, 5), type="ORTHO", ortho_scale=6.0)
    floor = bs.principled(
        "floor", Base_Color=(0.5, 0.5, 0.5, 1), Roughness=1.0, Specular_IOR_Level=0.0
    )
    bs.add_mesh(scene, "plane", floor, size=40)
    panel = bs.add_mesh(scene, "plane", _emission(4.0), size=1.5, location=(0.4, -0.2, 1.2))
    panel.rotation_euler = (math.radians(180.0 if facing == "down" else 20.0), 0.0, 0.3)
    panel.visible_camera = False
    _assert_emitter_lights_the_floor_alike(scene, tmp_path)


def _assert_emitter_lights_the_floor_alike(scene, tmp_path) -> None:
    """Whitted (16 samples, 64 shadow samples) and Cycles (256 samples) agree within 3 % on
    average over the floor the emitter lights."""
    scene.whitted.samples, scene.whitted.shadow_samples = 16, 64
    whitted, cycles = _both(scene, tmp_path, 256)
    lit = cycles[..., 0] > 1e-3
    error = np.abs(whitted[..., :3] - cycles[..., :3])[lit] / cycles[..., :3][lit]
    assert lit.sum() > 500
    assert error.mean() < 0.03, f"mean relative error {error.mean():.4f}"


@pytest.mark.parametrize("spread_deg", [120.0, 60.0, 30.0])
def test_an_area_lights_spread_matches_cycles_on_a_lambert_floor(addon, tmp_path, spread_deg):
    """Spread narrows an area light into a soft box (Cycles' slatted grid), brighter below it
    and dark beyond its opening. Per pixel both engines are noisy under the steep angular cut
    (about 5 % here), so the test compares the light on the floor, its brighter half and the
    lit footprint."""
    scene = _floor_scene("AREA", (0.0, 0.0, 1.5), {"energy": 60.0, "size": 1.0})
    light = next(o for o in scene.objects if o.type == "LIGHT")
    light.data.spread = math.radians(spread_deg)
    scene.whitted.shadow_samples = 256
    whitted, cycles = _both(scene, tmp_path, 1024)
    w, c = whitted[..., 0], cycles[..., 0]
    assert w.sum() == pytest.approx(c.sum(), rel=0.02)
    bright = c > 0.5 * c.max()
    assert w[bright].sum() == pytest.approx(c[bright].sum(), rel=0.02)
    lit_w, lit_c = w > 1e-3, c > 1e-3
    assert not np.any((lit_w != lit_c) & ~bs.edge_pixels(lit_c))


def test_an_emissive_analytic_sphere_lights_the_floor_as_cycles_mesh_sphere(addon, tmp_path):
    """Cycles renders the emissive UV sphere as a mesh light; Whitted traces it as an exact
    sphere of the same radiance."""
    import bpy

    scene = bs.new_scene(engine="WHITTED", size=(32, 32))
    bs.add_camera(scene, location=(0, 0, 5), type="ORTHO", ortho_scale=6.0)
    floor = bs.principled(
        "floor", Base_Color=(0.5, 0.5, 0.5, 1), Roughness=1.0, Specular_IOR_Level=0.0
    )
    bs.add_mesh(scene, "plane", floor, size=40)
    ball = bs.add_mesh(
        scene,
        "uv_sphere",
        _emission(5.0),
        radius=0.5,
        segments=96,
        ring_count=48,
        location=(0.3, -0.2, 1.5),
    )
    bpy.ops.object.shade_smooth()
    ball.visible_camera = False
    ball.whitted.analytic_sphere = True
    _assert_emitter_lights_the_floor_alike(scene, tmp_path)


TINT = (0.8, 0.4, 0.2, 1.0)


def _tinted(kind: str):
    """A material of one transmissive shader of colour TINT (Principled: Base Color)."""
    import bpy

    material = bpy.data.materials.new(kind)
    tree = material.node_tree
    tree.nodes.remove(tree.nodes["Principled BSDF"])
    node = tree.nodes.new(kind)
    if kind == "ShaderNodeBsdfPrincipled":
        node.inputs["Base Color"].default_value = TINT
        node.inputs["Transmission Weight"].default_value = 1.0
    else:
        node.inputs["Color"].default_value = TINT
    if "Roughness" in node.inputs:
        node.inputs["Roughness"].default_value = 0.0
    tree.links.new(node.outputs[0], tree.nodes["Material Output"].inputs["Surface"])
    return material


@pytest.mark.parametrize(
    "kind",
    [
        "ShaderNodeBsdfPrincipled",
        "ShaderNodeBsdfGlass",
        "ShaderNodeBsdfRefraction",
        "ShaderNodeBsdfTransparent",
    ],
)
def test_coloured_glass_tints_the_view_through_it_as_in_cycles(addon, tmp_path, kind):
    """A 0.2 m slab in front of a white emitter: Cycles tints at every crossing (the Glass,
    Refraction and Transparent colour c twice, c^2; the Principled glass once, c). Measured at
    the centre, where the slab is seen face on: within 2 % per channel (512 Cycles samples)."""
    import bpy

    scene = bs.new_scene(engine="WHITTED", size=(8, 8))
    bs.add_camera(scene, location=(0, 0, 10), lens=200)
    glow = bpy.data.materials.new("glow")
    tree = glow.node_tree
    tree.nodes.remove(tree.nodes["Principled BSDF"])
    emission = tree.nodes.new("ShaderNodeEmission")
    tree.links.new(emission.outputs[0], tree.nodes["Material Output"].inputs["Surface"])
    bs.add_mesh(scene, "plane", glow, size=20)
    bs.add_mesh(scene, "cube", _tinted(kind), location=(0, 0, 5), scale=(3, 3, 0.1))
    scene.whitted.samples = 4
    whitted = bs.render(scene, tmp_path / "whitted.exr")["rgba"][3:5, 3:5, :3]
    bs.use_cycles(scene, 512)
    cycles = scene.cycles
    cycles.max_bounces = cycles.transmission_bounces = cycles.glossy_bounces = 16
    cycles.transparent_max_bounces = 16
    reference = bs.render(scene, tmp_path / "cycles.exr")["rgba"][3:5, 3:5, :3]
    colour = np.array(TINT[:3])
    expected_tint = colour if kind == "ShaderNodeBsdfPrincipled" else colour**2
    assert reference.mean(axis=(0, 1)) / expected_tint == pytest.approx(np.full(3, 0.93), abs=0.08)
    np.testing.assert_allclose(whitted, reference, rtol=0.02)


def test_a_transparent_shaders_colour_tints_its_shadow_as_in_cycles(addon, tmp_path):
    """Cycles' shadow rays pass through a Transparent BSDF, tinted by its colour, and so do
    Whitted's: a sun-lit floor seen through a tinted card over its left half is c (view)
    times c (shadow) of the open floor. Within 2 % per pixel (Cycles' own noise reaches
    1.3 % at 64 samples) and 0.5 % on average."""
    scene = _floor_scene("SUN", (0.0, 0.0, 5.0), {"energy": 3.0, "angle": 0.0})
    sun = next(o for o in scene.objects if o.type == "LIGHT")
    sun.rotation_euler = (0.0, 0.0, 0.0)
    bs.add_mesh(
        scene, "plane", _tinted("ShaderNodeBsdfTransparent"), size=6.0, location=(-3.0, 0, 1)
    )
    whitted, cycles = _both(scene, tmp_path, 64)
    card = cycles[:, :12, :3]  # x < -1: under the card, away from its edge
    np.testing.assert_allclose(whitted[:, :12, :3], card, rtol=0.02)
    np.testing.assert_allclose(
        whitted[:, :12, :3].mean(axis=(0, 1)), card.mean(axis=(0, 1)), rtol=0.005
    )
    open_floor = cycles[:, 20:, :3]
    np.testing.assert_allclose(
        card.mean(axis=(0, 1)), open_floor.mean(axis=(0, 1)) * np.square(TINT[:3]), rtol=0.01
    )


def _coated_floor(weight: float, tint, roughness: float, lit_by: str):
    """A grey Lambert floor (Specular IOR Level 0) under a coat, seen from straight above:
    lit by a sun 40 degrees off the view (its diffuse light), or only mirroring a white
    world the floor's diffuse part does not see."""
    import bpy

    scene = bs.new_scene(engine="WHITTED", size=(8, 8))
    bs.add_camera(scene, location=(0, 0, 5), type="ORTHO", ortho_scale=1.0)
    floor = bs.principled("coated", Base_Color=(0.5, 0.5, 0.5, 1), Roughness=1.0)
    node = floor.node_tree.nodes["Principled BSDF"]
    node.inputs["Specular IOR Level"].default_value = 0.0
    node.inputs["Coat Weight"].default_value = weight
    node.inputs["Coat Roughness"].default_value = roughness
    node.inputs["Coat Tint"].default_value = tint
    bs.add_mesh(scene, "plane", floor, size=4.0)
    if lit_by == "sun":
        sun = bs.add_light(scene, "SUN", (0, 0, 5), energy=3.0, angle=0.0)
        sun.rotation_euler = (math.radians(40.0), 0.0, 0.0)
    else:
        background = scene.world.node_tree.nodes["Background"]
        background.inputs["Color"].default_value = (1.0, 1.0, 1.0, 1.0)
        background.inputs["Strength"].default_value = 1.0
        scene.world.cycles_visibility.diffuse = False
    del bpy
    return scene


@pytest.mark.parametrize(
    "weight, tint, roughness, lit_by, rtol",
    [
        (1.0, (1.0, 1.0, 1.0, 1.0), 0.03, "sun", 0.01),
        (1.0, (1.0, 0.5, 0.25, 1.0), 0.03, "sun", 0.01),
        (0.5, (0.2, 0.6, 1.0, 1.0), 0.03, "sun", 0.01),
        (1.0, (1.0, 1.0, 1.0, 1.0), 0.03, "world", 0.03),
        (0.5, (1.0, 1.0, 1.0, 1.0), 0.03, "world", 0.03),
    ],
)
def test_a_principled_coat_layers_over_the_base_as_in_cycles(
    addon, tmp_path, weight, tint, roughness, lit_by, rtol
):
    """The coat darkens and tints the light of the base below it (sun) and reflects the
    world itself, as a mirror when smooth (world): the mean over the view against Cycles
    (256 samples)."""
    scene = _coated_floor(weight, tint, roughness, lit_by)
    scene.whitted.samples = 4
    whitted = bs.render(scene, tmp_path / "whitted.exr")["rgba"][..., :3].mean(axis=(0, 1))
    bs.use_cycles(scene, 256)
    scene.cycles.max_bounces = scene.cycles.glossy_bounces = 4
    cycles = bs.render(scene, tmp_path / "cycles.exr")["rgba"][..., :3].mean(axis=(0, 1))
    np.testing.assert_allclose(whitted, cycles, rtol=rtol)


def _linking_scene():
    """A 32 x 16 view from above (4 m wide) and a grey Lambert material for its surfaces."""
    scene = bs.new_scene(engine="WHITTED", size=(32, 16))
    bs.add_camera(scene, location=(0, 0, 5), type="ORTHO", ortho_scale=4.0)
    grey = bs.principled("grey", Base_Color=(0.5, 0.5, 0.5, 1), Roughness=1.0)
    grey.node_tree.nodes["Principled BSDF"].inputs["Specular IOR Level"].default_value = 0.0
    return scene, grey


def _assert_halves_alike(scene, tmp_path) -> np.ndarray:
    """Whitted and Cycles (16 samples) agree within 1 % on the mean of each half of the
    view; returns Cycles' image."""
    whitted, cycles = _both(scene, tmp_path, 16)
    for half in (slice(2, 14), slice(18, 30)):
        np.testing.assert_allclose(
            whitted[4:12, half, :3].mean(axis=(0, 1)),
            cycles[4:12, half, :3].mean(axis=(0, 1)),
            rtol=0.01,
        )
    return cycles


@pytest.mark.parametrize("state", ["INCLUDE", "EXCLUDE"])
def test_light_linking_lights_the_receivers_as_in_cycles(addon, tmp_path, state):
    """Two floor halves under two suns: one sun links the left half (included: only it is
    lit by that sun; excluded: all but it). The halves' light within 1 % of Cycles'."""
    import bpy

    scene, grey = _linking_scene()
    left = bs.add_mesh(scene, "plane", grey, size=2.0, location=(-1, 0, 0))
    bs.add_mesh(scene, "plane", grey, size=2.0, location=(1, 0, 0))
    linked = bs.add_light(scene, "SUN", (0, 0, 5), energy=3.0, angle=0.0)
    bs.add_light(scene, "SUN", (0, 0, 5), energy=1.0, angle=0.0, color=(0.2, 0.4, 1.0))
    receivers = bpy.data.collections.new("receivers")
    receivers.objects.link(left)
    receivers.collection_objects[0].light_linking.link_state = state
    linked.light_linking.receiver_collection = receivers
    cycles = _assert_halves_alike(scene, tmp_path)
    assert not np.allclose(cycles[8, 8, :3], cycles[8, 24, :3], rtol=0.1)  # the link shows


def test_shadow_linking_lets_only_the_blockers_shadow_as_in_cycles(addon, tmp_path):
    """Two cards above a floor, hidden from the camera; the sun's blocker collection
    excludes the left card: only the right one shadows, in both engines (within 1 %)."""
    import bpy

    scene, grey = _linking_scene()
    bs.add_mesh(scene, "plane", grey, size=8.0)
    cards = [bs.add_mesh(scene, "plane", grey, size=1.5, location=(x, 0, 1)) for x in (-1, 1)]
    for card in cards:
        card.visible_camera = False
    sun = bs.add_light(scene, "SUN", (0, 0, 5), energy=3.0, angle=0.0)
    blockers = bpy.data.collections.new("blockers")
    blockers.objects.link(cards[0])
    blockers.collection_objects[0].light_linking.link_state = "EXCLUDE"
    sun.light_linking.blocker_collection = blockers
    whitted, cycles = _both(scene, tmp_path, 16)
    np.testing.assert_allclose(whitted[6:10, :, 0], cycles[6:10, :, 0], rtol=0.01, atol=1e-4)
    assert cycles[8, 8, 0] > 0.3 and cycles[8, 24, 0] < 1e-3  # left lit through, right shadowed


def test_a_smooth_coat_over_rough_metal_under_a_white_world_matches_cycles(addon, tmp_path):
    """The base's rough lobe keeps its ambient light under the coat, dimmed by what passes
    the coat, and the coat mirrors the world: the mean within 3 % of Cycles per channel."""

    def metal():
        return bs.principled(
            "coated metal",
            Base_Color=(0.9, 0.5, 0.2, 1),
            Metallic=1.0,
            Roughness=0.5,
            Coat_Weight=1.0,
            Coat_Roughness=0.03,
        )

    whitted, cycles = bs.white_world_reflectance(metal, tmp_path)
    np.testing.assert_allclose(whitted, cycles, rtol=0.03)


def test_light_linking_follows_an_instancer_as_in_cycles(addon, tmp_path):
    """A collection of one tile instanced twice; the linked sun's receivers include the
    first instancer: only its instance is lit by that sun, in both engines."""
    import bpy

    scene, grey = _linking_scene()
    tile = bs.add_mesh(scene, "plane", grey, size=2.0)
    bs.instance_collection(scene, tile, [(-1.0, 0.0, 0.0), (1.0, 0.0, 0.0)])
    first = next(o for o in scene.objects if o.name.endswith("instance 0"))
    sun = bs.add_light(scene, "SUN", (0, 0, 5), energy=3.0, angle=0.0)
    bs.add_light(scene, "SUN", (0, 0, 5), energy=1.0, angle=0.0, color=(0.2, 0.4, 1.0))
    receivers = bpy.data.collections.new("receivers")
    receivers.objects.link(first)
    sun.light_linking.receiver_collection = receivers
    cycles = _assert_halves_alike(scene, tmp_path)
    assert cycles[8, 8, 0] > 3 * cycles[8, 24, 0]  # the first instance alone gets the sun


def test_a_zero_spread_lights_as_a_narrow_beam_as_in_cycles(addon, tmp_path):
    """Spread 0 (allowed by Blender) is a beam in Cycles; Whitted renders it as 1 degree:
    the light on the floor within 5 % of Cycles' (64 samples)."""
    scene = _floor_scene("AREA", (0.0, 0.0, 1.5), {"energy": 60.0, "size": 1.0})
    next(o for o in scene.objects if o.type == "LIGHT").data.spread = 0.0
    scene.whitted.shadow_samples = 256
    whitted, cycles = _both(scene, tmp_path, 64)
    assert cycles[..., 0].sum() > 0.0
    assert whitted[..., 0].sum() == pytest.approx(cycles[..., 0].sum(), rel=0.05)
