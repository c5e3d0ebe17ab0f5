"""A material's displacement against closed forms: read as Cycles' Bump Only method reads
it, a height rising linearly along u tilts a plane's shading normal by atan(s dH/dx) for
scale s, times the object's scale along the normal in object space
(tests/blender/test_displacement_bump.py compares with Cycles renders)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import scenes
from scenes import diffuse, materials, ortho_down, render, settings, sun_light
from test_bump_closed_forms import SCALE, SIZE, SUN, ramp
from test_textures import HALF, uv_plane

from engine.tracer.geometry import bake

SLOPE = 2.0 / (2.0 * HALF)  # dH/dx of the ramp (test_bump_closed_forms)


def displaced_scene(scale: float, object_space: bool, instance=None, **bump):
    row = diffuse(
        displacement_texture=0,
        displacement_scale=scale,
        displacement_object=object_space,
        **bump,
    )
    plane = uv_plane()
    if instance is not None:
        plane = replace(plane, instances=np.asarray(instance, np.float64)[None])
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, SCALE),
        materials(row),
        [plane],
        lights=[sun_light((0.0, 0.0, -1.0), SUN)],
    )
    sc.textures = [ramp()]
    return sc


def lambert(tilt: float) -> float:
    """A sun from straight above on a normal tilted by atan(tilt)."""
    return 0.5 / np.pi * SUN / np.sqrt(1.0 + tilt * tilt)


@pytest.mark.parametrize("object_space", [False, True])
@pytest.mark.parametrize("scale", [0.5, 2.0, -1.0])
def test_a_displacement_tilts_the_normal_as_a_bump_of_its_scale(scale, object_space):
    img, renderer = render(displaced_scene(scale, object_space), settings(SIZE, SIZE))
    np.testing.assert_allclose(img.rgba[..., 0], lambert(scale * SLOPE), rtol=1e-4)
    assert "normal maps: on, 1 material(s)" in renderer.plan.summary()


@pytest.mark.parametrize("object_space, factor", [(True, 3.0), (False, 1.0)])
def test_an_object_scaled_along_the_normal_displaces_farther_in_object_space(object_space, factor):
    """Scaled 3 along z (the plane's normal): the heights reach 3 times as far in object
    space, as far as before in world space; the plane itself looks the same."""
    stretched = np.diag([1.0, 1.0, 3.0, 1.0])
    sc = displaced_scene(0.5, object_space, stretched)
    img, _ = render(sc, settings(SIZE, SIZE))
    np.testing.assert_allclose(img.rgba[..., 0], lambert(0.5 * factor * SLOPE), rtol=1e-4)


def test_the_normal_scale_is_the_instance_matrix_transposed_on_the_face_normal():
    """|M^T n| for a sheared, rotated, non-uniformly scaled instance of the plane."""
    turn = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    linear = turn @ np.array([[2.0, 0.3, 0.0], [0.0, 1.5, 0.4], [0.0, 0.0, 0.5]])
    instance = np.eye(4)
    instance[:3, :3] = linear
    geo = bake(displaced_scene(1.0, True, instance))
    face = np.cross(*(linear @ np.eye(3)[:2].T).T)  # the images of the plane's x and y
    face /= np.linalg.norm(face)
    np.testing.assert_allclose(geo.triangles.normal_scale, np.linalg.norm(linear.T @ face))
    assert bake(displaced_scene(1.0, False, instance)).triangles.normal_scale is None


def test_a_bump_map_starts_from_the_displaced_normal():
    """A Bump of distance 0 on top keeps the displaced normal (it bends from it, not from
    the surface's own normal)."""
    sc = displaced_scene(0.5, False, bump_texture=0, bump_distance=0.0)
    img, _ = render(sc, settings(SIZE, SIZE))
    np.testing.assert_allclose(img.rgba[..., 0], lambert(0.5 * SLOPE), rtol=1e-4)


def test_a_bump_map_on_a_displacement_bends_the_displaced_normal_again():
    """On a plane of normal N0 with a height of in-plane gradient w, the displacement
    (scale s) gives N1 = unit(N0 - s w); the bump (distance b) bends N1 by the same
    gradient in N1's frame: N2 ~ N1 - b w + b (w.N1 / N0.N1) N0, i.e. with L = |N0 - s w|
    and g = |w|, N2 ~ (-(s + b L) g, 0, 1 - s b g^2 L) (Cycles' Bump node on a tilted
    normal, derived from its surface gradient)."""
    s_, b, g = 0.5, 0.25, SLOPE
    sc = displaced_scene(s_, False, bump_texture=0, bump_distance=b)
    img, _ = render(sc, settings(SIZE, SIZE))
    tilted = np.sqrt(1.0 + (s_ * g) ** 2)
    n2 = np.array([-(s_ + b * tilted) * g, 0.0, 1.0 - s_ * b * g * g * tilted])
    want = 0.5 / np.pi * SUN * n2[2] / np.linalg.norm(n2)
    np.testing.assert_allclose(img.rgba[..., 0], want, rtol=1e-4)
