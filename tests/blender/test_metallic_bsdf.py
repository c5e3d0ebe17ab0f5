"""The Metallic BSDF shades as the Principled BSDF's metal of its facing reflectance, as in
Cycles: F82 Tint's Base Color, or a Physical Conductor's complex index."""

from __future__ import annotations

import blender_support as bs
import bpy
import numpy as np
import pytest

GOLD_N, GOLD_K = (0.18, 0.42, 1.37), (3.42, 2.35, 1.77)  # a conductor's index n + ik


def _metallic(fresnel: str, roughness: float, color=(0.9, 0.5, 0.2)):
    material = bpy.data.materials.new("metal")
    nodes, links = material.node_tree.nodes, material.node_tree.links
    nodes.remove(nodes["Principled BSDF"])
    node = nodes.new("ShaderNodeBsdfMetallic")
    node.fresnel_type = fresnel
    sockets = {socket.identifier: socket for socket in node.inputs}  # hidden ones too
    sockets["Base Color"].default_value = (*color, 1.0)
    sockets["IOR"].default_value = GOLD_N
    sockets["Extinction"].default_value = GOLD_K
    sockets["Roughness"].default_value = roughness
    links.new(node.outputs[0], nodes["Material Output"].inputs["Surface"])
    return material


def _row(material):
    from whitted.engine.sync.materials import material_row

    return material_row(material, [])


@pytest.mark.parametrize("roughness", [0.05, 0.5])
def test_f82_tint_is_the_principled_metal_of_its_base_color(addon, roughness):
    principled = bs.principled(Base_Color=(0.9, 0.5, 0.2, 1), Metallic=1.0, Roughness=roughness)
    want = _row(principled)
    got = _row(_metallic("F82", roughness))
    for key in ("ka", "kd", "ks", "shininess", "mirror", "ks_rise", "mirror_rise"):
        assert got[key] == pytest.approx(want[key]), key


def test_a_physical_conductor_reflects_its_normal_incidence_fresnel(addon):
    n, k = np.array(GOLD_N), np.array(GOLD_K)
    f0 = ((n - 1.0) ** 2 + k**2) / ((n + 1.0) ** 2 + k**2)
    row = _row(_metallic("PHYSICAL_CONDUCTOR", 0.05))
    assert row["mirror"] == pytest.approx(tuple(f0), rel=1e-6)
    assert row["kd"] == pytest.approx((0.0, 0.0, 0.0))


@pytest.mark.parametrize("fresnel", ["F82", "PHYSICAL_CONDUCTOR"])
@pytest.mark.parametrize("roughness", [0.05, 0.5])
def test_a_metallic_plane_under_a_white_world_matches_cycles(addon, tmp_path, fresnel, roughness):
    """Seen head on under a white world: the reflectance per channel within 3.5 % of
    Cycles (exact for the mirror; the rough lobe's layer albedo as the Principled's)."""
    whitted, cycles = bs.white_world_reflectance(lambda: _metallic(fresnel, roughness), tmp_path)
    np.testing.assert_allclose(whitted, cycles, rtol=0.035)
