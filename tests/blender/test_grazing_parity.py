"""Principled surfaces seen toward grazing angles reflect more, as in Cycles: Fresnel's rise
of the mirror, of the highlight and of the world's light, and the diffuse below losing
what the layer gains (engine.tracer.grazing)."""

from __future__ import annotations

import math

import blender_support as bs
import numpy as np
import pytest


def _plane_at(
    engine: str, angle_deg: float, inputs: dict, tmp_path, light=None, make_material=None
) -> float:
    """Mean of a 16x12 orthographic view of a large Principled plane (or ``make_material()``) seen
    ``angle_deg`` off its normal, under a white world of radiance 1 (``light``: a point
    light of that power at the mirror position of the camera, "sun": a sun of 3 W/m^2
    along the normal, or "dark": no light, each with a black world instead)."""
    scene = bs.new_scene(engine, (16, 12))
    bs.use_box_filter(scene)
    if engine == "CYCLES":
        bs.use_cycles(scene, 64)
    a = math.radians(angle_deg)
    cam = bs.add_camera(
        scene, location=(-6 * math.sin(a), 0, 6 * math.cos(a)), type="ORTHO", ortho_scale=1.0
    )
    bs.look_at(cam)
    material = make_material() if make_material else bs.principled("m", **inputs)
    bs.add_mesh(scene, "plane", material, size=60.0)
    if light == "sun":
        bs.add_light(scene, "SUN", (0, 0, 5), energy=3.0, angle=0.0)
    elif light == "dark":  # no light, a black world
        pass
    elif light is None:
        background = scene.world.node_tree.nodes["Background"]
        background.inputs["Color"].default_value = (1.0, 1.0, 1.0, 1.0)
        background.inputs["Strength"].default_value = 1.0
    else:
        location = (6 * math.sin(a), 0, 6 * math.cos(a))
        bs.add_light(scene, "POINT", location, energy=light, shadow_soft_size=0.0)
    rgba = bs.render(scene, tmp_path / f"{engine}.exr")["rgba"]
    return float(rgba[..., :3].astype(np.float64).mean())


@pytest.mark.parametrize("angle_deg", [0.0, 70.0, 85.0])
@pytest.mark.parametrize("base", [0.0, 0.8])
def test_a_smooth_plastic_plane_under_a_white_world_matches_cycles_at_every_angle(
    addon, tmp_path, angle_deg, base
):
    """Black: exact Fresnel of ior 1.5 (0.04 head on, 0.61 at 85 degrees); grey: the
    diffuse below keeps 1 - F of the view, so the sum rises only from 0.81 to 0.92."""
    inputs = {"Base_Color": (base, base, base, 1.0), "Roughness": 0.0}
    whitted = _plane_at("WHITTED", angle_deg, inputs, tmp_path)
    cycles = _plane_at("CYCLES", angle_deg, inputs, tmp_path)
    assert whitted == pytest.approx(cycles, rel=0.02)


@pytest.mark.parametrize("angle_deg", [0.0, 80.0])
def test_a_smooth_metal_rises_toward_white_as_in_cycles(addon, tmp_path, angle_deg):
    inputs = {"Base_Color": (0.5, 0.5, 0.5, 1.0), "Roughness": 0.0, "Metallic": 1.0}
    whitted = _plane_at("WHITTED", angle_deg, inputs, tmp_path)
    cycles = _plane_at("CYCLES", angle_deg, inputs, tmp_path)
    assert whitted == pytest.approx(cycles, rel=0.02)


@pytest.mark.parametrize("angle_deg", [0.0, 45.0, 70.0])
def test_a_rough_plastic_highlight_keeps_cycles_brightness_toward_grazing(
    addon, tmp_path, angle_deg
):
    """The whole highlight of a point light at the mirror position, roughness 0.3: within
    25 % of Cycles from head on to 70 degrees (measured 1.21x at 70 degrees; without the
    rise it fell to 0.36x there)."""
    inputs = {"Base_Color": (0.0, 0.0, 0.0, 1.0), "Roughness": 0.3}
    whitted = _plane_at("WHITTED", angle_deg, inputs, tmp_path, light=1000.0)
    cycles = _plane_at("CYCLES", angle_deg, inputs, tmp_path, light=1000.0)
    assert cycles > 0.0
    assert whitted == pytest.approx(cycles, rel=0.25)


def test_a_rough_plastic_reflects_more_of_the_world_toward_grazing(addon, tmp_path):
    """Roughness 0.45 under a white world: 0.038 head on and 0.21 at 85 degrees in Cycles;
    Whitted's is 0.29 there (1.4x: its lobe keeps more of the rise than Cycles' shadowed
    GGX), against 0.036 at every angle without the rise."""
    inputs = {"Base_Color": (0.0, 0.0, 0.0, 1.0), "Roughness": 0.45}
    head_on = _plane_at("WHITTED", 0.0, inputs, tmp_path)
    grazing = _plane_at("WHITTED", 85.0, inputs, tmp_path)
    cycles_head_on = _plane_at("CYCLES", 0.0, inputs, tmp_path)
    cycles_grazing = _plane_at("CYCLES", 85.0, inputs, tmp_path)
    assert head_on == pytest.approx(cycles_head_on, rel=0.1)
    assert grazing == pytest.approx(cycles_grazing, rel=0.5)
    assert grazing > 4.0 * head_on


@pytest.mark.parametrize("angle_deg", [75.0, 85.0])
def test_a_smooth_coat_over_a_diffuse_base_takes_its_light_from_the_base_toward_grazing(
    addon, tmp_path, angle_deg
):
    """Coat 1 over Base 0.8, Roughness 1: what the coat reflects more toward grazing views
    the base loses, as in Cycles (a white world: 0.86 and 0.93; a sun along the normal:
    0.56 and 0.29, where before the rise Whitted gave 0.73 at both)."""
    inputs = {"Base_Color": (0.8, 0.8, 0.8, 1.0), "Roughness": 1.0, "Coat_Weight": 1.0}
    world = [_plane_at(e, angle_deg, inputs, tmp_path) for e in ("WHITTED", "CYCLES")]
    sun = [_plane_at(e, angle_deg, inputs, tmp_path, light="sun") for e in ("WHITTED", "CYCLES")]
    assert world[0] == pytest.approx(world[1], rel=0.02)
    assert sun[0] == pytest.approx(sun[1], rel=0.1)


def test_a_mix_of_a_smooth_and_a_rough_plastic_rises_as_in_cycles(addon, tmp_path):
    """Each half keeps its own rise: the mirror's undamped, the rough lobe's damped."""
    import bpy

    def make_mix():
        material = bpy.data.materials.new("mix")
        nodes, links = material.node_tree.nodes, material.node_tree.links
        smooth = nodes["Principled BSDF"]
        smooth.inputs["Base Color"].default_value = (0.0, 0.0, 0.0, 1.0)
        smooth.inputs["Roughness"].default_value = 0.0
        rough = nodes.new("ShaderNodeBsdfPrincipled")
        rough.inputs["Base Color"].default_value = (0.0, 0.0, 0.0, 1.0)
        rough.inputs["Roughness"].default_value = 0.8
        mix = nodes.new("ShaderNodeMixShader")
        links.new(smooth.outputs[0], mix.inputs[1])
        links.new(rough.outputs[0], mix.inputs[2])
        links.new(mix.outputs[0], nodes["Material Output"].inputs["Surface"])
        return material

    for angle_deg in (0.0, 85.0):
        whitted = _plane_at("WHITTED", angle_deg, {}, tmp_path, make_material=make_mix)
        cycles = _plane_at("CYCLES", angle_deg, {}, tmp_path, make_material=make_mix)
        assert whitted == pytest.approx(cycles, rel=0.05), angle_deg


@pytest.mark.parametrize("angle_deg", [0.0, 75.0, 85.0])
def test_what_glows_under_a_coat_dims_toward_grazing_as_in_cycles(addon, tmp_path, angle_deg):
    """An emitting black base under Coat 1 seen in the dark: 0.96, 0.75 and 0.39 of its
    glow pass the coat (Cycles 5.3: 0.960 / 0.747 / 0.388; Whitted before: 0.96 at all)."""
    inputs = {
        "Base_Color": (0.0, 0.0, 0.0, 1.0),
        "Roughness": 0.5,
        "Coat_Weight": 1.0,
        "Emission_Color": (1.0, 1.0, 1.0, 1.0),
        "Emission_Strength": 1.0,
        "Specular_IOR_Level": 0.0,
    }
    whitted = _plane_at("WHITTED", angle_deg, inputs, tmp_path, light="dark")
    cycles = _plane_at("CYCLES", angle_deg, inputs, tmp_path, light="dark")
    assert whitted == pytest.approx(cycles, rel=0.02)
