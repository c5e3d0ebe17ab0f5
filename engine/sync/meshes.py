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


def mesh_arrays(mesh) -> MeshArrays:
    """Arrays of an (evaluated) Mesh: positions, loop triangles, material slots and normals.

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
    return MeshArrays(
        vertices=vertices,
        triangles=triangles,
        material_index=material_index,
        corner_normals=None if normals is None else normals.astype(np.float64),
    )
