"""Issue 4, case 10 (tracer side): bad geometry is counted, reported, and cleaned.

A smooth-shaded sphere resting on a plane, one mesh, gets broken triangles mixed
in among its good ones: collinear triangles, zero-area ones (two distinct indices
at one position, or a sliver whose third vertex differs from the line by less
than float32 can hold), repeated indices, NaN and +-Inf vertices, and indices out
of range. Each kind alone, then all of them together (with out-of-range material
indices and broken corner normals as well), must be counted exactly in
``Renderer(...).validation`` with one message per kind, and the image, depth and
normal passes must equal bit for bit (0 differing pixels) the render of the mesh
cleaned by hand as the report says. Bad triangles sit between good ones, so a
shifted triangle -> material or corner-normal mapping would change the image.

The report counts triangles, not vertices, and files collinear and zero-area
triangles under one key ("zero_area"): both are triangles Embree can never hit.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
import scenes
from numerics_support import render_checked
from scenes import diffuse, grid_plane, look_at, materials, mirror, point_light, settings

from engine.tracer.renderer import Image, Renderer
from engine.tracer.scene import AreaShape, Mesh, default_material

NAME = "broken"
ROWS = [diffuse((0.6, 0.2, 0.2), ks=(0.2, 0.2, 0.2)), diffuse((0.2, 0.6, 0.2)), mirror((0.6,) * 3)]
CAMERA = scenes.perspective_camera(look_at((0.5, -3.0, 2.5), (0.0, 0.0, 0.3)), 35.0)
LIGHTS = [
    point_light((0.5, -0.5, 2.0), 60.0),
    scenes.area_light((-1.0, 0.5, 2.0), (0.2, 0.0, -1.0), 40.0, AreaShape.SQUARE, 0.4),
]
UP = np.array([0.0, 0.0, 1.0])
SPHERE_CENTRE, SPHERE_RADIUS = np.array([0.3, 0.2, 0.6]), 0.6
DIFFERING_PIXELS = 0  # the broken mesh must render exactly like the cleaned one


def good_mesh() -> Mesh:
    """A 4x4-cell plane (normals up) and a 16x8 smooth UV sphere, materials cycling over ROWS."""
    plane = grid_plane(-2, -2, 2, 2, cells=4)
    sphere = scenes.uv_sphere_mesh(SPHERE_CENTRE, SPHERE_RADIUS, n_lon=16, n_lat=8)
    n_plane = plane.vertices.shape[0]
    vertices = np.concatenate([plane.vertices, sphere.vertices])
    triangles = np.concatenate([plane.triangles, sphere.triangles + n_plane]).astype(np.int32)
    normals = np.concatenate(
        [
            np.broadcast_to(UP, (plane.triangles.shape[0], 3, 3)),
            (sphere.vertices[sphere.triangles] - SPHERE_CENTRE) / SPHERE_RADIUS,
        ]
    )
    material_ids = (np.arange(triangles.shape[0]) % len(ROWS)).astype(np.int32)
    return Mesh(vertices, triangles, material_ids, normals, name=NAME)


def bad_triangles(kind: str, first_new: int) -> tuple[np.ndarray, np.ndarray]:
    """Extra vertices and broken triangles of one kind (new vertices start at ``first_new``).

    The camera sits at (0.5, -3, 2.5): the collinear triangles run parallel to an
    axis and the sliver's 1e-12 step vanishes from its camera-relative y = 4 in
    float32, so all are exactly degenerate as Embree sees them.
    """
    n = first_new
    if kind == "collinear":
        extra = [(-1.0, 0.5, 0.0), (0.0, 0.5, 0.0), (1.5, 0.5, 0.0)]
        extra += [(0.1, -0.2, 0.0), (0.1, -0.2, 0.7), (0.1, -0.2, 1.3)]
        tris = [(n, n + 1, n + 2), (n + 3, n + 5, n + 4)]
    elif kind == "coincident":  # two distinct vertices at one position
        extra = [(1.0, 1.0, 0.0), (1.0, 1.0, 0.0), (-1.0, 1.5, 0.0)]
        tris = [(n, n + 1, n + 2)]
    elif kind == "float32_sliver":
        extra = [(0.0, 1.0, 0.0), (1.0, 1.0, 0.0), (0.5, 1.0 + 1e-12, 0.0)]
        tris = [(n, n + 1, n + 2)]
    elif kind == "repeated_index":
        extra = []
        tris = [(0, 0, 6), (3, 7, 7), (12, 5, 12)]
    elif kind == "nan_vertex":
        extra = [(np.nan, 0.0, 0.0), (0.2, 0.1, np.nan)]
        tris = [(0, 1, n), (n + 1, 2, 8)]
    elif kind == "inf_vertex":
        extra = [(np.inf, 0.0, 0.0), (0.0, -np.inf, 0.0), (0.3, 0.3, np.inf)]
        tris = [(n, 1, 6), (2, n + 1, 7), (3, 9, n + 2)]
    elif kind == "index_out_of_range":
        extra = []
        tris = [(0, 1, 99999), (-1, 2, 3)]
    else:
        raise ValueError(kind)
    return np.array(extra, np.float64).reshape(-1, 3), np.array(tris, np.int64).reshape(-1, 3)


KINDS = {  # kind -> report key and count
    "collinear": ("zero_area", 2),
    "coincident": ("zero_area", 1),
    "float32_sliver": ("zero_area", 1),
    "repeated_index": ("repeated_index", 3),
    "nan_vertex": ("non_finite", 2),
    "inf_vertex": ("non_finite", 3),
    "index_out_of_range": ("bad_index", 2),
}


def broken(good: Mesh, kinds: list[str]) -> tuple[Mesh, np.ndarray]:
    """``good`` with the broken triangles of ``kinds`` spread among its triangles.

    Returns the mesh and, per triangle, the row of ``good`` it came from (-1 for broken ones).
    """
    vertices = [good.vertices]
    bad = []
    first_new = good.vertices.shape[0]
    for kind in kinds:
        extra, tris = bad_triangles(kind, first_new)
        vertices.append(extra)
        first_new += extra.shape[0]
        bad.append(tris)
    bad_tris = np.concatenate(bad)
    m = good.triangles.shape[0]
    # Broken triangle i goes before good triangle at_good[i]: first, spread out, last.
    at_good = np.linspace(0, m, bad_tris.shape[0]).round().astype(np.int64)
    source = np.insert(np.arange(m), at_good, -1)
    is_bad = source < 0
    triangles = np.empty((source.size, 3), np.int64)
    triangles[~is_bad] = good.triangles
    triangles[is_bad] = bad_tris
    material_ids = np.where(is_bad, 1, good.material_ids[np.maximum(source, 0)]).astype(np.int32)
    normals = np.where(
        is_bad[:, None, None], UP, good.corner_normals[np.maximum(source, 0)]
    ).astype(np.float64)
    mesh = Mesh(
        np.concatenate(vertices), triangles.astype(np.int32), material_ids, normals, name=NAME
    )
    return mesh, source


def render(mesh: Mesh, rows: list[dict]) -> tuple[Image, Renderer]:
    sc = scenes.scene(CAMERA, materials(*rows), [mesh], lights=LIGHTS)
    return render_checked(sc, settings(40, 30, samples=2, shadow_samples=4))


@functools.cache
def clean_render() -> Image:
    image, renderer = render(good_mesh(), ROWS)
    assert renderer.validation.counts == {}
    return image


def assert_same_image(got: Image, want: Image) -> None:
    """Bit-identical colour, depth and normal passes (counts differing pixels in the message)."""
    for name in ("rgba", "depth", "normal"):
        a, b = getattr(got, name), getattr(want, name)
        differ = a != b
        if differ.ndim == 3:
            differ = differ.any(axis=2)
        assert int(differ.sum()) == DIFFERING_PIXELS, f"{differ.sum()} pixels of {name} differ"


@pytest.mark.parametrize("kind", KINDS)
def test_each_kind_of_broken_triangle_is_counted_once_and_the_image_equals_the_clean_mesh(kind):
    key, count = KINDS[kind]
    mesh, _ = broken(good_mesh(), [kind])
    image, renderer = render(mesh, ROWS)
    report = renderer.validation
    assert report.counts == {key: count}
    assert len(report.messages) == 1
    assert f"mesh '{NAME}': {count} " in report.messages[0]
    assert_same_image(image, clean_render())


def test_all_broken_input_at_once_is_counted_per_kind_and_renders_like_the_hand_cleaned_mesh():
    good = good_mesh()
    mesh, source = broken(good, list(KINDS))
    # Kept triangles with a broken material index or broken corner normals (plane triangles).
    rows_of = {int(s): i for i, s in enumerate(source) if s >= 0}
    mesh.material_ids[rows_of[4]] = 7
    mesh.material_ids[rows_of[130]] = -1
    mesh.corner_normals[rows_of[2], 0] = 0.0  # zero length
    mesh.corner_normals[rows_of[2], 2] = np.nan
    mesh.corner_normals[rows_of[9], 1] = (np.inf, 0.0, 1.0)
    image, renderer = render(mesh, ROWS)
    want_counts: dict[str, int] = {}
    for key, count in KINDS.values():
        want_counts[key] = want_counts.get(key, 0) + count
    want_counts.update(bad_material=2, bad_normal=3)
    report = renderer.validation
    assert report.counts == want_counts
    assert len(report.messages) == len(want_counts)
    for (key, count), message in zip(report.counts.items(), report.messages, strict=True):
        assert f"mesh '{NAME}': {count} " in message, key
    # What the report says was done: default material, face normals (up, on the plane).
    good.material_ids[[4, 130]] = len(ROWS)
    good.corner_normals[[2, 9]] = UP
    want, clean = render(good, [*ROWS, default_material()])
    assert clean.validation.counts == {}
    assert_same_image(image, want)
