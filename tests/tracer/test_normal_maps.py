"""Tangent-space normal maps against their definition on a sun-lit plane.

The plane z = 0 has UV u along +x and v along +y, so its tangent is +x, its bitangent +y
and its normal +Z. A one-texel normal map of colour (m + 1)/2 turns the shading normal to
unit(m) (Cycles' Normal Map node), which a sun along -L then lights by Kd/pi E max(0, N'.L).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import scenes
from scenes import diffuse, grid_plane, materials, ortho_down, render, settings, sun_light

from engine.tracer.lobes import view_albedo_ratio
from engine.tracer.textures import ImageTexture, Interpolation

KD, STRENGTH = 0.5, 2.0
TILT = np.radians(35.0)


def plane(tangents: bool = True):
    mesh = grid_plane(-3, -3, 3, 3, cells=2)
    uv = (mesh.vertices[:, :2] + 3.0) / 6.0
    corner = np.zeros((len(mesh.triangles), 3, 4))
    corner[..., 0], corner[..., 3] = 1.0, 1.0  # tangent +x, bitangent sign +1
    return replace(
        mesh, corner_uvs=uv[mesh.triangles], corner_tangents=corner if tangents else None
    )


def normal_map(m) -> ImageTexture:
    m = np.asarray(m, np.float64) / np.linalg.norm(m)
    return ImageTexture(
        ((m + 1.0) / 2.0).reshape(1, 1, 3).astype(np.float32), Interpolation.CLOSEST
    )


def lit(mesh, texture, light_direction, strength=1.0) -> np.ndarray:
    """The plane's pixels under a sun shining along ``light_direction``."""
    row = diffuse((KD, KD, KD), normal_texture=0, normal_strength=strength)
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, 4.0),
        materials(row),
        [mesh],
        lights=[sun_light(light_direction, STRENGTH)],
    )
    sc.textures = [texture]
    img, renderer = render(sc, settings(8, 8))
    assert "normal maps: on" in renderer.plan.summary()
    return img.rgba[..., :3].astype(np.float64)


def lambert(normal, toward_light) -> float:
    """Kd/pi E max(0, N.L) times the bump shadowing of Conty Estevez et al. (2019), as Cycles
    applies it, for the plane's unbent normal +Z: alpha^2 = tan^2(N0, N)/8,
    G = 2 / (1 + sqrt(1 + alpha^2 tan^2 i)), i the light's angle from +Z."""
    n = np.asarray(normal, np.float64) / np.linalg.norm(normal)
    l_dir = np.asarray(toward_light, np.float64) / np.linalg.norm(toward_light)
    cos = float(n @ l_dir)
    if cos <= 0.0 or l_dir[2] <= 0.0:
        return 0.0
    alpha2 = min(1.0, (1.0 - n[2] ** 2) / n[2] ** 2 / 8.0)
    tan2_i = (1.0 - l_dir[2] ** 2) / l_dir[2] ** 2
    shadowing = 2.0 / (1.0 + np.sqrt(1.0 + alpha2 * tan2_i))
    return KD / np.pi * STRENGTH * cos * shadowing


@pytest.mark.parametrize(
    "toward_light", [(0.0, 0.0, 1.0), (0.5, 0.0, 1.0), (-0.3, 0.6, 1.0), (-1.5, 0.0, 0.4)]
)
@pytest.mark.parametrize(
    "m", [(np.sin(TILT), 0.0, np.cos(TILT)), (0.0, -np.sin(TILT), np.cos(TILT))]
)
def test_a_normal_map_turns_the_shading_normal_along_tangent_and_bitangent(m, toward_light):
    got = lit(plane(), normal_map(m), -np.asarray(toward_light))
    np.testing.assert_allclose(got, lambert(m, toward_light), rtol=1e-5)


def test_strength_blends_the_mapped_normal_with_the_surfaces():
    m = np.array([np.sin(TILT), 0.0, np.cos(TILT)])
    blended = np.array([0.0, 0.0, 1.0]) + (m - np.array([0.0, 0.0, 1.0])) * 0.4
    toward = (0.5, 0.0, 1.0)
    got = lit(plane(), normal_map(m), -np.asarray(toward), strength=0.4)
    np.testing.assert_allclose(got, lambert(blended, toward), rtol=1e-5)


def test_a_flat_normal_map_changes_nothing_and_a_mesh_without_tangents_keeps_its_normal():
    toward = (0.5, 0.2, 1.0)
    flat = lit(plane(), normal_map((0.0, 0.0, 1.0)), -np.asarray(toward))
    untangented = lit(plane(tangents=False), normal_map((1.0, 0.0, 1.0)), -np.asarray(toward))
    expected = lambert((0.0, 0.0, 1.0), toward)
    np.testing.assert_allclose(flat, expected, rtol=1e-5)
    np.testing.assert_allclose(untangented, expected, rtol=1e-6)


def test_a_mirrored_instance_mirrors_the_tangent_but_keeps_the_bitangent():
    """Mirrored across x: an x tilt turns toward -x, a y tilt stays toward +y."""
    flip = np.diag([-1.0, 1.0, 1.0, 1.0])
    mirrored = replace(plane(), instances=flip[None])
    toward = (0.5, 0.5, 1.0)
    x_tilt = (np.sin(TILT), 0.0, np.cos(TILT))
    y_tilt = (0.0, np.sin(TILT), np.cos(TILT))
    got_x = lit(mirrored, normal_map(x_tilt), -np.asarray(toward))
    got_y = lit(mirrored, normal_map(y_tilt), -np.asarray(toward))
    np.testing.assert_allclose(got_x, lambert((-x_tilt[0], 0.0, x_tilt[2]), toward), rtol=1e-5)
    np.testing.assert_allclose(got_y, lambert(y_tilt, toward), rtol=1e-5)


def test_a_strength_above_1_scales_the_tangent_part_as_cycles():
    """Cycles in tangent space: m.xy *= k and m.z = 1 + (m.z - 1) min(k, 1), so k = 2
    doubles the tilt's tangent part and keeps m.z."""
    m = np.array([np.sin(TILT), 0.0, np.cos(TILT)])
    bent = np.array([2.0 * m[0], 0.0, m[2]])
    toward = (0.5, 0.0, 1.0)
    got = lit(plane(), normal_map(m), -np.asarray(toward), strength=2.0)
    np.testing.assert_allclose(got, lambert(bent, toward), rtol=1e-5)


@pytest.mark.parametrize("scale", [(2.0, 2.0, 2.0), (2.0, 1.0, 1.0), (1.0, 0.7, 3.0)])
def test_an_instances_scale_bends_the_mapped_normal_as_a_normal(scale):
    """The mapped normal is built in object space and carried to the world by the normal
    matrix (inverse transpose), as Cycles does: unit(M^-T (m.x T + m.y B + m.z N))."""
    matrix = np.diag([*scale, 1.0])
    scaled = replace(plane(), instances=matrix[None])
    m = np.array([np.sin(TILT), 0.3, np.cos(TILT)])
    m /= np.linalg.norm(m)
    world = np.linalg.inv(matrix[:3, :3]).T @ m
    toward = (0.5, 0.2, 1.0)
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, 4.0),
        materials(diffuse((KD, KD, KD), normal_texture=0)),
        [scaled],
        lights=[sun_light(-np.asarray(toward), STRENGTH)],
    )
    sc.textures = [normal_map(m)]
    img, _ = render(sc, settings(8, 8))
    np.testing.assert_allclose(img.rgba[..., :3], lambert(world, toward), rtol=1e-5)


def test_the_highlight_of_a_bent_normal_is_not_softened():
    """Cycles softens only diffuse light on bent normals: a pure Blinn-Phong surface keeps
    Ks r lobe(N'.H, N'.L, N'.V) E (N'.L) (scenes.highlight_lobe), H between the light and
    the view (+Z), r the lobe's view albedo ratio at N'.V."""
    m = np.array([np.sin(TILT), 0.0, np.cos(TILT)])
    toward = np.array([np.sin(np.radians(75.0)), 0.0, np.cos(np.radians(75.0))])
    e, ks = 20.0, 0.5
    row = {"kd": (0.0, 0.0, 0.0), "ka": (0.0, 0.0, 0.0), "ks": (ks, ks, ks), "shininess": e}
    row.update(mirror=(0.0, 0.0, 0.0), normal_texture=0)
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, 4.0),
        materials(row),
        [plane()],
        lights=[sun_light(-toward, STRENGTH)],
    )
    sc.textures = [normal_map(m)]
    img, _ = render(sc, settings(8, 8))
    half = (toward + np.array([0.0, 0.0, 1.0])) / np.linalg.norm(toward + np.array([0, 0, 1.0]))
    lobe = scenes.highlight_lobe(e, m @ half, m @ toward, m[2])  # the view is +Z
    ratio = view_albedo_ratio(np.array(e), np.array(m[2]))
    expected = ks * ratio * lobe * STRENGTH * (m @ toward)
    np.testing.assert_allclose(img.rgba[..., :3], expected, rtol=1e-5)


def test_bent_normals_reflect_above_the_surface_as_cycles_bump_map_correction():
    """Where a bent normal would mirror the view below t = min(0.9 I.Ng, 0.01) over the
    geometric surface, the corrected normal (unit, in the plane of N and Ng) reflects it
    exactly at t; elsewhere the normal is kept."""
    from engine.tracer.normal_maps import valid_reflection_normals

    rng = np.random.default_rng(4)
    ng = np.tile([0.0, 0.0, 1.0], (2000, 1))
    view = rng.normal(size=(2000, 3))
    view[:, 2] = np.abs(view[:, 2]) + 0.02
    view /= np.linalg.norm(view, axis=1, keepdims=True)
    normal = rng.normal(size=(2000, 3))
    normal[:, 2] = np.abs(normal[:, 2]) + 0.05
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    fixed = valid_reflection_normals(ng, view, normal)

    def height(n):
        return ((2.0 * (n * view).sum(1)[:, None] * n - view) * ng).sum(1)

    threshold = np.minimum(0.9 * view[:, 2], 0.01)
    low = height(normal) < threshold
    assert 100 < low.sum() < 1900
    np.testing.assert_array_equal(fixed[~low], normal[~low])
    np.testing.assert_allclose(np.linalg.norm(fixed, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(height(fixed)[low], threshold[low], atol=1e-9)
    in_plane = (np.cross(normal[low], ng[low]) * fixed[low]).sum(1)
    np.testing.assert_allclose(in_plane, 0.0, atol=1e-12)
