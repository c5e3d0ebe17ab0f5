"""Scene validation: broken input is counted, reported and cleaned, or refused with SceneError.

Each clean-up is checked twice: the report's counts and messages, and the image,
which must equal (bit for bit) the render of the same scene cleaned by hand.
Broken meshes are covered by tests/numerics/test_bad_geometry.py (issue 4, case 10).
"""

from __future__ import annotations

import numpy as np
import pytest
import scenes
from scenes import diffuse, look_at, materials, perspective_camera, point_light, render, settings

from engine.tracer.errors import SceneError
from engine.tracer.scene import Camera, Materials, default_material

CAMERA = perspective_camera(look_at((0.4, -3.0, 2.5), (0.0, 0.0, 0.0)), 35.0)
LIGHTS = [point_light((0.5, -0.5, 2.0), 60.0)]
ROWS = [diffuse((0.6, 0.2, 0.2), ks=(0.2, 0.2, 0.2)), diffuse((0.2, 0.6, 0.2))]


def grid():
    g = scenes.grid_plane(-2, -2, 2, 2, cells=2)
    g.material_ids = np.array([0, 1, 0, 1, 1, 0, 1, 0], np.int32)
    return g


def test_bad_spheres_are_counted_dropped_and_bad_material_falls_back():
    sph = scenes.spheres(
        [(0, 0, 0.5), (1, 0, 0.5), (-1, 0, 0.5), (0, 1, 0.5), (np.nan, 0, 0), (0.8, 0.8, 0.3)],
        [0.5, 0.0, -1.0, np.nan, 1.0, 0.3],
        [0, 1, 1, 1, 1, 5],
    )
    st = settings(24, 20)
    got, r = render(scenes.scene(CAMERA, materials(*ROWS), [grid()], sph, LIGHTS), st)
    assert r.validation.counts == {"bad_sphere": 4, "bad_material": 1}
    assert len(r.validation.messages) == 2
    clean = scenes.spheres([(0, 0, 0.5), (0.8, 0.8, 0.3)], [0.5, 0.3], [0, 2])
    mats = Materials.from_rows([*ROWS, default_material()])
    want, r2 = render(scenes.scene(CAMERA, mats, [grid()], clean, LIGHTS), st)
    assert r2.validation.counts == {}
    assert np.array_equal(got.rgba, want.rgba)


@pytest.mark.parametrize("empty", ["no vertices", "no instances"])
def test_a_mesh_without_vertices_or_instances_renders_as_if_absent(empty):
    st = settings(24, 20)
    want, _ = render(scenes.scene(CAMERA, materials(*ROWS), [grid()], None, LIGHTS), st)
    broken = grid()
    if empty == "no vertices":
        broken.vertices = np.zeros((0, 3))
    else:
        broken.instances = np.zeros((0, 4, 4))
    got, r = render(scenes.scene(CAMERA, materials(*ROWS), [grid(), broken], None, LIGHTS), st)
    assert np.isfinite(got.rgba).all()
    assert np.array_equal(got.rgba, want.rgba)
    expected = {"no vertices": {"bad_index": 8}, "no instances": {}}
    assert r.validation.counts == expected[empty]


@pytest.mark.parametrize("clip_start,clip_end", [(1.0, 1.0), (1.0, 0.5), (0.1, -1.0)])
def test_camera_with_clip_end_not_beyond_clip_start_raises_scene_error(clip_start, clip_end):
    cam = Camera(CAMERA.matrix, clip_start=clip_start, clip_end=clip_end)
    with pytest.raises(SceneError, match="clip"):
        render(scenes.scene(cam, materials(*ROWS), [grid()]), settings(4, 4))
