"""Fresnel's rise toward grazing views (engine.tracer.grazing): the shape against exact
Fresnel, and each term that rises (mirror, diffuse, ambient, highlight) against the closed
form of a plane seen at a given angle."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scenes

from engine.tracer.grazing import rise_shape, shape_rows
from engine.tracer.optics import fresnel_exact, refraction_cosine
from engine.tracer.plan import make_plan
from engine.tracer.renderer import Renderer
from engine.tracer.scene import World
from engine.tracer.vec import of_rows

BLACK = (0.0, 0.0, 0.0)
F0_GLASS = 0.04  # ((1.5 - 1) / (1.5 + 1))^2


def exact_fresnel(cos: float, eta: float) -> float:
    c = np.array([cos])
    cos_t, tir = refraction_cosine(c, np.array([1.0 / eta]))
    return float(fresnel_exact(c, cos_t, 1.0, eta, tir)[0])


def test_the_dielectric_shape_is_exact_fresnel_remapped_from_0_facing_to_1_at_grazing():
    cos80 = math.cos(math.radians(80.0))
    expected = (0.387704354691473 - F0_GLASS) / (1.0 - F0_GLASS)  # the reference F
    assert float(rise_shape(np.array(cos80), 1.5, 1.0)) == pytest.approx(expected, rel=1e-9)
    assert float(rise_shape(np.array(1.0), 1.5, 1.0)) == pytest.approx(0.0, abs=1e-12)
    assert float(rise_shape(np.array(0.0), 1.5, 1.0)) == pytest.approx(1.0, abs=1e-12)


def test_an_index_ratio_of_one_has_no_dielectric_rise_at_any_angle():
    c = np.linspace(0.0, 1.0, 11)
    assert np.all(rise_shape(c, 1.0, 1.0) == 0.0)


def test_the_metal_shape_is_schlicks_and_shares_blend_linearly():
    c = np.linspace(0.0, 1.0, 11)
    schlick = (1.0 - c) ** 5
    assert np.allclose(rise_shape(c, 1.5, 0.0), schlick, rtol=0, atol=1e-15)
    blend = rise_shape(c, 1.5, 0.25)
    assert np.allclose(blend, 0.25 * rise_shape(c, 1.5, 1.0) + 0.75 * schlick, atol=1e-15)


def _plane_seen_at(angle_deg: float, material: dict, lights=(), world=None):
    """(mean RGB of a 6x4 orthographic view of a large plane seen ``angle_deg`` off its
    normal, the renderer)."""
    a = math.radians(angle_deg)
    eye = (-10.0 * math.sin(a), 0.0, 10.0 * math.cos(a))
    cam = scenes.ortho_camera(scenes.look_at(eye, (0.0, 0.0, 0.0)), 0.5)
    plane = scenes.grid_plane(-200.0, -200.0, 200.0, 200.0)
    sc = scenes.scene(cam, scenes.materials(material), [plane], lights=list(lights), world=world)
    image, renderer = scenes.render(sc, scenes.settings(6, 4))
    return image.rgba[..., :3].reshape(-1, 3).mean(axis=0), renderer


def _smooth_plastic(**extra) -> dict:
    """A black smooth dielectric of ior 1.5 as the sync makes it: mirror F0 rising to 1."""
    return {
        "kd": BLACK,
        "ka": BLACK,
        "ks": BLACK,
        "shininess": 10000.0,
        "mirror": (F0_GLASS,) * 3,
        "mirror_rise": (1.0 - F0_GLASS,) * 3,
        "grazing_eta": 1.5,
        "grazing_dielectric": 1.0,
        **extra,
    }


@pytest.mark.parametrize("angle_deg", [0.0, 45.0, 70.0, 85.0])
def test_a_smooth_dielectric_mirrors_a_white_world_by_exact_fresnel(angle_deg):
    world = World(background=(1.0, 1.0, 1.0), ambient=BLACK)
    seen, _ = _plane_seen_at(angle_deg, _smooth_plastic(), world=world)
    expected = exact_fresnel(math.cos(math.radians(angle_deg)), 1.5)
    assert seen == pytest.approx([expected] * 3, rel=2e-3)


def test_the_classic_mirror_without_a_rise_reflects_the_same_from_every_view():
    world = World(background=(1.0, 1.0, 1.0), ambient=BLACK)
    material = _smooth_plastic(mirror_rise=BLACK)
    seen, renderer = _plane_seen_at(85.0, material, world=world)
    assert seen == pytest.approx([F0_GLASS] * 3, rel=1e-6)
    assert not renderer.plan.grazing


@pytest.mark.parametrize("angle_deg", [0.0, 60.0, 80.0])
def test_the_diffuse_under_the_layer_loses_what_the_mirror_gains(angle_deg):
    """Lambert under a sun along the normal: Kd + Kd_rise S(N.V), S exact Fresnel's rise."""
    kd, sun = 0.8, 3.0
    material = _smooth_plastic(kd=(kd,) * 3, kd_rise=(-kd * (1.0 - F0_GLASS),) * 3)
    light = scenes.sun_light((0.0, 0.0, -1.0), sun)
    seen, renderer = _plane_seen_at(angle_deg, material, lights=[light])
    c = math.cos(math.radians(angle_deg))
    s = float(rise_shape(np.array(c), 1.5, 1.0))
    expected = (kd - kd * (1.0 - F0_GLASS) * s) / math.pi * sun
    assert seen == pytest.approx([expected] * 3, rel=1e-4)
    assert renderer.plan.grazing


def test_the_ambient_term_rises_with_the_view():
    ka, ia, rise = 0.1, 2.0, 0.5
    material = {**scenes.diffuse(BLACK), "ka": (ka,) * 3, "ka_rise": (rise,) * 3}
    material.update(shininess=10000.0, grazing_eta=1.5, grazing_dielectric=1.0)
    world = World(background=BLACK, ambient=(ia,) * 3)
    for angle in (0.0, 75.0):
        seen, _ = _plane_seen_at(angle, material, world=world)
        s = float(rise_shape(np.array(math.cos(math.radians(angle))), 1.5, 1.0))
        # the tracer's shape is tabulated (grazing.SHAPE_NODES): within 1e-4 of exact
        assert seen == pytest.approx([(ka + rise * s) * ia] * 3, rel=1e-4)


@pytest.mark.parametrize(
    ("view_deg", "light_deg", "shininess"),
    [(30.0, 30.0, 200.0), (80.0, 80.0, 200.0), (80.0, 0.0, 2.0)],
)
def test_the_highlight_rises_by_the_shape_at_its_half_vector(view_deg, light_deg, shininess):
    """A lobe under a sun on the other side of the normal: the half vector is (light +
    view) / 2 degrees from the view, so the highlight is (Ks + Ks_rise S(V.H)) / Ks times
    the one without a rise (a sun along the normal seen at 80 degrees: S(cos 40 deg),
    not S(cos 80 deg) of the view)."""
    b = math.radians(light_deg)
    sun = scenes.sun_light((-math.sin(b), 0.0, -math.cos(b)), 2.0, angle_rad=math.radians(2.0))
    ks, ks_rise = 0.05, 0.9
    lobe = {**scenes.diffuse(BLACK), "ks": (ks,) * 3, "shininess": shininess}
    rising = {**lobe, "ks_rise": (ks_rise,) * 3, "grazing_eta": 1.5, "grazing_dielectric": 1.0}
    plain, _ = _plane_seen_at(view_deg, lobe, lights=[sun])
    risen, _ = _plane_seen_at(view_deg, rising, lights=[sun])
    v_dot_h = math.cos(math.radians(0.5 * (view_deg + light_deg)))
    s = float(rise_shape(np.array(v_dot_h), 1.5, 1.0))
    assert plain[0] > 0.0
    assert risen[0] / plain[0] == pytest.approx((ks + ks_rise * s) / ks, rel=0.03)


def test_materials_without_a_rise_leave_it_out_of_the_plan():
    sc = scenes.two_boxes_and_a_sphere()
    renderer = Renderer(sc, scenes.settings(8, 8))
    assert not renderer.plan.grazing
    assert "grazing Fresnel: off" in renderer.plan.summary()
    st = scenes.settings(8, 8)
    sc.materials.mirror_rise[0] = 0.5
    plan = make_plan(Renderer(sc, st).geometry, sc.materials, sc.camera, st)
    assert plan.grazing and "grazing Fresnel: on, 1 material(s)" in plan.summary()


@pytest.mark.parametrize("eta", [1.05, 1.33, 1.5, 2.5])
def test_the_tabulated_shape_is_within_3e_4_of_the_exact_one(eta):
    cosines = np.linspace(0.0, 1.0, 10001)
    rows = shape_rows(np.array([1.0, eta]), np.array([0.0, 0.7]))
    tabulated = of_rows(rows, np.ones(cosines.size, np.int64), cosines)
    assert np.abs(tabulated - rise_shape(cosines, eta, 0.7)).max() < 3e-4
    assert of_rows(rows, np.array([1]), np.array([1.0]))[0] == pytest.approx(0.0, abs=1e-15)


def test_the_light_passes_recombine_with_materials_that_rise():
    """The showcase scene with every material given a rise (a smooth plastic's mirror, a
    highlight's and ambient's rise, a falling diffuse): the compositor's recombination of
    the light passes is still Combined, and the rise changes what the passes hold."""
    from test_light_passes import aa_settings, recombined

    plain = scenes.showcase_scene()
    rising = scenes.showcase_scene()
    m = rising.materials
    m.mirror_rise[:] = (
        np.clip(1.0 - m.mirror - 0.5, 0.0, None) * (m.mirror.max(axis=1) > 0)[:, None]
    )
    m.ks_rise[:] = 0.5
    m.ka_rise[:] = 0.1
    m.kd_rise[:] = -0.5 * m.kd
    m.grazing_eta[:] = 1.5
    m.grazing_dielectric[:] = 1.0
    img, renderer = scenes.render(rising, aa_settings())
    assert renderer.plan.grazing
    np.testing.assert_allclose(recombined(img.aovs), img.rgba[..., :3], rtol=1e-5, atol=1e-6)
    before, _ = scenes.render(plain, aa_settings())
    assert np.abs(img.aovs["diffuse_color"] - before.aovs["diffuse_color"]).max() > 0.01
    assert np.abs(img.aovs["glossy_color"] - before.aovs["glossy_color"]).max() > 0.01
