"""Blender mesh data -> numpy arrays through ``foreach_get`` (no per-vertex Python)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class MeshArrays:
    """Triangulated mesh in object space (metres)."""

    vertices: np.ndarray  # (n, 3) float64
    triangles: np.ndarray  # (m, 3) int32
    material_index: np.ndarray  # (m,) int32 material slot per triangle
    corner_normals: np.ndarray | None  # (m, 3, 3) float64 unit normals, None = flat
    corner_uvs: np.ndarray | None = None  # (m, 3, 2) float32 render UV map, when asked for
    # (location, half size) of the mesh's texture space (generated coordinates), object space
    texture_space: tuple[np.ndarray, np.ndarray] | None = None
    undeformed: np.ndarray | None = None  # (n, 3) float64 original positions, when asked for

    @property
    def bounding_radius(self) -> float:
        """Distance (object space) from the origin to the farthest vertex."""
        if not len(self.vertices):
            return 0.0
        return float(np.sqrt((self.vertices**2).sum(axis=1).max()))


def _get(collection, attribute: str, count: int, width: int, dtype) -> np.ndarray:
    flat = np.empty(count * width, dtype=dtype)
    collection.foreach_get(attribute, flat)
    return flat.reshape(count, width) if width > 1 else flat


def mesh_arrays(mesh, with_uvs: bool = False, original=None) -> MeshArrays:
    """Arrays of an (evaluated) Mesh: positions, loop triangles, material slots, normals,
    its texture space and, ``with_uvs``, the render UV map per triangle corner.

    With the ``original`` (undeformed) Mesh, generated coordinates come from it, as in
    Cycles: its texture space, and its positions when the vertices still correspond (shape
    keys, armatures and other deformations keep the count).

    Normals follow ``mesh.normals_domain`` as Cycles does: FACE is flat (None), POINT uses
    vertex normals, CORNER uses corner normals, which carry sharp edges, smooth-by-angle and
    custom normals.
    """
    n, m = len(mesh.vertices), len(mesh.loop_triangles)
    vertices = _get(mesh.vertices, "co", n, 3, np.float32).astype(np.float64)
    triangles = _get(mesh.loop_triangles, "vertices", m, 3, np.int32)
    material_index = _get(mesh.loop_triangles, "material_index", m, 1, np.int32)
    domain = getattr(mesh, "normals_domain", "CORNER")
    if domain == "FACE" or m == 0:
        normals = None
    elif domain == "POINT":
        normals = _get(mesh.vertex_normals, "vector", n, 3, np.float32)[triangles]
    else:
        loops = _get(mesh.loop_triangles, "loops", m, 3, np.int32)
        corners = _get(mesh.corner_normals, "vector", len(mesh.corner_normals), 3, np.float32)
        normals = corners[loops]
    uv_layer = mesh.uv_layers.active_render if with_uvs and m else None
    corner_uvs = None
    if uv_layer is not None:
        loops = _get(mesh.loop_triangles, "loops", m, 3, np.int32)
        corner_uvs = _get(uv_layer.uv, "vector", len(uv_layer.uv), 2, np.float32)[loops]
    space_of = mesh if original is None else original
    undeformed = None
    if original is not None and len(original.vertices) == n:
        undeformed = _get(original.vertices, "co", n, 3, np.float32).astype(np.float64)
    return MeshArrays(
        vertices=vertices,
        triangles=triangles,
        material_index=material_index,
        corner_normals=None if normals is None else normals.astype(np.float64),
        corner_uvs=corner_uvs,
        texture_space=(np.array(space_of.texspace_location), np.array(space_of.texspace_size)),
        undeformed=undeformed,
    )
