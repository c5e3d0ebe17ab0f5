"""True displacement (Displacement Only, Displacement and Bump) against closed forms: each
vertex moves along its normal by (height - midlevel) x scale, taken at the first corner of a
displacing triangle that meets it, and normals follow as Cycles recomputes them
(tests/blender/test_true_displacement_parity.py compares with Cycles renders)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import scenes
from scenes import diffuse, grid_plane, materials, ortho_down, render, settings, sun_light
from test_bump_closed_forms import ramp

from engine.tracer.displace import displaced_mesh
from engine.tracer.scene import DisplacementMethod

HALF, CELLS = 3.0, 8  # a grid over [-3, 3]^2 with UV (0, 0) .. (1, 1)
TRUE, BOTH, BUMP = DisplacementMethod.TRUE, DisplacementMethod.BOTH, DisplacementMethod.BUMP


def ramp_height(u: np.ndarray) -> np.ndarray:
    """The ramp's value at u: 0 up to the first texel centre, 1 after the second, linear
    between (Linear interpolation, Extend)."""
    return np.clip(2.0 * u - 0.5, 0.0, 1.0)


def uv_grid(smooth: bool = False, material=0):
    mesh = grid_plane(-HALF, -HALF, HALF, HALF, cells=CELLS, material=material)
    uv = (mesh.vertices[:, :2] + HALF) / (2.0 * HALF)
    mesh = replace(mesh, corner_uvs=uv[mesh.triangles])
    if smooth:
        mesh = replace(mesh, corner_normals=np.tile([0.0, 0.0, 1.0], (len(mesh.triangles), 3, 1)))
    return mesh


def displacing(method=TRUE, scale=0.5, midlevel=0.25, object_space=True) -> dict:
    return diffuse(
        displacement_texture=0,
        displacement_scale=scale,
        displacement_midlevel=midlevel,
        displacement_object=object_space,
        displacement_method=int(method),
    )


def moved(mesh, *rows):
    return displaced_mesh(mesh, materials(*rows), [ramp()])


@pytest.mark.parametrize("method", [TRUE, BOTH])
def test_vertices_rise_along_the_normal_by_height_minus_midlevel_times_scale(method):
    mesh = uv_grid()
    out, before = moved(mesh, displacing(method, 0.5, 0.25))
    u = (mesh.vertices[:, 0] + HALF) / (2.0 * HALF)
    np.testing.assert_allclose(out.vertices[:, 2], (ramp_height(u) - 0.25) * 0.5, atol=1e-12)
    np.testing.assert_array_equal(out.vertices[:, :2], mesh.vertices[:, :2])
    np.testing.assert_array_equal(before, mesh.vertices)


def test_bump_only_leaves_the_mesh_as_it_is():
    mesh = uv_grid()
    out, before = moved(mesh, displacing(BUMP))
    assert out is mesh and before is None


@pytest.mark.parametrize("object_space, world_rise", [(True, 2.0), (False, 1.0)])
def test_an_instance_stretched_along_the_normal_carries_object_space_heights(
    object_space, world_rise
):
    """Scaled 2 along z: an object-space displacement rises twice as far in the world, a
    world-space one as far as its value (half as far in object space)."""
    mesh = replace(uv_grid(), instances=np.diag([1.0, 1.0, 2.0, 1.0])[None])
    out, _ = moved(mesh, displacing(TRUE, 0.5, 0.0, object_space))
    u = (mesh.vertices[:, 0] + HALF) / (2.0 * HALF)
    world_z = 2.0 * out.vertices[:, 2]
    np.testing.assert_allclose(world_z, world_rise * ramp_height(u) * 0.5, atol=1e-12)


def test_displacement_only_recomputes_smooth_normals_from_the_displaced_faces():
    """Each corner of a smooth triangle: the normalised sum of the unit normals of the
    displaced triangles at its vertex (summed here triangle by triangle)."""
    out, _ = moved(uv_grid(smooth=True), displacing(TRUE))
    sums = np.zeros_like(out.vertices)
    for tri in out.triangles:
        a, b, c = out.vertices[tri]
        n = np.cross(b - a, c - a)
        sums[tri] += n / np.linalg.norm(n)
    want = sums / np.linalg.norm(sums, axis=1, keepdims=True)
    np.testing.assert_allclose(out.corner_normals, want[out.triangles], atol=1e-12)


def test_displacement_and_bump_keeps_the_normals_from_before_flat_or_smooth():
    for mesh in (uv_grid(smooth=True), uv_grid()):
        out, _ = moved(mesh, displacing(BOTH))
        np.testing.assert_allclose(out.corner_normals, np.tile([0.0, 0.0, 1.0], (128, 3, 1)))


def test_flat_triangles_of_displacement_only_keep_their_face_normals():
    out, _ = moved(uv_grid(), displacing(TRUE))
    assert out.corner_normals is None  # the baked faces give the normals
    split = replace(uv_grid(smooth=True), smooth=np.zeros(128, bool), split_normals=True)
    out, _ = moved(split, displacing(TRUE))
    corners = out.vertices[out.triangles]
    face = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    face /= np.linalg.norm(face, axis=1, keepdims=True)
    np.testing.assert_allclose(out.corner_normals, np.repeat(face[:, None], 3, axis=1))


def test_each_vertex_takes_the_first_displacing_triangle_that_meets_it():
    """Triangles of two displacing materials (scales 1 and 3) and one that does not: a
    shared vertex rises by the first displacing triangle's scale, in triangle order."""
    mesh = uv_grid()
    order = np.arange(len(mesh.triangles))
    material = np.where(order % 3 == 0, 2, np.where(order % 3 == 1, 0, 1)).astype(np.int32)
    mesh = replace(mesh, material_ids=material)
    rows = (displacing(TRUE, 1.0, 0.0), displacing(TRUE, 3.0, 0.0), diffuse())
    out, _ = moved(mesh, *rows)
    u = (mesh.vertices[:, 0] + HALF) / (2.0 * HALF)
    scale = np.zeros(len(mesh.vertices))
    seen = np.zeros(len(mesh.vertices), bool)
    for tri, row in zip(mesh.triangles, material, strict=True):
        if row == 2:
            continue
        for vertex in tri:
            if not seen[vertex]:
                seen[vertex], scale[vertex] = True, (1.0, 3.0)[row]
    np.testing.assert_allclose(out.vertices[:, 2], ramp_height(u) * scale, atol=1e-12)


def test_a_displaced_plane_is_seen_at_its_new_height_without_bending_its_normals():
    """From straight above, the depth is the camera's height less the surface's, which
    the grid follows exactly where the ramp is linear; moving vertices bends no normal,
    so the plan keeps normal maps off."""
    size = 24
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, 2.0 * HALF),
        materials(displacing(TRUE, 0.5, 0.0)),
        [uv_grid()],
        lights=[sun_light((0.0, 0.0, -1.0), 2.0)],
    )
    sc.textures = [ramp()]
    img, renderer = render(sc, settings(size, size))
    x = -HALF + (np.arange(size) + 0.5) * 2.0 * HALF / size
    u = (x + HALF) / (2.0 * HALF)
    linear = (u > 0.3) & (u < 0.7)
    want = 5.0 - 0.5 * ramp_height(u[linear])
    np.testing.assert_allclose(
        img.depth[:, linear], np.broadcast_to(want, (size, linear.sum())), rtol=1e-6
    )
    assert "normal maps: off" in renderer.plan.summary()


def _vertex_sums(mesh_vertices, triangles) -> np.ndarray:
    """Per vertex the normalised sum of the unit normals of the triangles at it (a loop)."""
    sums = np.zeros_like(mesh_vertices)
    for tri in triangles:
        a, b, c = mesh_vertices[tri]
        n = np.cross(b - a, c - a)
        sums[tri] += n / np.linalg.norm(n)
    return sums / np.linalg.norm(sums, axis=1, keepdims=True)


@pytest.mark.parametrize("method", [TRUE, BOTH])
def test_split_normals_move_by_the_change_of_their_vertex_normals(method):
    """Custom (split) corner normals, each tilted its own way: after the move each smooth
    corner is unit(its normal + the change of its vertex's normal), Cycles' way of keeping
    sharp edges and custom normals, for either moving method."""
    mesh = uv_grid(smooth=True)
    rng = np.random.default_rng(7)
    tilted = np.array([0.0, 0.0, 1.0]) + 0.2 * rng.standard_normal((128, 3, 3))
    tilted /= np.linalg.norm(tilted, axis=2, keepdims=True)
    mesh = replace(mesh, corner_normals=tilted, split_normals=True)
    out, _ = moved(mesh, displacing(method))
    change = _vertex_sums(out.vertices, out.triangles) - _vertex_sums(mesh.vertices, mesh.triangles)
    want = tilted + change[mesh.triangles]
    want /= np.linalg.norm(want, axis=2, keepdims=True)
    np.testing.assert_allclose(out.corner_normals, want, atol=1e-12)


def test_generated_coordinates_keep_the_surface_before_the_move():
    mesh = uv_grid()
    out, before = moved(mesh, displacing(TRUE))
    np.testing.assert_array_equal(out.undeformed, before)
