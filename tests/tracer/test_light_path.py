"""Light Path flags at hits: what kind of ray met the surface, its length and depth."""

from __future__ import annotations

import numpy as np
import pytest
import scenes
from scenes import diffuse, grid_plane, materials, ortho_down, render, settings, sun_light

from engine.tracer.texcoords import RAY_CAMERA, RAY_REFLECTION, RAY_REFRACTION, RAY_SHADOW, HitFrame
from engine.tracer.textures import CoordinateTexture
from engine.tracer.textures import TextureCoordinates as K


def test_each_flag_is_one_for_its_rays_only():
    rays = np.array([RAY_CAMERA, RAY_REFLECTION, RAY_REFRACTION, RAY_SHADOW], np.int8)
    unit = np.tile([0.0, 0.0, 1.0], (4, 1))
    frame = HitFrame(unit, unit, unit, np.zeros(4, bool), rays, np.array([1.0, 2, 3, 4]), 2)
    flags = {
        K.IS_CAMERA_RAY: [1, 0, 0, 0],
        K.IS_REFLECTION_RAY: [0, 1, 0, 0],
        K.IS_TRANSMISSION_RAY: [0, 0, 1, 0],
        K.IS_SHADOW_RAY: [0, 0, 0, 1],
        K.IS_SINGULAR_RAY: [0, 1, 1, 0],
        K.IS_DIFFUSE_RAY: [0, 0, 0, 0],
        K.RAY_LENGTH: [1, 2, 3, 4],
        K.RAY_DEPTH: [2, 2, 2, 2],
    }
    for kind, want in flags.items():
        assert frame.values(kind)[:, 0] == pytest.approx(want), kind.name
        assert (frame.values(kind) == frame.values(kind)[:, :1]).all()  # a grey


@pytest.mark.parametrize("kind, seen", [(K.IS_CAMERA_RAY, 1.0), (K.IS_REFLECTION_RAY, 0.0)])
def test_a_floor_seen_by_the_camera_reads_its_camera_flag(kind, seen):
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, 4.0),
        materials(diffuse((1.0, 1.0, 1.0), texture=0)),
        [grid_plane(-2.0, -2.0, 2.0, 2.0)],
        lights=[sun_light((0.0, 0.0, -1.0), 3.0)],
    )
    sc.textures = [CoordinateTexture(kind)]
    image, _ = render(sc, settings(4, 4))
    assert image.rgba[..., 0] == pytest.approx(seen * 3.0 / np.pi)
