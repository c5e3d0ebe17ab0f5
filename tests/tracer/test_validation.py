"""Scene validation: broken input is counted, reported and cleaned, or refused with SceneError.

Each clean-up is checked twice: the report's counts and messages, and the image,
which must equal (bit for bit) the render of the same scene cleaned by hand.
"""

from __future__ import annotations

import numpy as np
import pytest
import scenes
from scenes import diffuse, look_at, materials, perspective_camera, point_light, render, settings

from engine.tracer.errors import SceneError
from engine.tracer.scene import Camera, Materials, Mesh, default_material

CAMERA = perspective_camera(look_at((0.4, -3.0, 2.5), (0.0, 0.0, 0.0)), 35.0)
LIGHTS = [point_light((0.5, -0.5, 2.0), 60.0)]
ROWS = [diffuse((0.6, 0.2, 0.2), ks=(0.2, 0.2, 0.2)), diffuse((0.2, 0.6, 0.2))]
UP = (0.0, 0.0, 1.0)


def grid():
    g = scenes.grid_plane(-2, -2, 2, 2, cells=2)
    g.material_ids = np.array([0, 1, 0, 1, 1, 0, 1, 0], np.int32)
    return g


def broken_mesh():
    """The grid plus one broken triangle of each kind (extra vertices appended)."""
    g = grid()
    n = g.vertices.shape[0]
    extra = np.array([[np.nan, 0, 0], [0, np.inf, 0], 0.5 * (g.vertices[0] + g.vertices[1])])
    bad = np.array(
        [
            [0, 1, n],  # NaN vertex
            [n + 1, 2, 3],  # Inf vertex
            [0, 0, 4],  # repeated index
            [0, 1, n + 2],  # zero area (collinear)
            [0, 4, 99],  # vertex index out of range
        ],
        np.int32,
    )
    tris = np.concatenate([g.triangles, bad])
    mats = np.concatenate([g.material_ids, np.zeros(len(bad), np.int32)])
    mats[3] = 7  # a kept triangle with a material index out of range
    normals = np.broadcast_to(UP, (len(tris), 3, 3)).copy()
    normals[5, 0] = 0.0  # zero-length corner normal on a kept triangle
    normals[5, 2] = np.nan  # and a non-finite one
    return Mesh(np.concatenate([g.vertices, extra]), tris, mats, normals, name="broken")


def cleaned_by_hand():
    """What the report says was done: bad triangles gone, default material, face normals."""
    g = grid()
    g.material_ids[3] = len(ROWS)  # the default material, appended below
    g.corner_normals = np.broadcast_to(UP, (8, 3, 3)).copy()
    g.name = "broken"
    return g, Materials.from_rows([*ROWS, default_material()])


def test_broken_triangles_are_counted_reported_and_dropped():
    _, r = render(
        scenes.scene(CAMERA, materials(*ROWS), [broken_mesh()], lights=LIGHTS), settings()
    )
    report = r.validation
    assert report.counts == {
        "bad_index": 1,
        "non_finite": 2,
        "repeated_index": 1,
        "zero_area": 1,
        "bad_material": 1,
        "bad_normal": 2,
    }
    assert len(report.messages) == 6
    for key, count in report.counts.items():
        assert any(f"'broken': {count} " in m for m in report.messages), key


def test_broken_mesh_renders_exactly_like_the_cleaned_mesh():
    st = settings(24, 20, samples=2)
    got, _ = render(scenes.scene(CAMERA, materials(*ROWS), [broken_mesh()], lights=LIGHTS), st)
    mesh, mats = cleaned_by_hand()
    want, r = render(scenes.scene(CAMERA, mats, [mesh], lights=LIGHTS), st)
    assert r.validation.counts == {}
    assert np.isfinite(got.rgba).all()
    assert np.array_equal(got.rgba, want.rgba)
    assert np.array_equal(got.depth, want.depth)
    assert np.array_equal(got.normal, want.normal)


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


@pytest.mark.parametrize("clip_start,clip_end", [(1.0, 1.0), (1.0, 0.5), (0.1, -1.0)])
def test_camera_with_clip_end_not_beyond_clip_start_raises_scene_error(clip_start, clip_end):
    cam = Camera(CAMERA.matrix, clip_start=clip_start, clip_end=clip_end)
    with pytest.raises(SceneError, match="clip"):
        render(scenes.scene(cam, materials(*ROWS), [grid()]), settings(4, 4))
