"""Issue 4, case 10 through Blender: bad mesh data built with bpy is counted, reported, cleaned.

A Blender mesh made with ``mesh.from_pydata`` holds a good part (a 4x4-cell floor
and a pyramid on it) and broken faces on vertices of their own: two collinear
triangles, a zero-area one (two distinct vertices at one position), one with a
repeated vertex index (Blender keeps it), and two whose vertex is set to NaN
(through ``mesh.vertices[i].co``) or Inf (through ``foreach_set``: assigning
``co`` clamps an infinity to the float maximum, which is finite). Rendered with the Whitted engine through
``bpy.ops.render.render``, the engine must report each kind's count to the user
(``engine.report`` INFO lines, which Blender prints as ``Info: Whitted: ...``),
and the image read back from the EXR must hold no NaN/Inf and equal bit for bit
(0 differing pixels) the render of a mesh with only the good faces.
"""

from __future__ import annotations

import math
import re

import blender_support as bs
import bpy
import numpy as np
import pytest

SIZE = 32
DIFFERING_PIXELS = 0

FLOOR = [(x, y, 0.0) for y in np.linspace(-1.5, 1.5, 5) for x in np.linspace(-1.5, 1.5, 5)]
APEX = [(-0.3, -0.4, 0.8)]
GOOD_VERTICES = FLOOR + APEX
FLOOR_FACES = [
    face
    for j in range(4)
    for i in range(4)
    for face in (
        (5 * j + i, 5 * j + i + 1, 5 * (j + 1) + i + 1),
        (5 * j + i, 5 * (j + 1) + i + 1, 5 * (j + 1) + i),
    )
]
PYRAMID_FACES = [(6, 7, 25), (7, 12, 25), (12, 11, 25), (11, 6, 25)]  # on cell (1, 1)
GOOD_FACES = FLOOR_FACES + PYRAMID_FACES

N = len(GOOD_VERTICES)
BAD_VERTICES = [
    (-1.0, 0.7, 0.2), (0.0, 0.7, 0.2), (1.2, 0.7, 0.2),  # collinear along x
    (0.9, -0.9, 0.1), (0.9, -0.9, 0.5), (0.9, -0.9, 0.9),  # collinear along z
    (0.5, 0.5, 0.3), (0.5, 0.5, 0.3), (-0.5, 0.9, 0.3),  # two vertices at one position
    (-0.6, -0.6, 0.4), (0.4, -0.6, 0.4),  # repeated index
    (0.0, 0.0, 0.0), (-0.8, 0.2, 0.3), (-0.2, 0.8, 0.3),  # becomes NaN
    (0.0, 0.0, 0.0), (0.6, 0.2, 0.3), (0.2, 0.8, 0.3),  # becomes Inf
]  # fmt: skip
BAD_FACES = [
    (N, N + 1, N + 2),
    (N + 3, N + 4, N + 5),
    (N + 6, N + 7, N + 8),
    (N + 9, N + 9, N + 10),
    (N + 11, N + 12, N + 13),
    (N + 14, N + 15, N + 16),
]
NAN_VERTEX, INF_VERTEX = N + 11, N + 14
# What the engine must tell the user, per kind (the NaN and the Inf face share one line).
REPORTED = {
    "zero_area": (3, r"mesh 'broken': (\d+) zero-area triangles dropped"),
    "repeated_index": (1, r"mesh 'broken': (\d+) triangles with a repeated vertex dropped"),
    "non_finite": (2, r"mesh 'broken': (\d+) triangles with NaN/Inf vertices dropped"),
}


@pytest.fixture(scope="module")
def addon():
    """The repository registered as the add-on ``whitted`` (as tests/blender/conftest.py does)."""
    return bs.load_addon()


def mesh_object(scene, name: str, vertices: list, faces: list) -> bpy.types.Object:
    """A flat-shaded mesh object from vertices and triangles, with the scene's one material."""
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(vertices, [], faces)
    mesh.polygons.foreach_set("use_smooth", [False] * len(mesh.polygons))
    mesh.materials.append(bpy.data.materials["grey"])
    obj = bpy.data.objects.new(name, mesh)
    scene.collection.objects.link(obj)
    return obj


def build_scene() -> tuple[bpy.types.Scene, bpy.types.Object, bpy.types.Object]:
    """The broken and the clean mesh objects in a lit 32x32 scene, both visible."""
    scene = bs.new_scene(size=(SIZE, SIZE))
    cam = bs.add_camera(scene, location=(0.4, -2.5, 3.5), type="ORTHO", ortho_scale=3.6)
    bs.look_at(cam, (0.0, 0.0, 0.2))
    bs.add_light(scene, "POINT", (1.0, -0.8, 2.5), energy=200.0, shadow_soft_size=0.0)
    bs.principled("grey", Base_Color=(0.6, 0.5, 0.4, 1), Roughness=1.0, Specular_IOR_Level=0.0)
    scene.whitted.samples = 1
    broken = mesh_object(scene, "broken", GOOD_VERTICES + BAD_VERTICES, GOOD_FACES + BAD_FACES)
    vertices = broken.data.vertices
    vertices[NAN_VERTEX].co = (math.nan, 0.1, 0.3)
    co = np.empty(3 * len(vertices), np.float32)
    vertices.foreach_get("co", co)
    co[3 * INF_VERTEX + 1] = np.inf
    vertices.foreach_set("co", co)
    broken.data.update()
    clean = mesh_object(scene, "clean", GOOD_VERTICES, GOOD_FACES)
    return scene, broken, clean


def test_blender_mesh_with_bad_faces_reports_each_kind_and_renders_like_the_clean_mesh(
    addon, tmp_path, capfd
):
    scene, broken, clean = build_scene()
    loop_triangles = [tuple(t.vertices) for t in broken.data.loop_triangles]
    assert loop_triangles[len(GOOD_FACES) :] == BAD_FACES, "Blender changed the broken faces"
    assert math.isnan(broken.data.vertices[NAN_VERTEX].co.x)
    assert math.isinf(broken.data.vertices[INF_VERTEX].co.y)

    clean.hide_render = True
    capfd.readouterr()
    got = bs.render(scene, tmp_path / "broken.exr")["rgba"]
    said = capfd.readouterr()
    text = said.out + said.err
    for key, (count, pattern) in REPORTED.items():
        found = [int(n) for n in re.findall("Whitted: " + pattern, text)]
        assert found == [count], f"{key}: expected one report of {count}, got {found}"

    broken.hide_render, clean.hide_render = True, False
    want = bs.render(scene, tmp_path / "clean.exr")["rgba"]
    said = capfd.readouterr()
    assert "dropped" not in said.out + said.err, "the clean mesh reported a clean-up"

    for image in (got, want):
        assert np.isfinite(image).all(), "NaN/Inf pixel"
    assert want[..., :3].max() > 0.0 and want[..., :3].min() < want[..., :3].max()
    differ = int((got != want).any(axis=2).sum())
    assert differ == DIFFERING_PIXELS, f"{differ} of {SIZE * SIZE} pixels differ"
