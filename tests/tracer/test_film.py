"""Output buffers: alpha 0 where only background is seen, z-depth and normals of the first hit."""

from __future__ import annotations

import numpy as np
import scenes
from scenes import BACKGROUND_DEPTH, glass, grid_plane, materials, render, settings

from engine.tracer.scene import FresnelMode, World


def half_plane_scene(sph=None, transparent_film=True):
    """A plane covering the left half of an orthographic top view (x < 0)."""
    world = World(
        background=(0.2, 0.3, 0.4), ambient=(1, 1, 1), camera_sees_background=not transparent_film
    )
    return scenes.scene(
        scenes.ortho_down((0, 0), 5.0, 4.0),
        materials({"ka": (0.5, 0.5, 0.5), "kd": (0, 0, 0)}, glass(1.0, FresnelMode.CONSTANT)),
        [grid_plane(-10, -10, 0.0, 10, z=0.0)],
        sph,
        world=world,
    )


def test_alpha_is_zero_where_only_background_is_seen_and_one_on_surfaces():
    img, _ = render(half_plane_scene(), settings(8, 8))
    left, right = img.rgba[:, :4], img.rgba[:, 4:]
    assert (left[..., 3] == 1).all() and np.allclose(left[..., :3], 0.5)
    assert (right[..., 3] == 0).all() and (right[..., :3] == 0).all()  # transparent film
    img, _ = render(half_plane_scene(transparent_film=False), settings(8, 8))
    np.testing.assert_allclose(img.rgba[:, 4:], np.broadcast_to([0.2, 0.3, 0.4, 1.0], (8, 4, 4)))


def test_background_seen_straight_through_a_clear_ball_stays_transparent():
    sph = scenes.spheres([(1.0, 0.0, 1.0)], [0.8], [1])
    img, _ = render(half_plane_scene(sph), settings(8, 8))
    assert (img.rgba[:, 4:, 3] == 0).all()


def test_depth_and_normal_buffers_hold_the_first_hit():
    img, _ = render(half_plane_scene(), settings(8, 8))
    np.testing.assert_allclose(img.depth[:, :4], 5.0, rtol=1e-6)
    assert (img.depth[:, 4:] == BACKGROUND_DEPTH).all()
    np.testing.assert_allclose(img.normal[:, :4], np.broadcast_to([0, 0, 1.0], (8, 4, 3)))
    assert (img.normal[:, 4:] == 0).all()
