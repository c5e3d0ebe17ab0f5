"""Light passes through Blender against Cycles 5.3, and their recombination into Combined."""

from __future__ import annotations

import math

import blender_support as bs
import numpy as np
import pytest

LIGHT_TOGGLES = (
    *(
        f"{lobe}_{part}"
        for lobe in ("diffuse", "glossy", "transmission")
        for part in ("direct", "indirect", "color")
    ),
    "emit",
    "environment",
)


def ask_for_light_passes(scene) -> None:
    for toggle in LIGHT_TOGGLES:
        setattr(scene.view_layers[0], f"use_pass_{toggle}", True)


def channel(passes: dict, name: str) -> np.ndarray:
    """(H, W, 3) of the pass ``name`` (Blender's name) from a multilayer EXR's channels."""
    return np.stack([passes[f"ViewLayer.{name}.{c}"] for c in "RGB"], axis=-1)


def sunlit_plane(engine: str):
    """A pure diffuse Principled plane (Specular IOR Level 0) under a sun 50 degrees from the
    zenith, and a glowing square on it, the world's blue seen around them."""
    scene = bs.new_scene(engine, (32, 32))
    if engine == "CYCLES":
        bs.use_cycles(scene, 32)
    bs.add_camera(scene, location=(0, 0, 10), type="ORTHO", ortho_scale=12.0)
    plane = bs.principled("plane", Base_Color=(0.2, 0.5, 0.8, 1.0), Specular_IOR_Level=0.0)
    bs.add_mesh(scene, "plane", plane, size=8.0)
    glow = bs.principled(
        "glow", Base_Color=(0, 0, 0, 1), Emission_Color=(1.0, 0.5, 0.2, 1), Emission_Strength=2.0
    )
    glow.node_tree.nodes["Principled BSDF"].inputs["Specular IOR Level"].default_value = 0.0
    bs.add_mesh(scene, "plane", glow, size=3.0, location=(0.0, 0.0, 0.01))
    bs.add_light(scene, "SUN", (0, 0, 5), rotation=(math.radians(50.0), 0.0, 0.0), energy=3.0)
    background = scene.world.node_tree.nodes["Background"]
    background.inputs["Color"].default_value = (0.1, 0.2, 0.4, 1.0)
    background.inputs["Strength"].default_value = 1.0
    scene.world.cycles_visibility.diffuse = False  # no world light on the plane in Cycles
    scene.whitted.ambient_factor = 0.0
    ask_for_light_passes(scene)
    return scene


@pytest.fixture(scope="module")
def plane_passes(addon, tmp_path_factory):
    folder = tmp_path_factory.mktemp("light")
    return {
        engine: bs.render_passes(sunlit_plane(engine), folder / f"{engine}.exr")
        for engine in ("CYCLES", "WHITTED")
    }


@pytest.mark.parametrize("name", ["Diffuse Direct", "Diffuse Color", "Emission", "Environment"])
def test_direct_light_colour_emission_and_environment_match_cycles(plane_passes, name):
    """Away from outlines (Cycles' partly covered pixels divide by a sliver of colour):
    per pixel within Cycles' noise at 32 samples, and on average within 1.5 %."""
    cycles = plane_passes["CYCLES"]
    ours, theirs = channel(plane_passes["WHITTED"], name), channel(cycles, name)
    outlines = bs.edge_pixels(channel(cycles, "Emission").max(axis=-1) > 1.0)
    outlines |= bs.edge_pixels(channel(cycles, "Diffuse Color").max(axis=-1) > 0.1)
    inside = ~(outlines | bs.edge_pixels(outlines))  # 2 px from outlines: the filters differ
    assert np.abs(ours[inside]).max() > 0.05
    np.testing.assert_allclose(ours[inside], theirs[inside], rtol=0.08, atol=2e-3)
    np.testing.assert_allclose(ours[inside].mean(axis=0), theirs[inside].mean(axis=0), rtol=0.015)


def test_the_passes_recombine_into_combined_as_cycles_passes_do(plane_passes):
    for engine, passes in plane_passes.items():
        lobes = sum(
            (channel(passes, f"{k} Direct") + channel(passes, f"{k} Indirect"))
            * channel(passes, f"{k} Color")
            for k in ("Diffuse", "Glossy", "Transmission")
        )
        total = lobes + channel(passes, "Emission") + channel(passes, "Environment")
        np.testing.assert_allclose(
            total, channel(passes, "Combined"), rtol=1e-3, atol=1e-4, err_msg=engine
        )


def mirror_scene(engine: str):
    """A smooth metal floor tilted 45 degrees under an orthographic camera: it shows a
    glowing wall along +X that the camera does not see directly."""
    scene = bs.new_scene(engine, (16, 16))
    if engine == "CYCLES":
        bs.use_cycles(scene, 16)
        scene.cycles.max_bounces, scene.cycles.glossy_bounces = 1, 1  # the mirror's bounce
    bs.add_camera(scene, location=(0, 0, 10), type="ORTHO", ortho_scale=1.0)
    metal = bs.principled("metal", Base_Color=(0.9, 0.6, 0.3, 1), Metallic=1.0, Roughness=0.0)
    floor = bs.add_mesh(scene, "plane", metal, size=2.0)
    floor.rotation_euler = (0.0, math.radians(45.0), 0.0)
    glow = bs.principled(
        "glow", Base_Color=(0, 0, 0, 1), Emission_Color=(1.0, 1.0, 1.0, 1), Emission_Strength=2.0
    )
    wall = bs.add_mesh(scene, "plane", glow, size=40.0, location=(4.0, 0.0, 0.0))
    wall.rotation_euler = (0.0, math.radians(90.0), 0.0)
    ask_for_light_passes(scene)
    return scene


def test_a_glow_in_a_mirror_is_glossy_direct_light_as_in_cycles(addon, tmp_path):
    ours = bs.render_passes(mirror_scene("WHITTED"), tmp_path / "whitted.exr")
    theirs = bs.render_passes(mirror_scene("CYCLES"), tmp_path / "cycles.exr")
    seen = {
        engine: channel(p, "Glossy Direct") * channel(p, "Glossy Color")
        for engine, p in (("WHITTED", ours), ("CYCLES", theirs))
    }
    assert seen["CYCLES"].mean() > 0.5  # the wall, through the mirror
    np.testing.assert_allclose(seen["WHITTED"], seen["CYCLES"], rtol=0.03)
    np.testing.assert_allclose(seen["WHITTED"], channel(ours, "Combined"), rtol=1e-4)
    assert channel(ours, "Emission").max() == 0.0 and channel(theirs, "Emission").max() == 0.0
