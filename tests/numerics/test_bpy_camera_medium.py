"""Issue 4, case 8 through Blender: the camera inside glass starts in the right medium.

A bpy scene: a camera 5 m from an air bubble (a smooth-shaded 64 x 32 UV sphere, r = 1 m,
Principled BSDF with IOR 1.0, Transmission Weight 1, Roughness 0) in front of an emissive
plane (Emission, strength 1) that fills the view and catches every ray leaving the bubble
inside its critical angle; the world is black. The plane is hidden from mirror rays
(``visible_glossy = False``): totally reflected light bouncing inside the enclosure (the
glass cube's own walls reflect totally too) never reaches it. Rendered with the Whitted
engine through ``bpy.ops.render.render`` and read back from the EXR.

With everything inside a closed glass object (IOR 1.5: a UV sphere mesh, the same sphere
made analytic, a cube), the renderer must find that the camera sits in glass, say so in
its plan (``LAST_STATS["plan"]``), and the bubble then reflects totally every ray beyond
the critical angle asin(1 / 1.5): a dark ring between the critical-angle radius and the
rim, lit inside it, both edges predicted per pixel from the camera geometry. With the camera
in air (no enclosure, a closed opaque cube around it, an open glass box around it that ray
parity alone would call inside, a single glass Plane above it, a closed glass ball beside
it), the plan says nothing about camera media and the bubble, index-matched with air, is
invisible: every pixel shows the emitter.
"""

from __future__ import annotations

import math
from pathlib import Path

import blender_support as bs
import bpy
import numpy as np
import pytest
from numerics_support import assert_finite

SIZE = 48
FIELD_OF_VIEW = math.radians(40.0)
EYE_DISTANCE = 5.0  # camera to bubble centre, m
BUBBLE_R = 1.0
GLASS, AIR = 1.5, 1.0
EMITTER_Y, EMITTER_SIZE = 4.0, 16.0  # rays leaving the bubble bend by up to 53 deg
ENCLOSURE_SIZE = 30.0  # the glass (or opaque) object around camera, bubble and emitter

MEDIA_REASON = "camera inside media of ior"
EDGE_BAND_PX = 1.0  # pixels this close to the critical-angle circle or the rim are left out
DARK_LEVEL = 0.01  # a totally reflecting pixel is below 1 % of the emitter (measured 0)
LIT_LEVEL = 0.5  # inside the critical angle (1 - F_in)(1 - F_out) >= 0.82 (measured >= 0.90)
EMITTER_TOLERANCE = 1e-6  # a pixel seeing the emitter through no interface equals 1
MIN_RING_PIXELS = 150  # the clear ring holds 176 pixels at 48 x 48


@pytest.fixture(scope="module")
def addon():
    """The repository registered as the add-on ``whitted`` (as tests/blender/conftest.py does)."""
    return bs.load_addon()


def emission_material(name: str, strength: float) -> bpy.types.Material:
    """A node material whose surface is a white Emission shader."""
    material = bpy.data.materials.new(name)
    nodes = material.node_tree.nodes
    nodes.remove(nodes["Principled BSDF"])
    emission = nodes.new("ShaderNodeEmission")
    emission.inputs["Strength"].default_value = strength
    material.node_tree.links.new(emission.outputs[0], nodes["Material Output"].inputs["Surface"])
    return material


def open_box(scene: bpy.types.Scene, material: bpy.types.Material, size: float) -> None:
    """A cube of side ``size`` around the origin without its bottom (-Z) face: every probe
    from inside rises through it once (odd parity), but its bottom edges are unshared."""
    h = size / 2
    corners = [(x, y, z) for z in (-h, h) for y in (-h, h) for x in (-h, h)]
    faces = [(4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    mesh = bpy.data.meshes.new("open box")
    mesh.from_pydata(corners, [], faces)
    mesh.materials.append(material)
    scene.collection.objects.link(bpy.data.objects.new("open box", mesh))


def bubble_scene(enclosure: str) -> bpy.types.Scene:
    """Camera, air bubble and emitter at 48 x 48 (box filter, one ray per pixel centre), with
    ``enclosure`` around or beside them."""
    scene = bs.new_scene(size=(SIZE, SIZE))
    scene.whitted.samples = 1
    bs.use_box_filter(scene)
    camera = bs.add_camera(scene, location=(0.0, -EYE_DISTANCE, 0.0))
    camera.data.angle = FIELD_OF_VIEW
    bs.look_at(camera, (0.0, 0.0, 0.0))
    clear = {"Base_Color": (1.0, 1.0, 1.0, 1.0), "Transmission_Weight": 1.0, "Roughness": 0.0}
    glass = bs.principled("glass", IOR=GLASS, **clear)  # white: the glass does not tint
    air = bs.principled("air", IOR=AIR, **clear)
    bubble = bs.add_mesh(scene, "uv_sphere", air, radius=BUBBLE_R, segments=64, ring_count=32)
    bubble.data.shade_smooth()
    emitter = bs.add_mesh(
        scene,
        "plane",
        emission_material("emitter", 1.0),
        size=EMITTER_SIZE,
        location=(0.0, EMITTER_Y, 0.0),
        rotation=(math.pi / 2, 0.0, 0.0),
    )
    emitter.visible_glossy = False
    half = ENCLOSURE_SIZE / 2
    if enclosure in ("glass_uv_sphere", "glass_analytic_sphere"):
        ball = bs.add_mesh(scene, "uv_sphere", glass, radius=half, segments=32, ring_count=16)
        ball.whitted.analytic_sphere = enclosure == "glass_analytic_sphere"
    elif enclosure == "glass_cube":
        bs.add_mesh(scene, "cube", glass, size=ENCLOSURE_SIZE)
    elif enclosure == "opaque_cube":
        grey = bs.principled("grey", Base_Color=(0.5, 0.5, 0.5, 1.0), Roughness=1.0)
        bs.add_mesh(scene, "cube", grey, size=ENCLOSURE_SIZE)
    elif enclosure == "open_glass_box":
        open_box(scene, glass, ENCLOSURE_SIZE)
    elif enclosure == "glass_plane_above":  # a single glass Plane 9 m above the camera
        bs.add_mesh(scene, "plane", glass, size=40.0, location=(0.0, -EYE_DISTANCE, 9.0))
    elif enclosure == "glass_ball_beside":  # closed glass 2 m below the camera, out of view
        bs.add_mesh(scene, "uv_sphere", glass, radius=1.0, location=(0.0, -EYE_DISTANCE, -2.0))
    return scene


def radius_px(impact: float) -> float:
    """Image distance (px from the centre) of the camera ray passing the bubble's centre at
    ``impact`` metres: its angle to the axis is asin(impact / EYE_DISTANCE)."""
    angle = math.asin(impact / EYE_DISTANCE)
    return math.tan(angle) / math.tan(FIELD_OF_VIEW / 2) * SIZE / 2


def pixel_radii() -> np.ndarray:
    """Distance of each pixel centre from the image centre, px."""
    centres = np.arange(SIZE) + 0.5 - SIZE / 2
    return np.hypot(*np.meshgrid(centres, centres))


def render_with_plan(addon, scene: bpy.types.Scene, path: Path) -> tuple[np.ndarray, str]:
    """The rendered red channel (the light is white) and the plan of that render."""
    stats = addon.engine.render_engine.LAST_STATS
    stats.clear()
    rgba = bs.render(scene, path)["rgba"]
    assert_finite(rgba)
    assert "plan" in stats, "the render did not finish"
    assert (rgba[..., 1:3] == rgba[..., :1]).all(), "white light did not stay white"
    return rgba[..., 0].astype(np.float64), stats["plan"]


@pytest.mark.parametrize("enclosure", ["glass_uv_sphere", "glass_analytic_sphere", "glass_cube"])
def test_camera_inside_glass_starts_in_glass_and_sees_the_bubbles_total_reflection_ring(
    addon, tmp_path, enclosure
):
    """The plan reports the camera in ior 1.5; every pixel of the ring between the critical
    angle and the rim (1 px clear of both) is below 1 % of the emitter, every pixel inside
    the critical angle (1 px clear) is above 0.5, and every pixel beside the bubble equals
    the emitter within 1e-6."""
    red, plan = render_with_plan(addon, bubble_scene(enclosure), tmp_path / "inside.exr")
    assert f"{MEDIA_REASON} 1.5 (outermost first)" in plan, plan
    r = pixel_radii()
    critical, rim = radius_px(BUBBLE_R * AIR / GLASS), radius_px(BUBBLE_R)
    beside = r > rim + EDGE_BAND_PX
    emitter_error = float(np.abs(red[beside] - 1.0).max())
    assert emitter_error <= EMITTER_TOLERANCE, f"emitter beside the bubble off by {emitter_error}"
    ring = (r > critical + EDGE_BAND_PX) & (r < rim - EDGE_BAND_PX)
    dark = ring & (red < DARK_LEVEL)
    assert ring.sum() >= MIN_RING_PIXELS
    assert dark.sum() == ring.sum(), (
        f"{dark.sum()} of {ring.sum()} ring pixels dark, brightest {red[ring].max():.3g}"
    )
    within = r < critical - EDGE_BAND_PX
    assert red[within].min() > LIT_LEVEL, (
        f"dark inside the critical angle: {red[within].min():.3g} at "
        f"{r[within][np.argmin(red[within])]:.2f} px (critical angle at {critical:.2f} px)"
    )


@pytest.mark.parametrize(
    "enclosure",
    ["none", "opaque_cube", "open_glass_box", "glass_plane_above", "glass_ball_beside"],
)
def test_camera_in_air_starts_in_air_and_the_index_matched_bubble_is_invisible(
    addon, tmp_path, enclosure
):
    """No camera media in the plan; every pixel equals the emitter within 1e-6, so no pixel of
    the would-be ring is dark."""
    red, plan = render_with_plan(addon, bubble_scene(enclosure), tmp_path / "outside.exr")
    assert MEDIA_REASON not in plan, plan
    r = pixel_radii()
    ring = (r > radius_px(BUBBLE_R * AIR / GLASS)) & (r < radius_px(BUBBLE_R))
    dark = int((ring & (red < DARK_LEVEL)).sum())
    assert dark == 0, f"{dark} of {ring.sum()} ring pixels dark"
    error = float(np.abs(red - 1.0).max())
    assert error <= EMITTER_TOLERANCE, f"a pixel differs from the emitter by {error}"
