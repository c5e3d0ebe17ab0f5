"""The camera's starting medium is found from the scene when it is not given."""

import dataclasses

import numpy as np
import pytest
import scenes
from scenes import box_mesh, emissive, glass, grid_plane, look_at, materials, render, settings

from engine.tracer.scene import Camera, FresnelMode


def camera_in_glass(medium_ior, analytic: bool):
    """The camera inside a glass block (mesh or sphere) looking at an air bubble and the sky.

    The bubble (index 1) bends light only when seen from inside the glass: with the
    camera wrongly in air it would be index-matched and invisible.
    """
    cam = Camera(look_at((0, 0, 0), (0, 0, 1), up=(0, 1, 0)), lens_mm=20.0, medium_ior=medium_ior)
    mats = materials(glass(1.5, FresnelMode.EXACT), emissive((1.0, 1.0, 1.0)), glass(1.0, 1))
    sky = grid_plane(-1000, -1000, 1000, 1000, 30.0, cells=8, material=1)
    bubble = ((0.0, 0.0, 5.0), 1.5, 2)
    if analytic:
        sph = scenes.spheres([(0, 0, 0), bubble[0]], [20.0, bubble[1]], [0, bubble[2]])
        return scenes.scene(cam, mats, [sky], sph=sph)
    block = box_mesh((-20, -20, -20), (20, 20, 20), material=0)
    sph = scenes.spheres([bubble[0]], [bubble[1]], [bubble[2]])
    return scenes.scene(cam, mats, [block, sky], sph=sph)


@pytest.mark.parametrize("analytic", [False, True], ids=["glass_box_mesh", "glass_sphere"])
def test_camera_inside_glass_is_detected_and_renders_as_if_given(analytic):
    st = settings(24, 24, max_depth=2)
    detected, renderer = render(camera_in_glass(None, analytic), st)
    given, _ = render(camera_in_glass(1.5, analytic), st)
    in_air, _ = render(camera_in_glass(1.0, analytic), st)
    assert renderer.camera_medium == 1.5
    np.testing.assert_array_equal(detected.rgba, given.rgba)
    assert np.abs(detected.rgba - in_air.rgba).max() > 0.05


def test_camera_outside_glass_starts_in_air():
    sc = camera_in_glass(None, analytic=True)
    outside = dataclasses.replace(sc.camera, matrix=look_at((0, 0, -50), (0, 0, 1), up=(0, 1, 0)))
    _, renderer = render(dataclasses.replace(sc, camera=outside), settings(8, 8))
    assert renderer.camera_medium == 1.0
