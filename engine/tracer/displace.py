"""True displacement: a mesh's vertices moved by its materials' displacement, as Cycles
moves them for the methods Displacement Only and Displacement and Bump.

Each vertex takes the displacement of the first corner that meets it on a triangle whose
material displaces so (triangles in order, corners in order: Cycles' ``fill_shader_input``),
evaluated there: the height texture's luminance h at the corner's texture coordinates and
normal n (the corner's normal, the face's where flat), then

    object space:  v' = v + unit(n) (h - midlevel) scale
    world space:   v' = v + M^-1 unit(M^-T n) (h - midlevel) scale

in object space, with M the first instance's object-to-world matrix (Cycles takes the
first object using the mesh). Normals follow as Cycles 5 recomputes them:

- split corner normals (sharp edges, smooth by angle, custom normals) each move by the
  change of their vertex's normal, the normalised sum of the unit normals of all the faces
  at it; flat faces take their new face normal (for either moving method);
- one normal per vertex: the vertices of Displacement Only triangles take the normalised
  sum of those triangles' new unit normals; Displacement and Bump keeps them (its bump
  bends them, and recomputing them would count the slope twice);
- flat meshes shade with their new faces, but Displacement and Bump keeps the faces'
  normals from before.

Generated coordinates keep the surface before the move.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .color_nodes import LUMINANCE
from .scene import DisplacementMethod, Materials, Mesh
from .texcoords import NO_INFO, RAY_NONE, HitFrame, corner_coordinates, per_object
from .textures import PER_HIT, PER_OBJECT, Texture, TextureCoordinates, evaluate, is_vector
from .vec import apply_linear, apply_point, cofactor_matrix, cross, normalize


def displaced_mesh(
    mesh: Mesh, materials: Materials, textures: list[Texture]
) -> tuple[Mesh, np.ndarray | None]:
    """``mesh`` with its vertices (and normals) moved by the true displacement of its
    materials, and its vertices (n, 3) before; ``mesh`` itself and None where none moves
    them."""
    if not materials.moves_vertices.any():  # the usual scene: nothing to look at
        return mesh, None
    tris = np.asarray(mesh.triangles, np.int64).reshape(-1, 3)
    rows = np.asarray(mesh.material_ids, np.int64).reshape(-1)
    if tris.shape[0] == 0 or rows.shape[0] != tris.shape[0]:
        return mesh, None
    method = np.full(tris.shape[0], -1)
    known = (rows >= 0) & (rows < len(materials))
    method[known] = np.where(
        materials.moves_vertices[rows[known]], materials.displacement_method[rows[known]], -1
    )
    moving = method >= 0
    if not moving.any():
        return mesh, None
    verts = np.asarray(mesh.vertices, np.float64).reshape(-1, 3)
    face = _unit_faces(verts, tris)
    corner_normals = _corners(mesh, face)
    # The first displaced corner at each vertex: its triangle and corner.
    candidates = np.flatnonzero(moving)
    vertex, first = np.unique(tris[candidates].ravel(), return_index=True)
    tri, corner = candidates[first // 3], first % 3
    row = rows[tri]
    normal = normalize(corner_normals[tri, corner])
    matrix = np.asarray(mesh.instances, np.float64).reshape(-1, 4, 4)[0]
    world_normal = normalize(apply_linear(cofactor_matrix(matrix[:3, :3]), normal))
    heights = _heights(mesh, materials, textures, row, (tri, corner), world_normal, matrix)
    amount = (heights - materials.displacement_midlevel[row]) * materials.displacement_scale[row]
    offset = normal * amount[:, None]
    in_world = ~materials.displacement_object[row]
    if in_world.any():  # along the world normal, carried back into object space
        to_object = np.linalg.pinv(matrix[:3, :3])
        offset[in_world] = apply_linear(to_object, world_normal[in_world] * amount[in_world, None])
    moved = verts.copy()
    moved[vertex] += np.where(np.isfinite(offset), offset, 0.0)
    # generated coordinates stay those of the surface before the move, as Cycles keeps them
    undeformed = verts if mesh.undeformed is None else mesh.undeformed
    moved_mesh = replace(mesh, vertices=moved, undeformed=undeformed)
    both = method == DisplacementMethod.BOTH
    if mesh.corner_normals is None and not both.any():  # flat: the new faces give the normals
        return moved_mesh, verts
    moved_face = _unit_faces(moved, tris)
    if mesh.corner_normals is None:
        # Displacement and Bump keeps the faces' normals from before: as corner normals
        normals = np.where(both[:, None, None], corner_normals, moved_face[:, None])
        return replace(moved_mesh, corner_normals=normals, smooth=np.zeros(len(tris), bool)), verts
    smooth = np.ones(len(tris), bool) if mesh.smooth is None else np.asarray(mesh.smooth, bool)
    if mesh.split_normals:
        normals = _shifted_normals(tris, (face, moved_face), corner_normals, smooth, len(verts))
    else:
        normals = _vertex_normals(tris, moved_face, corner_normals, method, len(verts))
    return replace(moved_mesh, corner_normals=normals), verts


def _shifted_normals(tris, faces, corner_normals, smooth, count) -> np.ndarray:
    """Split corner normals after the move, as Cycles keeps sharp edges and custom
    normals: each smooth corner's plus the change of its vertex's normal (the normalised
    sum of the unit normals of all the faces at it; ``faces`` before and after the move),
    flat faces their new face normal."""
    every = np.ones(len(tris), bool)
    before, after = (_summed_vertex_normals(tris, face, every, count) for face in faces)
    shifted = normalize(corner_normals + (after - before)[tris])
    return np.where(smooth[:, None, None], shifted, faces[1][:, None])


def _vertex_normals(tris, moved_face, corner_normals, method, count) -> np.ndarray:
    """One normal per vertex after the move: the vertices of Displacement Only triangles
    take the normalised sum of those triangles' new unit normals, at every corner that
    shares them (Displacement and Bump keeps the normals from before)."""
    true = method == DisplacementMethod.TRUE
    if not true.any():
        return corner_normals
    summed = _summed_vertex_normals(tris, moved_face, true, count)
    touched = np.zeros(count, bool)
    touched[tris[true].ravel()] = True
    return np.where(touched[tris][..., None], summed[tris], corner_normals)


def _summed_vertex_normals(tris, faces, which, count) -> np.ndarray:
    """(count, 3) per vertex the normalised sum of the unit normals ``faces`` (m, 3) of the
    triangles ``which`` (m,) bool at it (zero where none)."""
    summed = np.zeros((count, 3))
    np.add.at(summed, tris[which].ravel(), np.repeat(faces[which], 3, axis=0))
    return normalize(summed, fallback=np.zeros(3))


def _unit_faces(verts: np.ndarray, tris: np.ndarray) -> np.ndarray:
    return normalize(_face_normals(verts, tris))


def _face_normals(verts: np.ndarray, tris: np.ndarray) -> np.ndarray:
    """(m, 3) un-normalised face normals, winding order."""
    corners = verts[tris]
    return cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])


def _corners(mesh: Mesh, face: np.ndarray) -> np.ndarray:
    """(m, 3, 3) the corner normals, the face normal where there are none or they are
    unusable (zero, not finite)."""
    out = np.repeat(face[:, None, :], 3, axis=1)
    if mesh.corner_normals is None:
        return out
    given = np.asarray(mesh.corner_normals, np.float64).reshape(-1, 3, 3)
    usable = np.isfinite(given).all(axis=2) & (np.abs(given).max(axis=2) > 0.0)
    return np.where(usable[..., None], given, out)


def _heights(mesh, materials, textures, rows, corners, world_normal, matrix) -> np.ndarray:
    """(k,) the height textures' luminance at the ``corners`` (triangle, corner index) of
    rows ``rows`` (a vector graph: the mean of its components, as a value input reads it).
    Nodes reading the hit see the corner's world position and normal, no ray (Light Path
    flags 0) and the first instance's Object Info, as Cycles' displacement does."""
    tri, corner = corners
    tris = np.asarray(mesh.triangles, np.int64).reshape(-1, 3)
    points = np.asarray(mesh.vertices, np.float64).reshape(-1, 3)[tris[tri, corner]]
    info = NO_INFO if mesh.instance_info is None else np.asarray(mesh.instance_info)[0]
    n = rows.shape[0]
    frame = HitFrame(
        world_normal, world_normal, np.zeros((n, 3)), np.zeros(n, bool), np.full(n, RAY_NONE)
    )
    heights = np.zeros(n)
    column = materials.displacement_texture[rows]
    for texture_id in np.unique(column):
        at = np.flatnonzero(column == texture_id)
        texture = textures[int(texture_id)]

        def coords_of(kind: TextureCoordinates, at=at) -> np.ndarray:
            if kind == TextureCoordinates.POSITION:
                return apply_point(matrix, points[at])
            if kind in PER_HIT:
                return frame.values(kind)[at]
            if kind in PER_OBJECT:
                location = np.broadcast_to(matrix[:3, 3], (at.size, 3))
                return per_object(kind, np.broadcast_to(info, (at.size, 4)), location)
            picked = corner_coordinates(mesh, kind, tris[tri[at]], tri[at])
            return picked[np.arange(at.size), corner[at]]

        color = evaluate(texture, coords_of)
        heights[at] = color.mean(axis=1) if is_vector(texture) else color @ LUMINANCE
    return heights
