"""Lamps with a size show in mirrors and to the camera as in Cycles: a chrome floor seen
from above reflects an area light, a sized point light and a sun with an angle, by the
lights' Ray Visibility."""

from __future__ import annotations

import math

import blender_support as bs
import numpy as np
import pytest

LAMPS = {
    "area": ("AREA", {"energy": 50.0, "size": 1.0}),
    "disk": ("AREA", {"energy": 50.0, "size": 1.2, "shape": "DISK"}),
    "point": ("POINT", {"energy": 100.0, "shadow_soft_size": 0.5}),
    "sun": ("SUN", {"energy": 3.0, "angle": math.radians(10.0)}),
}


def _chrome_floor(engine: str, lamp: str, **visibility):
    scene = bs.new_scene(engine, (16, 16))
    bs.use_box_filter(scene)
    scene.whitted.samples = 16  # the lamp's outline, as Cycles' 64 samples cover it
    if engine == "CYCLES":
        bs.use_cycles(scene, 64)
    bs.add_camera(scene, location=(0, 0, 5), type="ORTHO", ortho_scale=4.0)
    chrome = bs.principled("chrome", Base_Color=(1, 1, 1, 1), Metallic=1.0, Roughness=0.0)
    bs.add_mesh(scene, "plane", chrome, size=10.0)
    kind, data = LAMPS[lamp]
    light = bs.add_light(scene, kind, (0, 0, 2), **data)
    for name, value in visibility.items():
        setattr(light, name, value)
    return scene


def _both(lamp: str, tmp_path, **visibility) -> tuple[np.ndarray, np.ndarray]:
    out = []
    for engine in ("WHITTED", "CYCLES"):
        scene = _chrome_floor(engine, lamp, **visibility)
        out.append(bs.render(scene, tmp_path / f"{engine}.exr")["rgba"][..., :3])
    return out[0], out[1]


@pytest.mark.parametrize("lamp", sorted(LAMPS))
def test_a_chrome_floor_reflects_lamps_with_a_size_as_cycles_does(addon, tmp_path, lamp):
    whitted, cycles = _both(lamp, tmp_path)
    assert cycles.max() > 1.0  # the lamp shows
    inside = cycles[..., 0] > 0.99 * cycles.max()  # pixels the lamp covers whole
    np.testing.assert_allclose(whitted[inside], cycles[inside], rtol=0.01)
    outside = cycles[..., 0] < 1e-3
    np.testing.assert_allclose(whitted[outside], 0.0, atol=1e-3)
    assert np.abs(whitted.sum() / cycles.sum() - 1.0) < 0.05  # edges too, on the whole


def test_a_lamp_hidden_from_glossy_rays_is_not_reflected(addon, tmp_path):
    whitted, cycles = _both("point", tmp_path, visible_glossy=False, visible_camera=False)
    assert cycles.max() < 1e-3
    assert whitted.max() < 1e-3


def test_the_camera_sees_a_sized_point_light_and_the_floor_through_it(addon, tmp_path):
    whitted, cycles = _both("point", tmp_path, visible_camera=True)
    centre = (slice(7, 9), slice(7, 9))
    lamp = 100.0 / (4.0 * math.pi**2 * 0.25)  # P / (4 pi^2 r^2), seen twice
    np.testing.assert_allclose(cycles[centre], 2.0 * lamp, rtol=0.01)
    np.testing.assert_allclose(whitted[centre], cycles[centre], rtol=0.01)


def test_a_portal_area_light_neither_shows_nor_lights(addon, tmp_path):
    """A portal only guides Cycles' sampling of the world: nothing of it is seen or lit."""
    scene = _chrome_floor("WHITTED", "area")
    next(o for o in scene.objects if o.type == "LIGHT").data.cycles.is_portal = True
    assert bs.render(scene, tmp_path / "w.exr")["rgba"][..., :3].max() == 0.0


@pytest.mark.parametrize("roughness", [0.0, 0.05])
def test_a_chrome_floor_reflects_blenders_default_sun_as_cycles_does(addon, tmp_path, roughness):
    """A 0.526 degree sun in chrome through an 800 mm lens: a sharp disc of its radiance,
    as Cycles shows it, not the highlight's glint (which spread it over 0.8 degrees at 4 %
    of its radiance). At roughness 0.05 Cycles blurs it by the lobe (Whitted's mirror ray
    cannot, so its peak stays higher), the light reflected is the same."""
    out = []
    for engine in ("WHITTED", "CYCLES"):
        scene = bs.new_scene(engine, (32, 32))
        bs.use_box_filter(scene)
        scene.whitted.samples = 16
        scene.whitted.adaptive_threshold = 0.0
        if engine == "CYCLES":
            bs.use_cycles(scene, 128)
        bs.add_camera(scene, location=(0, 0, 5), lens=800.0)
        chrome = bs.principled("chrome", Base_Color=(1, 1, 1, 1), Metallic=1.0, Roughness=roughness)
        bs.add_mesh(scene, "plane", chrome, size=10.0)
        bs.add_light(scene, "SUN", (0, 0, 2), energy=3.0, angle=math.radians(0.526))
        out.append(bs.render(scene, tmp_path / f"{engine}.exr")["rgba"][..., 0])
    whitted, cycles = out
    assert whitted.sum() / cycles.sum() == pytest.approx(1.0, abs=0.02)
    if roughness == 0.0:
        disc = 3.0 / (math.pi * math.sin(math.radians(0.526) / 2.0) ** 2)
        assert cycles.max() == pytest.approx(disc, rel=0.01)
        assert whitted.max() == pytest.approx(disc, rel=0.01)
        half = 0.5 * disc  # pixels the disc covers at least half of
        assert (whitted > half).sum() == pytest.approx((cycles > half).sum(), abs=3)
