"""Texture coordinates: per triangle corner when the scene is baked, per hit when shaded.

Triangles carry the coordinates of each kind a texture of their materials reads (UV,
generated, object; see :class:`engine.tracer.textures.TextureCoordinates`), nothing for
kinds no texture reads. A hit interpolates its triangle's corners with the hit's
barycentrics. Analytic spheres have no mesh data: a hit point mapped into its sphere's
object space, p, is the object coordinate; generated coordinates map the object's texture
space to [0, 1]; UV is (longitude / 2 pi + 1/2, latitude / pi + 1/2) of p, the layout of
Blender's UV sphere.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .color_nodes import LUMINANCE
from .scene import Materials, Mesh
from .textures import (
    HAIR_INFO,
    PER_HIT,
    PER_OBJECT,
    Texture,
    TextureCoordinates,
    coordinate_kinds,
    evaluate,
    is_vector,
)
from .vec import interpolate, rows

if TYPE_CHECKING:
    from .geometry import SceneGeometry, SphereTable


def kinds_read(
    mesh_materials: np.ndarray, materials: Materials, textures: list[Texture]
) -> set[TextureCoordinates]:
    """The coordinate kinds the textures (colour, normal, roughness and alpha maps) of the
    materials ``mesh_materials`` read."""
    rows = materials.with_mixed(mesh_materials)
    texture_ids = np.concatenate([column[rows] for column in materials.texture_columns()])
    return set().union(*(coordinate_kinds(textures[t]) for t in texture_ids[texture_ids >= 0]))


def corner_coordinates(
    mesh: Mesh, kind: TextureCoordinates, tris: np.ndarray, keep: np.ndarray
) -> np.ndarray:
    """Coordinates (m, 3, 3) of kind ``kind`` at the corners of ``mesh``'s kept triangles:
    ``keep`` (the mesh's triangles, bool) selects them, ``tris`` (m, 3) are their vertex
    indices. A mesh without a UV map has UV (0, 0), one without a colour attribute black, as
    in Cycles."""
    verts = np.asarray(mesh.vertices, np.float64).reshape(-1, 3)
    if kind == TextureCoordinates.OBJECT:
        return verts[tris]
    if kind == TextureCoordinates.OBJECT_NORMAL:
        return _object_normals(mesh, verts, tris, keep)
    if kind == TextureCoordinates.GENERATED:
        if mesh.undeformed is not None:
            verts = np.asarray(mesh.undeformed, np.float64).reshape(-1, 3)
        location, size = texture_space(mesh, verts)
        return generated(verts[tris], location, size)
    out = np.zeros((tris.shape[0], 3, 3))
    if kind in HAIR_INFO:
        if kind == TextureCoordinates.HAIR_IS_STRAND:
            out[:] = float(mesh.corner_hair is not None)
        elif mesh.corner_hair is not None:
            channel = np.asarray(mesh.corner_hair, np.float64).reshape(-1, 3, 4)[keep]
            out[:] = channel[:, :, HAIR_INFO.index(kind), None]
        return out
    if kind == TextureCoordinates.COLOR:
        if mesh.corner_colors is not None:
            out[:] = np.asarray(mesh.corner_colors, np.float64).reshape(-1, 3, 3)[keep]
        return out
    if mesh.corner_uvs is not None:
        out[:, :, :2] = np.asarray(mesh.corner_uvs, np.float64).reshape(-1, 3, 2)[keep]
    return out


def _object_normals(
    mesh: Mesh, verts: np.ndarray, tris: np.ndarray, keep: np.ndarray
) -> np.ndarray:
    """(m, 3, 3) unit object-space shading normals at the kept triangles' corners: the
    corner normals, or the face normal where the mesh (or the face) is flat."""
    corners = verts[tris]
    face = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    out = np.repeat(face[:, None, :], 3, axis=1)
    if mesh.corner_normals is not None:
        smooth = np.ones(len(tris), bool) if mesh.smooth is None else np.asarray(mesh.smooth)[keep]
        normals = np.asarray(mesh.corner_normals, np.float64).reshape(-1, 3, 3)[keep]
        out[smooth] = normals[smooth]
    length = np.linalg.norm(out, axis=2, keepdims=True)
    return np.divide(out, length, out=np.zeros_like(out), where=length > 0.0)


NO_INFO = np.array([0.0, 1.0, 1.0, 1.0])  # Object Info without data: random 0, white
RAY_CAMERA, RAY_REFLECTION, RAY_REFRACTION, RAY_SHADOW = 0, 1, 2, 3  # HitFrame.ray
RAY_NONE = -1  # HitFrame.ray where no ray meets the point (a displacement's vertex)
# the ray kinds each Light Path flag is 1 for
RAYS_OF = {
    TextureCoordinates.IS_CAMERA_RAY: (RAY_CAMERA,),
    TextureCoordinates.IS_SHADOW_RAY: (RAY_SHADOW,),
    TextureCoordinates.IS_DIFFUSE_RAY: (),
    TextureCoordinates.IS_REFLECTION_RAY: (RAY_REFLECTION,),
    TextureCoordinates.IS_TRANSMISSION_RAY: (RAY_REFRACTION,),
    TextureCoordinates.IS_SINGULAR_RAY: (RAY_REFLECTION, RAY_REFRACTION),
}


@dataclass(frozen=True)
class HitFrame:
    """What hits show shader nodes besides their coordinates (a Geometry node), world-space
    unit vectors facing the viewer: the shading normal before normal maps and bumps, the
    geometric normal and the direction back along the ray; and where the ray met the
    surface's back."""

    normal: np.ndarray  # (n, 3)
    true_normal: np.ndarray  # (n, 3)
    incoming: np.ndarray  # (n, 3)
    backfacing: np.ndarray  # (n,) bool
    ray: np.ndarray | None = None  # (n,) int8 the ray kind: RAY_* (None: camera rays)
    length: np.ndarray | None = None  # (n,) metres from the ray's start (None: 0)
    depth: np.ndarray | int = 0  # (n,) or one for all: bounces before the hits

    def take(self, index: np.ndarray) -> HitFrame:
        return HitFrame(
            self.normal[index],
            self.true_normal[index],
            self.incoming[index],
            self.backfacing[index],
            None if self.ray is None else self.ray[index],
            None if self.length is None else self.length[index],
            self.depth[index] if np.ndim(self.depth) else self.depth,
        )

    def values(self, kind: TextureCoordinates) -> np.ndarray:
        """(n, 3) of a per-hit kind other than the position."""
        if kind == TextureCoordinates.NORMAL:
            return self.normal
        if kind == TextureCoordinates.TRUE_NORMAL:
            return self.true_normal
        if kind == TextureCoordinates.INCOMING:
            return self.incoming
        n = self.backfacing.shape[0]
        if kind == TextureCoordinates.BACKFACING:
            value = self.backfacing.astype(np.float64)
        elif kind == TextureCoordinates.RAY_LENGTH:
            value = np.zeros(n) if self.length is None else self.length
        elif kind == TextureCoordinates.RAY_DEPTH:
            value = np.broadcast_to(np.asarray(self.depth, np.float64), (n,))
        else:
            ray = np.full(n, RAY_CAMERA, np.int8) if self.ray is None else self.ray
            value = np.isin(ray, RAYS_OF[kind]).astype(np.float64)
        return np.repeat(value[:, None], 3, axis=1)


def per_object(kind: TextureCoordinates, info: np.ndarray, location: np.ndarray) -> np.ndarray:
    """(n, 3) values of a per-object kind (``PER_OBJECT``) for objects of Object Info
    ``info`` (n, 4: random number, colour) at world locations ``location`` (n, 3)."""
    if kind == TextureCoordinates.RANDOM:
        return np.repeat(info[:, :1], 3, axis=1)
    if kind == TextureCoordinates.OBJECT_COLOR:
        return info[:, 1:4].copy()
    return location.copy()


def texture_space(mesh: Mesh, verts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(location, half size) of the mesh's texture space, object space (by default the
    bounding box of ``verts``)."""
    if mesh.texture_space is not None:
        location, size = mesh.texture_space
        return np.asarray(location, np.float64), np.asarray(size, np.float64)
    finite = verts[np.isfinite(verts).all(axis=1)]
    if finite.shape[0] == 0:
        return np.zeros(3), np.ones(3)
    low, high = finite.min(axis=0), finite.max(axis=0)
    return (low + high) * 0.5, (high - low) * 0.5


def generated(points: np.ndarray, location: np.ndarray, size: np.ndarray) -> np.ndarray:
    """Object-space ``points`` (..., 3) in a texture space (location, half size; both
    broadcastable): location - size .. location + size -> [0, 1], 1/2 on a zero-size axis."""
    half = np.where(size != 0.0, 0.5 / np.where(size != 0.0, size, 1.0), 0.0)
    return (points - location) * half + 0.5


def sphere_coordinates(
    kind: TextureCoordinates, points: np.ndarray, spaces: np.ndarray | None = None
) -> np.ndarray:
    """Coordinates (n, 3) at object-space points ``points`` (n, 3) on analytic spheres whose
    objects have texture spaces ``spaces`` (n, 2, 3) (None: the unit cube)."""
    if kind == TextureCoordinates.OBJECT:
        return points.copy()
    if kind == TextureCoordinates.GENERATED:
        if spaces is None:
            return generated(points, np.zeros(3), np.ones(3))
        return generated(points, spaces[:, 0], spaces[:, 1])
    if kind == TextureCoordinates.COLOR or kind in HAIR_INFO:  # no mesh attributes, no hair
        return np.zeros_like(points)
    if kind == TextureCoordinates.OBJECT_NORMAL:  # points from the sphere's centre
        size = np.linalg.norm(points, axis=1, keepdims=True)
        return np.divide(points, size, out=np.zeros_like(points), where=size > 0.0)
    x, y, z = points[:, 0], points[:, 1], points[:, 2]
    out = np.zeros_like(points)
    out[:, 0] = np.arctan2(y, x) / (2.0 * np.pi) + 0.5
    out[:, 1] = np.arctan2(z, np.hypot(x, y)) / np.pi + 0.5
    return out


def hit_coordinates(
    corners: np.ndarray | None,
    spheres: SphereTable,
    prim: np.ndarray,
    sphere: np.ndarray,
    u: np.ndarray,
    v: np.ndarray,
    p: np.ndarray,
    kind: TextureCoordinates,
) -> np.ndarray:
    """Coordinates (n, 3) of hits: triangles ``prim`` (-1 for a sphere hit) at barycentrics
    (u, v) interpolate ``corners`` (m, 3, 3); hits on analytic spheres ``sphere`` map their
    camera-relative points ``p`` into the sphere's object space."""
    out = np.empty((prim.shape[0], 3))
    on_tri = prim >= 0
    tri = np.flatnonzero(on_tri)
    if tri.size:
        bary = (1.0 - u[tri] - v[tri], u[tri], v[tri])
        out[tri] = interpolate(bary, rows(corners, prim[tri]).astype(np.float64))
    sph = np.flatnonzero(~on_tri)
    if sph.size:
        ids = sphere[sph]
        if kind in PER_OBJECT:
            out[sph] = per_object(kind, spheres.info[ids], spheres.locations[ids])
        else:
            frame = spheres.frame_of[ids]
            frames = spheres.to_object[frame]
            if kind == TextureCoordinates.OBJECT_NORMAL:  # from the sphere's own centre
                local = np.einsum("nij,nj->ni", frames[:, :3, :3], p[sph] - spheres.centers[ids])
            else:
                local = np.einsum("nij,nj->ni", frames[:, :3, :3], p[sph]) + frames[:, :3, 3]
            out[sph] = sphere_coordinates(kind, local, spheres.texture_space[frame])
    return out


def _facing(normals: np.ndarray, backfacing: np.ndarray) -> np.ndarray:
    """Normals (n, 3) turned toward the viewer where the ray met the surface's back, as
    Cycles turns its shading normal before shader nodes read it."""
    return np.where(np.asarray(backfacing, bool)[:, None], -normals, normals)


def hit_tint(
    textures: list[Texture],
    material_texture: np.ndarray,
    geo: SceneGeometry,
    material: np.ndarray,
    prim: np.ndarray,
    sphere: np.ndarray,
    u: np.ndarray,
    v: np.ndarray,
    p: np.ndarray,
    values: bool = False,
    frame: HitFrame | None = None,
) -> np.ndarray | None:
    """The colour (n, 3) at each hit (triangle ``prim`` at barycentrics (u, v), or analytic
    ``sphere``) of the texture its material names in the column ``material_texture`` (1
    where it names none), or None when no hit's material has one; ``p`` are the
    camera-relative hit points, ``frame`` what a Geometry node reads there (needed where a
    texture reads it). With ``values``, a texture whose output is a vector gives the grey
    of its components' mean, what a value input reads of it."""
    corners, spheres = geo.triangles.texcoords, geo.spheres
    texture_of_hit = material_texture[material]
    textured = np.flatnonzero(texture_of_hit >= 0)
    if textured.size == 0:
        return None
    tint = np.ones((material.shape[0], 3))
    for texture_id in np.unique(texture_of_hit[textured]):
        at = textured[texture_of_hit[textured] == texture_id]
        coords: dict[TextureCoordinates, np.ndarray] = {}

        def coords_of(kind: TextureCoordinates, at=at, coords=coords) -> np.ndarray:
            if kind in coords:
                return coords[kind]
            if kind == TextureCoordinates.POSITION:
                coords[kind] = p[at] + geo.origin
            elif kind in PER_HIT:
                if frame is None:
                    raise ValueError(f"a texture reads the hits' {kind.name.lower()}")
                coords[kind] = frame.values(kind)[at]
            else:
                coords[kind] = hit_coordinates(
                    corners.get(kind), spheres, prim[at], sphere[at], u[at], v[at], p[at], kind
                )
                if kind == TextureCoordinates.OBJECT_NORMAL and frame is not None:
                    coords[kind] = _facing(coords[kind], frame.backfacing[at])
            return coords[kind]

        texture = textures[int(texture_id)]
        tint[at] = evaluate(texture, coords_of)
        if values and is_vector(texture):
            tint[at] = tint[at].mean(axis=1, keepdims=True)
    return tint


def hit_luminance(
    textures: list[Texture],
    material_texture: np.ndarray,
    geo: SceneGeometry,
    material: np.ndarray,
    prim: np.ndarray,
    sphere: np.ndarray,
    u: np.ndarray,
    v: np.ndarray,
    p: np.ndarray,
    frame: HitFrame | None = None,
) -> np.ndarray | None:
    """The luminance (n,) of :func:`hit_tint`'s colours: a texture read as a value (a
    roughness, a mask, a height), as Blender converts a colour (a vector: the mean of its
    components); None as there."""
    color = hit_tint(textures, material_texture, geo, material, prim, sphere, u, v, p, True, frame)
    return None if color is None else color @ LUMINANCE
