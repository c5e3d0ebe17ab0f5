"""A shadow catcher floor (Object > Visibility > Mask > Shadow Catcher) renders as in
Cycles: the background darkened by its shadows on opaque film, clear film with the shadows
in alpha on transparent film, and with the Shadow Catcher pass on, clear Combined and the
shadows' ratio in the pass."""

from __future__ import annotations

import blender_support as bs
import numpy as np
import pytest

LIT, SHADOWED, CUBE = (4, 12), (4, 24), (4, 4)  # (row, column) of the 32x8 image


def _scene(engine: str, transparent: bool, catcher_pass: bool = False):
    """A catcher floor under a sun straight down and a dim blue world; a card the camera
    does not see shadows x in [1.5, 2.5]; a red cube stands on the floor at x = -3."""
    scene = bs.engine_scene(engine, (32, 8), cycles_samples=64, whitted_samples=4)
    background = scene.world.node_tree.nodes["Background"]
    background.inputs["Color"].default_value = (0.2, 0.4, 0.8, 1.0)
    background.inputs["Strength"].default_value = 0.1
    scene.render.film_transparent = transparent
    scene.view_layers[0].cycles.use_pass_shadow_catcher = catcher_pass
    bs.add_camera(scene, location=(0, 0, 6), type="ORTHO", ortho_scale=8.0)
    floor = bs.principled("floor", Base_Color=(0.8, 0.8, 0.8, 1), Roughness=1.0)
    bs.add_mesh(scene, "plane", floor, size=20.0).is_shadow_catcher = True
    card = bs.add_mesh(scene, "plane", bs.principled("card"), size=1.0, location=(2, 0, 1.0))
    card.visible_camera = False
    red = bs.principled("cube", Base_Color=(0.8, 0.1, 0.1, 1))
    bs.add_mesh(scene, "cube", red, size=1.0, location=(-3, 0, 0.5))
    bs.add_light(scene, "SUN", (0, 0, 5), energy=3.0, angle=0.0)
    return scene


def _both(transparent: bool, tmp_path, catcher_pass: bool = False):
    out = {}
    for engine in ("WHITTED", "CYCLES"):
        scene = _scene(engine, transparent, catcher_pass)
        out[engine] = bs.render_passes(scene, tmp_path / f"{engine}.exr")
    return out["WHITTED"], out["CYCLES"]


def _rgba(passes: dict, name: str = "Combined") -> np.ndarray:
    return np.stack([passes[f"ViewLayer.{name}.{c}"] for c in "RGBA"], axis=-1)


def test_on_opaque_film_the_catcher_shows_the_background_darkened_by_its_shadows(addon, tmp_path):
    whitted, cycles = (_rgba(p) for p in _both(False, tmp_path))
    np.testing.assert_allclose(whitted[LIT], cycles[LIT], atol=2e-3)
    np.testing.assert_allclose(whitted[SHADOWED], cycles[SHADOWED], atol=2e-3)
    assert whitted[SHADOWED][2] < 0.1 * whitted[LIT][2]  # the shadow is dark
    np.testing.assert_allclose(whitted[CUBE], cycles[CUBE], rtol=0.1)  # not a catcher


def test_on_transparent_film_the_shadows_are_in_alpha(addon, tmp_path):
    whitted, cycles = (_rgba(p) for p in _both(True, tmp_path))
    assert whitted[LIT] == pytest.approx([0.0] * 4, abs=1e-6)
    assert whitted[SHADOWED][:3] == pytest.approx([0.0] * 3, abs=1e-6)
    assert whitted[SHADOWED][3] == pytest.approx(cycles[SHADOWED][3], abs=0.02)
    assert cycles[SHADOWED][3] > 0.9


def test_the_shadow_catcher_pass_holds_the_ratio_and_combined_is_clear(addon, tmp_path):
    whitted, cycles = _both(False, tmp_path, catcher_pass=True)
    combined = _rgba(whitted)
    assert combined[LIT] == pytest.approx([0.0] * 4, abs=1e-6)
    assert combined[SHADOWED] == pytest.approx([0.0] * 4, abs=1e-6)
    assert _rgba(cycles)[SHADOWED][3] == pytest.approx(0.0, abs=1e-3)
    ratio_w = np.stack([whitted[f"ViewLayer.Shadow Catcher.{c}"] for c in "RGB"], axis=-1)
    ratio_c = np.stack([cycles[f"ViewLayer.Shadow Catcher.{c}"] for c in "RGB"], axis=-1)
    np.testing.assert_allclose(ratio_w[LIT], ratio_c[LIT], atol=0.01)
    np.testing.assert_allclose(ratio_w[CUBE], [1.0] * 3, atol=1e-6)
    np.testing.assert_allclose(ratio_w[SHADOWED], ratio_c[SHADOWED], atol=0.02)


def test_what_lies_below_a_catcher_is_hidden_at_any_max_depth(addon, tmp_path):
    """A red cube sunk below the catcher floor: Cycles' camera ray goes from the catcher to
    the background only; so does Whitted's, even with Max Depth 0."""
    out = {}
    for engine in ("WHITTED", "CYCLES"):
        scene = _scene(engine, transparent=False)
        red = bs.principled("sunk", Base_Color=(0.8, 0.1, 0.1, 1))
        bs.add_mesh(scene, "cube", red, size=1.0, location=(-1.0, 0, -1.0))
        if engine == "WHITTED":
            scene.whitted.max_depth = 0
        out[engine] = _rgba(bs.render_passes(scene, tmp_path / f"{engine}.exr"))
    np.testing.assert_allclose(out["WHITTED"][LIT], out["CYCLES"][LIT], atol=2e-3)


def test_a_catcher_without_materials_takes_the_default_materials_catcher_row(addon, tmp_path):
    scene = bs.new_scene("WHITTED", (8, 8))
    bs.use_box_filter(scene)
    bs.add_camera(scene, location=(0, 0, 6), type="ORTHO", ortho_scale=4.0)
    bs.add_mesh(scene, "plane", size=10.0).is_shadow_catcher = True
    card = bs.add_mesh(scene, "plane", size=1.0, location=(0, 0, 1.0))
    card.visible_camera = False
    bs.add_light(scene, "SUN", (0, 0, 5), energy=3.0, angle=0.0)
    scene.render.film_transparent = True
    alpha = bs.render(scene, tmp_path / "w.exr")["rgba"][..., 3]
    assert alpha[4, 4] == pytest.approx(1.0, abs=1e-6)  # the card's shadow, all of the light
    assert alpha[0, 0] == pytest.approx(0.0, abs=1e-6)
