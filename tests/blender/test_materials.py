"""Materials read as Cycles would shade them, mapped to Whitted's coefficients."""

from __future__ import annotations

import math
import time

import blender_support as bs
import bpy
import numpy as np
import pytest


@pytest.fixture
def row(addon):
    from whitted.engine.sync.materials import material_row

    def run(material, notes=None):
        return material_row(material, [] if notes is None else notes)

    return run


def _nodes(name: str):
    material = bpy.data.materials.new(name)
    tree = material.node_tree
    tree.nodes.remove(tree.nodes["Principled BSDF"])
    return material, tree, tree.nodes["Material Output"]


def _layer(f0: float, roughness: float) -> tuple[float, float]:
    """(albedo E of the Principled reflection layer, the Blinn-Phong Ks giving that albedo)."""
    from whitted.engine.sync.closures import (
        blinn_phong_albedo,
        layer_albedo,
        shininess_from_roughness,
    )

    e = float(layer_albedo(f0, roughness))
    return e, e / blinn_phong_albedo(shininess_from_roughness(roughness))


def test_principled_diffuse_is_base_color_without_metal_or_transmission(addon, row):
    r = row(bs.principled(Base_Color=(0.5, 0.25, 1.0, 1), Roughness=1.0, Specular_IOR_Level=0.0))
    assert r["kd"] == pytest.approx((0.5, 0.25, 1.0)) and r["ka"] == pytest.approx(r["kd"])
    assert r["ks"] == pytest.approx((0, 0, 0)) and r["alpha"] == 1.0
    assert r["mirror"] == (0.0, 0.0, 0.0)


def test_principled_dielectric_highlight_follows_ior_and_roughness(addon, row):
    r = row(bs.principled(Base_Color=(0.8, 0.8, 0.8, 1), Roughness=0.5, IOR=1.5))
    f0 = ((1.5 - 1) / (1.5 + 1)) ** 2  # Specular IOR Level 0.5 leaves F0 unscaled
    e, ks = _layer(f0, 0.5)
    assert 0.034 < e < 0.04  # Cycles 5.3 facing the camera: 0.038 (r 0.45), 0.034 (r 0.6)
    assert r["ks"] == pytest.approx((ks,) * 3)
    # The layer takes its albedo from the diffuse below; a uniform world sees both.
    assert r["kd"] == pytest.approx((0.8 * (1 - e),) * 3)
    assert r["ka"] == pytest.approx((0.8 * (1 - e) + e,) * 3)
    alpha = 0.5**2
    assert r["shininess"] == pytest.approx(2 / alpha**2 - 2)


def test_principled_dielectric_rises_toward_grazing_views_by_its_ior(addon, row):
    """The layer gains (1 - F0) E/F0 toward grazing views, shaped by exact Fresnel of ior
    1.5; the diffuse loses as much per unit of Base Color, and the world's light on both
    follows; a rough lobe traces no mirror ray, so its mirror has no rise."""
    from whitted.engine.sync.closures import blinn_phong_albedo, shininess_from_roughness

    r = row(bs.principled(Base_Color=(0.8, 0.8, 0.8, 1), Roughness=0.5, IOR=1.5))
    f0 = 0.04
    e, _ = _layer(f0, 0.5)
    rise = (1 - f0) * e / f0
    rho = blinn_phong_albedo(shininess_from_roughness(0.5))
    assert r["ks_rise"] == pytest.approx((rise / rho,) * 3)
    assert r["kd_rise"] == pytest.approx((-0.8 * rise,) * 3)
    assert r["ka_rise"] == pytest.approx((-0.8 * rise + rise,) * 3)
    assert r["mirror_rise"] == (0.0, 0.0, 0.0)
    assert r["grazing_eta"] == pytest.approx(1.5) and r["grazing_dielectric"] == 1.0


def test_smooth_plastic_mirror_rises_to_white_and_sees_the_world_itself(addon, row):
    r = row(bs.principled(Base_Color=(0.5, 0.5, 0.5, 1), Roughness=0.0, IOR=1.33))
    f0 = (0.33 / 2.33) ** 2
    assert r["mirror"] == pytest.approx((f0,) * 3)
    assert r["mirror_rise"] == pytest.approx((1 - f0,) * 3)
    assert r["ka_rise"] == pytest.approx(r["kd_rise"])  # the mirror ray sees the world
    assert r["grazing_eta"] == pytest.approx(1.33)


def test_specular_ior_level_zero_has_no_fresnel_rise(addon, row):
    r = row(bs.principled(Base_Color=(0.5, 0.5, 0.5, 1), Roughness=0.0, Specular_IOR_Level=0.0))
    assert r["grazing_eta"] == pytest.approx(1.0)
    assert r["kd_rise"] == pytest.approx((0, 0, 0))


def test_smooth_metal_rises_by_schlick_toward_white(addon, row):
    r = row(bs.principled(Base_Color=(0.9, 0.6, 0.3, 1), Metallic=1.0, Roughness=0.0))
    assert r["mirror_rise"] == pytest.approx((0.1, 0.4, 0.7))
    assert r["grazing_dielectric"] == 0.0


def test_a_smooth_coat_rises_and_the_base_under_it_loses_what_it_gains(addon, row):
    plain = row(bs.principled(Base_Color=(0.8, 0.8, 0.8, 1), Roughness=0.5))
    coated = row(
        bs.principled(
            Base_Color=(0.8, 0.8, 0.8, 1), Roughness=0.5, Coat_Weight=1.0, Coat_Roughness=0.0
        )
    )
    f0 = 0.04  # the coat's ior 1.5
    assert coated["mirror_rise"] == pytest.approx((1 - f0,) * 3, rel=1e-6)
    assert coated["kd_rise"][0] < plain["kd_rise"][0] * (1 - f0)  # the base dims more


def test_smooth_metal_is_a_tinted_mirror_without_diffuse(addon, row):
    r = row(bs.principled(Base_Color=(0.9, 0.6, 0.3, 1), Metallic=1.0, Roughness=0.0))
    assert r["kd"] == pytest.approx((0, 0, 0))
    assert r["mirror"] == pytest.approx((0.9, 0.6, 0.3))
    assert r["shininess"] == 10000.0


def test_rough_metal_has_no_mirror_ray(addon, row):
    r = row(bs.principled(Metallic=1.0, Roughness=0.6))
    e, ks = _layer(0.8, 0.6)
    assert 0.7 < e < 0.8  # multiple scattering does not make up all of GGX's shadowing loss
    assert r["mirror"] == (0.0, 0.0, 0.0) and r["ks"] == pytest.approx((ks,) * 3)
    assert r["kd"] == pytest.approx((0, 0, 0)) and r["ka"] == pytest.approx((e,) * 3)


def test_principled_transmission_refracts_with_exact_fresnel(addon, row):
    from whitted.engine.tracer.scene import FresnelMode

    r = row(bs.principled(Transmission_Weight=1.0, IOR=1.45))
    assert r["alpha"] == 0.0 and r["ior"] == pytest.approx(1.45)
    assert r["fresnel"] == FresnelMode.EXACT
    half = row(
        bs.principled(
            Base_Color=(0.4, 0.4, 0.4, 1), Transmission_Weight=0.5, Roughness=0.5, IOR=1.5
        )
    )
    assert half["alpha"] == pytest.approx(0.5)
    e, _ = _layer(0.04, 0.5)  # 0.4 (1 - E) * 0.5 effective, divided by alpha
    assert half["kd"] == pytest.approx((0.4 * (1 - e),) * 3)


def test_principled_alpha_is_a_straight_through_cutout(addon, row):
    from whitted.engine.tracer.scene import FresnelMode

    r = row(bs.principled(Alpha=0.25))
    assert r["alpha"] == pytest.approx(0.25) and r["ior"] == 1.0
    assert r["fresnel"] == FresnelMode.CONSTANT


def test_emission_is_color_times_strength(addon, row):
    r = row(bs.principled(Emission_Color=(1.0, 0.5, 0.0, 1), Emission_Strength=4.0))
    assert r["emission"] == pytest.approx((4.0, 2.0, 0.0))
    material, tree, output = _nodes("emission")
    node = tree.nodes.new("ShaderNodeEmission")
    node.inputs["Color"].default_value = (0.0, 1.0, 0.0, 1.0)
    node.inputs["Strength"].default_value = 3.0
    tree.links.new(node.outputs[0], output.inputs["Surface"])
    assert row(material)["emission"] == pytest.approx((0.0, 3.0, 0.0))


def test_mix_shader_blends_diffuse_and_glossy_by_its_factor(addon, row):
    material, tree, output = _nodes("mix")
    diffuse = tree.nodes.new("ShaderNodeBsdfDiffuse")
    diffuse.inputs["Color"].default_value = (1.0, 0.0, 0.0, 1.0)
    glossy = tree.nodes.new("ShaderNodeBsdfGlossy")
    glossy.inputs["Color"].default_value = (1.0, 1.0, 1.0, 1.0)
    glossy.inputs["Roughness"].default_value = 0.0
    mix = tree.nodes.new("ShaderNodeMixShader")
    mix.inputs["Fac"].default_value = 0.25
    tree.links.new(diffuse.outputs[0], mix.inputs[1])
    tree.links.new(glossy.outputs[0], mix.inputs[2])
    tree.links.new(mix.outputs[0], output.inputs["Surface"])
    r = row(material)
    assert r["kd"] == pytest.approx((0.75, 0.0, 0.0))
    assert r["mirror"] == pytest.approx((0.25, 0.25, 0.25))


def _two_glossy_lobes(name: str, roughness_a: float, roughness_b: float):
    """A material mixing two Glossy BSDFs of the given roughnesses half and half."""
    material, tree, output = _nodes(name)
    mix = tree.nodes.new("ShaderNodeMixShader")
    for slot, roughness in ((1, roughness_a), (2, roughness_b)):
        glossy = tree.nodes.new("ShaderNodeBsdfGlossy")
        glossy.inputs["Roughness"].default_value = roughness
        tree.links.new(glossy.outputs[0], mix.inputs[slot])
    tree.links.new(mix.outputs[0], output.inputs["Surface"])
    return material


@pytest.mark.parametrize(
    ("roughness_a", "roughness_b", "share"),
    [(0.02, 0.02, 1.0), (0.5, 0.5, 0.0), (0.02, 0.5, None)],
    ids=["smooth", "rough", "smooth_and_rough"],
)
def test_the_mirrored_share_of_a_highlight_is_its_smooth_lobes_albedo(
    addon, row, roughness_a, roughness_b, share
):
    """Emissive surfaces skip the highlight's mirrored share (engine.tracer.shading): all
    of a smooth lobe, none of a rough one, the smooth lobe's part of an even mix."""
    material = _two_glossy_lobes("lobes", roughness_a, roughness_b)
    mirrored = row(material)["mirrored_highlight"]
    if share is None:
        assert 0.2 < mirrored < 0.8
    else:
        assert mirrored == pytest.approx(share)


@pytest.mark.parametrize(
    ("roughness_a", "roughness_b", "width"),
    [(0.0, 0.0, 0.0), (0.05, 0.05, 0.0025), (0.05, 0.5, 0.0025), (0.0, 0.08, 0.0032)],
    ids=["perfect", "smooth", "smooth_and_rough", "two_smooth"],
)
def test_the_mirrored_lobes_width_is_their_ggx_alpha(addon, row, roughness_a, roughness_b, width):
    """Lamps with a size are split between the mirror ray and the glint by the width of the
    lobes the mirror traces (engine.tracer.lamps.glint_weight): roughness^2, 0 for a perfect
    mirror, the mirrored lobes' mean by albedo in an even mix (a rough lobe has none)."""
    material = _two_glossy_lobes("widths", roughness_a, roughness_b)
    assert row(material)["mirrored_width"] == pytest.approx(width, abs=1e-9)


def test_glass_refraction_and_transparent_bsdfs(addon, row):
    from whitted.engine.tracer.scene import FresnelMode

    expected = {
        "ShaderNodeBsdfGlass": (1.33, FresnelMode.EXACT),
        "ShaderNodeBsdfRefraction": (1.33, FresnelMode.CONSTANT),
        "ShaderNodeBsdfTransparent": (1.0, FresnelMode.CONSTANT),
    }
    for kind, (ior, fresnel) in expected.items():
        material, tree, output = _nodes(kind)
        node = tree.nodes.new(kind)
        if "IOR" in node.inputs:
            node.inputs["IOR"].default_value = 1.33
        tree.links.new(node.outputs[0], output.inputs["Surface"])
        r = row(material)
        assert (r["alpha"], r["ior"], r["fresnel"]) == (0.0, pytest.approx(ior), fresnel), kind


@pytest.mark.parametrize(
    "kind, reflection_tinted",
    [
        ("ShaderNodeBsdfGlass", True),
        ("ShaderNodeBsdfRefraction", True),
        ("ShaderNodeBsdfTransparent", False),
    ],
)
def test_glass_refraction_and_transparent_colours_tint_what_passes(
    addon, row, kind, reflection_tinted
):
    """Cycles applies the colour at every crossing; the Glass BSDF's Fresnel reflection
    takes it too (a Transparent BSDF reflects nothing, its reflection tint stays white)."""
    material, tree, output = _nodes(kind)
    node = tree.nodes.new(kind)
    node.inputs["Color"].default_value = (0.8, 0.4, 0.2, 1.0)
    tree.links.new(node.outputs[0], output.inputs["Surface"])
    notes: list[str] = []
    r = row(material, notes)
    assert r["transmission"] == pytest.approx((0.8, 0.4, 0.2))
    assert r["reflection_tint"] == pytest.approx(
        (0.8, 0.4, 0.2) if reflection_tinted else (1, 1, 1)
    )
    assert notes == []


def test_principled_glass_tints_each_crossing_by_the_root_of_its_base_colour(addon, row):
    """A ray through a Principled glass solid leaves with the Base Color (two crossings of
    sqrt(c)); its reflection takes the Specular Tint; the alpha cutout passes untinted."""
    r = row(
        bs.principled(
            Base_Color=(0.64, 0.25, 0.04, 1),
            Transmission_Weight=1.0,
            Roughness=0.0,
            Specular_Tint=(1.0, 0.5, 1.0, 1.0),
        )
    )
    assert r["transmission"] == pytest.approx((0.8, 0.5, 0.2))
    assert r["reflection_tint"] == pytest.approx((1.0, 0.5, 1.0))
    half = row(bs.principled(Base_Color=(0.64, 0.25, 0.04, 1), Transmission_Weight=1.0, Alpha=0.5))
    assert half["transmission"] == pytest.approx(((0.8 + 1) / 2, (0.5 + 1) / 2, (0.2 + 1) / 2))
    partly = row(bs.principled(Base_Color=(0.64, 0.25, 0.04, 1), Transmission_Weight=0.5))
    assert partly["transmission"] == pytest.approx((0.8, 0.5, 0.2))  # per refracted light
    bright = row(bs.principled(Base_Color=(4.0, 0.25, 0.04, 1), Transmission_Weight=1.0))
    assert bright["transmission"] == pytest.approx((1.0, 0.5, 0.2))  # Cycles clamps c to 1


def test_mixed_transmissive_shaders_tint_by_their_weighted_colours(addon, row):
    material = _mix(
        "mixed glass",
        "ShaderNodeBsdfGlass",
        "ShaderNodeBsdfTransparent",
        0.25,
        Color=(1.0, 0.0, 0.0, 1.0),
    )
    r = row(material)
    assert r["transmission"] == pytest.approx((0.75 + 0.25, 0.25, 0.25))
    assert r["reflection_tint"] == pytest.approx((1.0, 0.0, 0.0))  # only the glass reflects
    assert r["ior"] == pytest.approx(1.5)


def test_opaque_materials_keep_white_transmission(addon, row):
    r = row(bs.principled(Base_Color=(0.2, 0.3, 0.4, 1)))
    assert r["transmission"] == pytest.approx((1, 1, 1)) and r["reflection_tint"] == pytest.approx(
        (1, 1, 1)
    )


def test_unknown_shader_is_the_viewport_colour_with_a_note(addon, row):
    material, tree, output = _nodes("toon")
    material.diffuse_color = (0.1, 0.2, 0.3, 1.0)
    node = tree.nodes.new("ShaderNodeBsdfToon")
    tree.links.new(node.outputs[0], output.inputs["Surface"])
    notes: list[str] = []
    r = row(material, notes)  # a Principled BSDF with the viewport roughness, IOR 1.5
    e, _ = _layer(0.04 * 2 * material.specular_intensity, material.roughness)
    assert r["kd"] == pytest.approx((0.1 * (1 - e), 0.2 * (1 - e), 0.3 * (1 - e)))
    assert any("ShaderNodeBsdfToon" in note for note in notes)


def test_texture_input_is_approximated_by_the_socket_value(addon, row):
    material = bs.principled("textured", Base_Color=(0.3, 0.3, 0.3, 1), Roughness=0.5, IOR=1.5)
    tree = material.node_tree
    texture = tree.nodes.new("ShaderNodeWavelength")
    tree.links.new(texture.outputs["Color"], tree.nodes["Principled BSDF"].inputs["Base Color"])
    notes: list[str] = []
    e, _ = _layer(0.04, 0.5)
    assert row(material, notes)["kd"] == pytest.approx((0.3 * (1 - e),) * 3)
    assert any("ShaderNodeWavelength" in note for note in notes)


def test_material_without_output_uses_the_viewport_colour(addon, row):
    material, tree, output = _nodes("no output")
    tree.nodes.remove(output)
    material.diffuse_color = (0.2, 0.4, 0.6, 1.0)
    material.specular_intensity = 0.0
    material.roughness = 1.0
    assert row(material)["kd"] == pytest.approx((0.2, 0.4, 0.6))


def test_unconnected_surface_is_black_as_in_cycles(addon, row):
    material, _, _ = _nodes("empty")
    r = row(material)
    assert r["kd"] == (0.0, 0.0, 0.0) and r["emission"] == (0.0, 0.0, 0.0)


def test_custom_source_uses_the_panel_coefficients(addon, row):
    from whitted.engine.tracer.scene import FresnelMode

    material = bs.principled("custom", Base_Color=(1, 0, 0, 1))
    settings = material.whitted
    settings.source = "CUSTOM"
    settings.kd, settings.ka, settings.ks = (0.1, 0.2, 0.3), (0.0, 0.0, 0.1), (0.5, 0.5, 0.5)
    settings.shininess, settings.mirror, settings.alpha = 200.0, (0.2, 0.2, 0.2), 0.5
    settings.ior, settings.fresnel = 1.7, "SCHLICK"
    settings.transmission = (0.9, 0.5, 0.1)
    r = row(material)
    assert r["kd"] == pytest.approx((0.1, 0.2, 0.3)) and r["ka"] == pytest.approx((0, 0, 0.1))
    assert (r["shininess"], r["alpha"], r["fresnel"]) == (200.0, 0.5, FresnelMode.SCHLICK)
    assert r["ior"] == pytest.approx(1.7)
    assert r["transmission"] == pytest.approx((0.9, 0.5, 0.1))


def test_non_finite_input_is_a_scene_error_naming_the_material(addon, row):
    from whitted.engine.tracer.errors import SceneError

    material = bs.principled("broken", Base_Color=(math.nan, 0.5, 0.5, 1))
    with pytest.raises(SceneError, match="broken"):
        row(material)


def _mix(name: str, first: str, second: str, factor: float, **first_inputs):
    """A material whose output is Mix(first, second) at ``factor``; returns it and both nodes."""
    material, tree, output = _nodes(name)
    a, b = tree.nodes.new(first), tree.nodes.new(second)
    for key, value in first_inputs.items():
        a.inputs[key].default_value = value
    mix = tree.nodes.new("ShaderNodeMixShader")
    mix.inputs["Fac"].default_value = factor
    tree.links.new(a.outputs[0], mix.inputs[1])
    tree.links.new(b.outputs[0], mix.inputs[2])
    tree.links.new(mix.outputs[0], output.inputs["Surface"])
    return material


def _lobe_albedo(roughness: float) -> float:
    """Albedo of the tracer's Blinn-Phong lobe for a roughness (Ks is the effective albedo
    divided by it, for Glossy and Principled alike)."""
    from whitted.engine.sync.closures import blinn_phong_albedo, shininess_from_roughness

    return blinn_phong_albedo(shininess_from_roughness(roughness))


@pytest.mark.parametrize(("factor", "ks"), [(0.5, 0.4), (0.9, 0.08)])
def test_highlight_of_glossy_mixed_with_glass_is_its_effective_weight(addon, row, factor, ks):
    # The tracer does not scale the highlight by alpha, so Ks is not divided by the opacity.
    r = row(
        _mix(
            f"glossy glass {factor}",
            "ShaderNodeBsdfGlossy",
            "ShaderNodeBsdfGlass",
            factor,
            Color=(0.8, 0.8, 0.8, 1.0),
            Roughness=0.5,
        )
    )
    assert r["alpha"] == pytest.approx(1.0 - factor)
    assert r["ks"] == pytest.approx((ks / _lobe_albedo(0.5),) * 3)
    assert r["mirror"] == (0.0, 0.0, 0.0)


def test_principled_alpha_scales_the_highlight_once(addon, row):
    material = bs.principled("quarter", Alpha=0.25, Roughness=0.5)
    ior = material.node_tree.nodes["Principled BSDF"].inputs["IOR"].default_value
    f0 = ((ior - 1) / (ior + 1)) ** 2 * 2 * 0.5  # Specular IOR Level 0.5, white tint
    r = row(material)
    assert r["alpha"] == pytest.approx(0.25)
    assert r["ks"] == pytest.approx((0.25 * _layer(f0, 0.5)[1],) * 3)


def test_highlight_of_glossy_mixed_with_transparent_is_its_effective_weight(addon, row):
    r = row(
        _mix(
            "glossy transparent",
            "ShaderNodeBsdfGlossy",
            "ShaderNodeBsdfTransparent",
            0.75,
            Color=(0.6, 0.6, 0.6, 1.0),
            Roughness=0.5,
        )
    )
    assert r["alpha"] == pytest.approx(0.25) and r["ior"] == 1.0
    assert r["ks"] == pytest.approx((0.25 * 0.6 / _lobe_albedo(0.5),) * 3)
    assert r["ka"] == pytest.approx((0.6,) * 3)  # alpha * Ka = the effective 0.15 under the world


def test_a_shared_sub_graph_is_reduced_once_not_once_per_path(addon, row):
    # 20 Mix Shaders each fed twice by the one before: 2^20 paths (minutes, walked path by
    # path), 22 nodes (milliseconds, walked node by node).
    material, tree, output = _nodes("shared")
    previous = tree.nodes.new("ShaderNodeBsdfDiffuse")
    previous.inputs["Color"].default_value = (0.2, 0.4, 0.6, 1.0)
    tree.links.new(
        tree.nodes.new("ShaderNodeWavelength").outputs["Color"], previous.inputs["Color"]
    )
    for _ in range(20):
        mix = tree.nodes.new("ShaderNodeMixShader")
        tree.links.new(previous.outputs[0], mix.inputs[1])
        tree.links.new(previous.outputs[0], mix.inputs[2])
        previous = mix
    tree.links.new(previous.outputs[0], output.inputs["Surface"])
    notes: list[str] = []
    started = time.perf_counter()
    r = row(material, notes)
    assert time.perf_counter() - started < 1.0
    assert r["kd"] == pytest.approx((0.2, 0.4, 0.6))
    assert len(notes) == 1 and "ShaderNodeWavelength" in notes[0]


def test_a_smooth_coat_over_a_rough_base_adds_its_mirror_and_keeps_the_base_lobe(addon, row):
    """One highlight per material: the base's own exponent and ambient stay, the coat adds a
    mirror of w F0 (0.04 for IOR 1.5), and the base's light and emission dim to what passes
    the coat, (1 - w) + w tint (1 - F0)."""
    inputs = {"Base_Color": (0.9, 0.5, 0.2, 1), "Metallic": 1.0, "Roughness": 0.5}
    plain = row(bs.principled("rough metal", **inputs))
    coated = row(
        bs.principled(
            "coated metal",
            **inputs,
            Coat_Weight=1.0,
            Coat_Roughness=0.03,
            Coat_Tint=(1.0, 0.5, 0.5, 1.0),
            Emission_Color=(1.0, 1.0, 1.0, 1.0),
            Emission_Strength=1.0,
        )
    )
    under = np.array([1.0, 0.5, 0.5]) * 0.96
    assert coated["shininess"] == pytest.approx(plain["shininess"])
    assert coated["ks"] == pytest.approx(tuple(np.array(plain["ks"]) * under))
    assert coated["ka"] == pytest.approx(tuple(np.array(plain["ka"]) * under))
    assert coated["mirror"] == pytest.approx((0.04, 0.04, 0.04))
    assert coated["emission"] == pytest.approx(tuple(under))


def _closure_grid():
    """Principled closures over bases, metallic, roughness, IOR, Specular IOR Level and
    Tint, coats, and 50/50 mixes of a smooth and a rough one."""
    import itertools

    from whitted.engine.sync import closures

    bases = [np.zeros(3), np.full(3, 0.5), np.array([1.0, 0.2, 0.0])]
    tints = [np.ones(3), np.array([1.0, 1.0, 0.0]), np.array([1.0, 0.01, 0.01])]
    coats = [
        None,
        closures.Coat(1.0, 0.0, 1.5, np.ones(3)),
        closures.Coat(0.5, 0.3, 1.5, np.ones(3)),
    ]
    for base, metallic, roughness, ior, level, tint, coat in itertools.product(
        bases,
        (0.0, 0.5, 1.0),
        (0.0, 0.05, 0.3, 1.0),
        (1.0, 1.5, 3.0),
        (0.0, 0.5, 1.0),
        tints,
        coats,
    ):
        yield closures.principled(
            base, metallic, roughness, ior, 0.0, 1.0, np.zeros(3), level, tint, coat=coat
        )
    for base, roughness in itertools.product(bases, (0.3, 0.8)):
        smooth = closures.principled(base, 0.0, 0.0, 1.5, 0.0, 1.0, np.zeros(3))
        rough = closures.principled(base, 0.0, roughness, 1.5, 0.0, 1.0, np.zeros(3))
        yield closures.add(smooth, rough, 0.5, 0.5)


def test_fresnels_rise_keeps_every_term_physical_from_head_on_to_grazing(addon):
    """Over the grid, head on and at grazing (rise 1): Kd and Ka stay >= 0, the mirror in
    [0, 1], and what a white world gives back (Ka plus the mirror) at most 1 (within 1e-4)."""
    from whitted.engine.sync.closures import to_row

    for closure in _closure_grid():
        row = to_row(closure, "m")
        for s in (0.0, 1.0):
            kd = np.add(row["kd"], np.multiply(row["kd_rise"], s))
            ka = np.add(row["ka"], np.multiply(row["ka_rise"], s))
            mirror = np.add(row["mirror"], np.multiply(row["mirror_rise"], s))
            assert kd.min() >= -1e-9 and ka.min() >= -1e-9, (closure, s, kd, ka)
            assert 0.0 <= mirror.min() and mirror.max() <= 1.0 + 1e-9, (closure, s, mirror)
            assert (ka + mirror).max() <= 1.0 + 1e-4, (closure, s, ka + mirror)


# Cycles 5.3's albedo of a Principled plane facing an orthographic camera under a white
# world (bench/grazing_parity.py's set-up, 128 samples): (F0, roughness) -> albedo.
CYCLES_HEAD_ON = {
    (0.04, 0.0): 0.0400,
    (0.04, 0.3): 0.0397,
    (0.04, 0.6): 0.0341,
    (0.04, 1.0): 0.0138,
    (0.08, 0.3): 0.0795,
    (0.08, 0.6): 0.0682,
    (0.5, 0.4): 0.4922,
    (0.5, 1.0): 0.2610,
    (0.9, 0.7): 0.8650,
    (0.9, 1.0): 0.7724,
}


@pytest.mark.parametrize(("f0", "roughness"), sorted(CYCLES_HEAD_ON))
def test_the_head_on_layer_albedo_is_within_5_percent_of_cycles(addon, f0, roughness):
    from whitted.engine.sync.closures import layer_albedo

    value = float(layer_albedo(np.array(f0), roughness))
    assert value == pytest.approx(CYCLES_HEAD_ON[(f0, roughness)], rel=0.05)


def test_the_world_light_of_a_mixs_rough_lobe_is_read_at_its_own_exponent(addon, row):
    """Mix(Glossy 0, Glossy 0.6): the highlight's exponent follows the mix (mostly the
    sharp lobe's), but the ambient term's glossy share is the rough lobe's albedo alone,
    so the world's light is read at the rough lobe's exponent (engine.tracer.glossy_world;
    the mix's read a lobe 15 times too narrow, 10 % off in review)."""
    from whitted.engine.tracer.lobes import shininess_from_roughness

    r = row(_two_glossy_lobes("rough_world", 0.0, 0.6))
    rough = float(shininess_from_roughness(0.6))
    assert r["ka_glossy_shininess"] == pytest.approx(rough)
    assert r["shininess"] > 10.0 * rough
