"""The media a camera sits in: the closed transmissive objects that enclose it.

A camera ray starts inside every closed transmissive object around the camera
(an aquarium, a glass ball it looks out of), so its stack of media must start
with them, outermost first, or a bubble in the camera's glass would be seen as
air in air. Only objects that bound a volume count:

- analytic spheres whose material transmits (alpha < 1) and that contain the
  camera position;
- meshes whose every edge is shared by exactly two triangles (closed) and that
  contain the camera position by ray parity (odd crossings along at least two
  of three probe directions). A one-sided glass pane is open and never counts.

Each object's medium is the index of refraction of the material a probe ray
leaving it crosses first; objects are ordered by the distance to that
crossing, farthest first, which for nested surfaces around one point is
outermost first. All in
float64 world space (metres), on the scene before it is baked.
"""

from __future__ import annotations

import numpy as np

from .scene import Materials, Mesh, Scene, Spheres
from .vec import cross, dot

# Probe directions for the parity test, deliberately off every axis and diagonal.
PROBES = np.array([[0.5773, 0.5925, 0.5618], [-0.6402, 0.2711, 0.7188], [0.1934, -0.8472, 0.4949]])
PROBES = PROBES / np.linalg.norm(PROBES, axis=1, keepdims=True)


def camera_media(scene: Scene, materials: Materials) -> tuple[float, ...]:
    """Indices of refraction of the media enclosing the camera, outermost first."""
    position = np.asarray(scene.camera.matrix, np.float64)[:3, 3]
    found: list[tuple[float, float]] = []  # (distance to the boundary, ior)
    for mesh in scene.meshes:
        found += _mesh_media(mesh, materials, position)
    found += _sphere_media(scene.spheres, materials, position)
    found.sort(key=lambda item: -item[0])
    return tuple(ior for _, ior in found)


def _sphere_media(
    spheres: Spheres, materials: Materials, position: np.ndarray
) -> list[tuple[float, float]]:
    if len(spheres) == 0:
        return []
    f = position - spheres.centers
    inside = dot(f, f) < spheres.radii * spheres.radii
    rows = np.asarray(spheres.material_ids, np.int64)
    known = (rows >= 0) & (rows < len(materials))
    out = []
    for s in np.flatnonzero(inside & known):
        m = rows[s]
        if materials.alpha[m] < 1.0:
            b = float(f[s] @ PROBES[0])
            exit_t = -b + np.sqrt(b * b - float(f[s] @ f[s]) + spheres.radii[s] ** 2)
            out.append((float(exit_t), float(materials.ior[m])))
    return out


def _mesh_media(
    mesh: Mesh, materials: Materials, position: np.ndarray
) -> list[tuple[float, float]]:
    tris = np.asarray(mesh.triangles, np.int64).reshape(-1, 3)
    rows = np.asarray(mesh.material_ids, np.int64).reshape(-1)
    known = (rows >= 0) & (rows < len(materials))
    transmits = np.zeros(rows.shape, bool)
    transmits[known] = materials.alpha[rows[known]] < 1.0
    if not transmits.any() or not _closed(tris):
        return []
    vertices = np.asarray(mesh.vertices, np.float64)
    corners = vertices[tris]
    if not np.isfinite(corners).all():
        return []
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    out = []
    for matrix in np.asarray(mesh.instances, np.float64).reshape(-1, 4, 4):
        inverse = np.linalg.inv(matrix)
        local = inverse[:3, :3] @ position + inverse[:3, 3]
        if (local < lo).any() or (local > hi).any():
            continue
        probes = PROBES @ inverse[:3, :3].T  # object-space directions: t is the same
        t = _crossings(local, probes, corners)
        ahead = np.where(t > 0.0, t, np.inf)
        odd = np.isfinite(ahead).sum(axis=1) % 2 == 1
        if odd.sum() < 2:
            continue
        probe = int(np.flatnonzero(odd)[0])
        nearest = int(np.argmin(ahead[probe]))
        if transmits[nearest]:
            out.append((float(ahead[probe, nearest]), float(materials.ior[rows[nearest]])))
    return out


def _closed(tris: np.ndarray) -> bool:
    """Every edge shared by exactly two triangles."""
    if tris.shape[0] < 4:
        return False
    edges = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
    edges.sort(axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    return bool((counts == 2).all())


def _crossings(origin: np.ndarray, directions: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """Distances (p, m) along each probe ray to each triangle, inf on a miss (float64
    Moller-Trumbore; negative distances are crossings behind the origin)."""
    e1 = corners[:, 1] - corners[:, 0]
    e2 = corners[:, 2] - corners[:, 0]
    s = origin - corners[:, 0]
    q = cross(s, e1)
    t_all = []
    for d in directions:
        pv = cross(np.broadcast_to(d, e2.shape), e2)
        det = dot(pv, e1)
        ok = det != 0.0
        inv = 1.0 / np.where(ok, det, 1.0)
        u = dot(pv, s) * inv
        v = (q @ d) * inv
        t = dot(q, e2) * inv
        hit = ok & (u >= 0.0) & (v >= 0.0) & (u + v <= 1.0)
        t_all.append(np.where(hit, t, np.inf))
    return np.stack(t_all)
