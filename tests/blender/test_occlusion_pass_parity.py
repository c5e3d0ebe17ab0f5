"""The Ambient Occlusion pass (View Layer > Passes) against Cycles: a floor under a card the
camera does not see, with the world's AO distance beyond the card and short of it."""

from __future__ import annotations

import blender_support as bs
import numpy as np
import pytest


def _occlusion(engine: str, distance: float, tmp_path) -> np.ndarray:
    scene = bs.engine_scene(engine, (32, 8), cycles_samples=256, whitted_samples=64)
    bs.add_camera(scene, location=(0, 0, 6), type="ORTHO", ortho_scale=8.0)
    bs.add_mesh(scene, "plane", bs.principled("floor"), size=6.0)
    card = bs.add_mesh(scene, "plane", bs.principled("card"), size=2.0, location=(2, 0, 1.0))
    card.visible_camera = False
    scene.view_layers[0].use_pass_ambient_occlusion = True
    scene.world.light_settings.distance = distance
    passes = bs.render_passes(scene, tmp_path / f"{engine}.exr")
    return np.stack([passes[f"ViewLayer.Ambient Occlusion.{c}"] for c in "RGB"], axis=-1)


@pytest.mark.parametrize("distance", [10.0, 0.3])
def test_the_occlusion_pass_matches_cycles(addon, tmp_path, distance):
    whitted, cycles = (_occlusion(e, distance, tmp_path) for e in ("WHITTED", "CYCLES"))
    np.testing.assert_allclose(whitted[4], cycles[4], atol=0.08)  # 64 samples' noise
    assert abs(whitted[4].mean() - cycles[4].mean()) < 0.01
