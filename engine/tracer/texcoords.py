"""Texture coordinates: per triangle corner when the scene is baked, per hit when shaded.

Triangles carry the coordinates of each kind a texture of their materials reads (UV,
generated, object; see :class:`engine.tracer.textures.TextureCoordinates`), nothing for
kinds no texture reads. A hit interpolates its triangle's corners with the hit's
barycentrics. Analytic spheres have no mesh data: a hit's unit direction d from the
centre (world axes) gives object coordinates d, generated coordinates (d + 1) / 2 and
UV (longitude / 2 pi + 1/2, latitude / pi + 1/2), the layout of Blender's UV sphere.
"""

from __future__ import annotations

import numpy as np

from .scene import Materials, Mesh
from .textures import Texture, TextureCoordinates, evaluate


def kinds_read(
    mesh_materials: np.ndarray, materials: Materials, textures: list[Texture]
) -> set[TextureCoordinates]:
    """The coordinate kinds the textures of the materials ``mesh_materials`` read."""
    texture_ids = materials.texture[np.unique(mesh_materials)]
    return {textures[t].coordinates for t in texture_ids[texture_ids >= 0]}


def corner_coordinates(
    mesh: Mesh, kind: TextureCoordinates, tris: np.ndarray, keep: np.ndarray
) -> np.ndarray:
    """Coordinates (m, 3, 3) of kind ``kind`` at the corners of ``mesh``'s kept triangles:
    ``keep`` (the mesh's triangles, bool) selects them, ``tris`` (m, 3) are their vertex
    indices. A mesh without a UV map has UV (0, 0), as in Cycles."""
    verts = np.asarray(mesh.vertices, np.float64).reshape(-1, 3)
    if kind == TextureCoordinates.OBJECT:
        return verts[tris]
    if kind == TextureCoordinates.GENERATED:
        location, size = texture_space(mesh, verts)
        half = np.where(size != 0.0, 0.5 / np.where(size != 0.0, size, 1.0), 0.0)
        return (verts[tris] - location) * half + 0.5
    out = np.zeros((tris.shape[0], 3, 3))
    if mesh.corner_uvs is not None:
        out[:, :, :2] = np.asarray(mesh.corner_uvs, np.float64).reshape(-1, 3, 2)[keep]
    return out


def texture_space(mesh: Mesh, verts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(location, half size) of the mesh's texture space, object space."""
    if mesh.texture_space is not None:
        location, size = mesh.texture_space
        return np.asarray(location, np.float64), np.asarray(size, np.float64)
    finite = verts[np.isfinite(verts).all(axis=1)]
    if finite.shape[0] == 0:
        return np.zeros(3), np.ones(3)
    low, high = finite.min(axis=0), finite.max(axis=0)
    return (low + high) * 0.5, (high - low) * 0.5


def sphere_coordinates(kind: TextureCoordinates, outward: np.ndarray) -> np.ndarray:
    """Coordinates (n, 3) on analytic spheres at unit outward directions ``outward`` (n, 3)."""
    if kind == TextureCoordinates.OBJECT:
        return outward.copy()
    if kind == TextureCoordinates.GENERATED:
        return outward * 0.5 + 0.5
    x, y, z = outward[:, 0], outward[:, 1], outward[:, 2]
    out = np.zeros_like(outward)
    out[:, 0] = np.arctan2(y, x) / (2.0 * np.pi) + 0.5
    out[:, 1] = np.arcsin(np.clip(z, -1.0, 1.0)) / np.pi + 0.5
    return out


def hit_coordinates(
    corners: np.ndarray | None,
    prim: np.ndarray,
    u: np.ndarray,
    v: np.ndarray,
    outward: np.ndarray,
    kind: TextureCoordinates,
) -> np.ndarray:
    """Coordinates (n, 3) of hits: triangles ``prim`` (-1 for a sphere hit) at barycentrics
    (u, v) interpolate ``corners`` (m, 3, 3); sphere hits use their ``outward`` normal."""
    out = np.empty((prim.shape[0], 3))
    on_tri = prim >= 0
    tri = np.flatnonzero(on_tri)
    if tri.size:
        c = corners[prim[tri]].astype(np.float64)
        b1, b2 = u[tri, None], v[tri, None]
        out[tri] = c[:, 0] * (1.0 - b1 - b2) + c[:, 1] * b1 + c[:, 2] * b2
    sph = np.flatnonzero(~on_tri)
    if sph.size:
        out[sph] = sphere_coordinates(kind, outward[sph])
    return out


def hit_tint(
    textures: list[Texture],
    material_texture: np.ndarray,
    corners: dict[TextureCoordinates, np.ndarray],
    material: np.ndarray,
    prim: np.ndarray,
    u: np.ndarray,
    v: np.ndarray,
    outward: np.ndarray,
) -> np.ndarray | None:
    """The colour (n, 3) that multiplies Ka and Kd at each hit (1 where untextured), or None
    when no hit has a textured material. ``corners`` maps a coordinate kind to the
    triangles' corner coordinates."""
    texture_of_hit = material_texture[material]
    textured = np.flatnonzero(texture_of_hit >= 0)
    if textured.size == 0:
        return None
    tint = np.ones((material.shape[0], 3))
    for texture_id in np.unique(texture_of_hit[textured]):
        at = textured[texture_of_hit[textured] == texture_id]
        texture = textures[int(texture_id)]
        coords = hit_coordinates(
            corners.get(texture.coordinates),
            prim[at],
            u[at],
            v[at],
            outward[at],
            texture.coordinates,
        )
        tint[at] = evaluate(texture, coords)
    return tint
