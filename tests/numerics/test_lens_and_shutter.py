"""Depth of field and motion blur far from the origin and at the lens's extremes.

Lens rays start off the camera's centre (by up to the aperture radius) and each
shutter instant is re-centred on its own camera, so the showcase scene with a
wide aperture, moving spheres and a moving camera must render the same image 1e3
and 1e5 units from the world origin, camera included, as at the origin; and lens settings at
their limits (a needle-thin or huge aperture, focus at the near clip or very far,
an extreme anamorphic ratio) must stay finite.
"""

from __future__ import annotations

import dataclasses
import functools

import pytest
import scenes
from numerics_support import fraction_within, render_checked

from engine.tracer.scene import DepthOfField, Projection

SAME_IMAGE_FRACTION = 0.999  # pixels within one 8-bit step of the render at the origin


def shutter(offset: float, dof: DepthOfField | None) -> list:
    """Four instants of the showcase scene at ``offset``: its analytic spheres move by 0.1
    and the camera by 0.03 per instant, seen through ``dof``."""
    instants = []
    for k in range(4):
        sc = scenes.showcase_scene(offset=(offset, 0.3 * offset, -0.2 * offset))
        sc.spheres = dataclasses.replace(
            sc.spheres, centers=sc.spheres.centers + [0.1 * k, 0.0, 0.0]
        )
        matrix = sc.camera.matrix.copy()
        matrix[:3, 3] += [0.0, 0.03 * k, 0.0]
        sc.camera = dataclasses.replace(sc.camera, matrix=matrix, depth_of_field=dof)
        instants.append(sc)
    return instants


WIDE = DepthOfField(radius=0.08, focus_distance=5.0, blades=6, rotation=0.2)


@functools.cache
def at_origin():
    return render_checked(shutter(0.0, WIDE), scenes.settings(48, 36, samples=8))[0]


def test_the_lens_and_the_shutter_show_in_the_image():
    """The far-from-origin comparison below is only worth something if both effects show."""
    st = scenes.settings(48, 36, samples=8)
    pinhole = render_checked(shutter(0.0, None), st)[0]
    still = render_checked(shutter(0.0, WIDE)[:1], st)[0]
    assert fraction_within(at_origin().rgba, pinhole.rgba) < 0.9
    assert fraction_within(at_origin().rgba, still.rgba) < 0.9


@pytest.mark.parametrize("offset", [1e3, 1e5])
def test_lens_and_shutter_render_the_same_image_far_from_the_origin(offset):
    image, _ = render_checked(shutter(offset, WIDE), scenes.settings(48, 36, samples=8))
    assert fraction_within(image.rgba, at_origin().rgba) >= SAME_IMAGE_FRACTION


@pytest.mark.parametrize(
    "dof",
    [
        DepthOfField(radius=1e-9, focus_distance=5.0),
        DepthOfField(radius=50.0, focus_distance=5.0),  # wider than the scene
        DepthOfField(radius=0.1, focus_distance=0.1),  # at the near clip
        DepthOfField(radius=0.1, focus_distance=1e12),
        DepthOfField(radius=0.1, focus_distance=5.0, blades=3, ratio=1e-3),
        DepthOfField(radius=0.1, focus_distance=5.0, blades=64, ratio=1e3),
    ],
    ids=["needle", "huge", "near-clip focus", "far focus", "squeezed", "stretched"],
)
@pytest.mark.parametrize("projection", [Projection.PERSPECTIVE, Projection.ORTHOGRAPHIC])
def test_lens_settings_at_their_limits_render_finite_images(dof, projection):
    sc = scenes.showcase_scene()
    camera = sc.camera
    if projection == Projection.ORTHOGRAPHIC:
        camera = scenes.ortho_camera(camera.matrix, 8.0)
    sc.camera = dataclasses.replace(camera, depth_of_field=dof)
    image, _ = render_checked(sc, scenes.settings(24, 18, samples=4))
    assert (image.rgba[..., 3] > 0).any()  # something is seen
