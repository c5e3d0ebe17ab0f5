"""The media a camera sits in: the closed transmissive objects that enclose it.

A camera ray starts inside every closed transmissive object around the camera
(an aquarium, a glass ball it looks out of), so its stack of media must start
with them, outermost first, or a bubble in the camera's glass would be seen as
air in air. Only objects that bound a volume and that camera rays can meet count:
analytic spheres, and meshes whose every edge is shared by exactly two
triangles (a one-sided glass pane never counts), both visible to the camera
and with a material that transmits (alpha < 1).

The stack is read off a probe ray from the camera position, as the tracer
itself would: each object's crossings with the probe are walked in order of
distance; a crossing through a front face enters one of its shells, a crossing
through a back face leaves either the shell entered last or, if none is open,
one that encloses the camera (see ``_enclosing``). Three probe directions vote,
so a probe that grazes an edge cannot decide alone. The stack is that of the camera
position, also for orthographic cameras whose rays start elsewhere on the near
plane. All in float64 world space (metres), on the scene before it is baked.
"""

from __future__ import annotations

from collections import Counter

import numpy as np

from .geometry import is_closed
from .scene import Materials, Mesh, Scene, Spheres
from .spheres import intersect_one
from .vec import cross, dot

# Probe directions, deliberately off every axis and diagonal.
PROBES = np.array([[0.5773, 0.5925, 0.5618], [-0.6402, 0.2711, 0.7188], [0.1934, -0.8472, 0.4949]])
PROBES = PROBES / np.linalg.norm(PROBES, axis=1, keepdims=True)

Crossing = tuple[float, int, bool]  # (distance, material row, leaving)


def camera_media(scene: Scene, materials: Materials) -> tuple[float, ...]:
    """Indices of refraction of the media enclosing the camera, outermost first."""
    position = np.asarray(scene.camera.matrix, np.float64)[:3, 3]
    transmits = materials.transmits
    per_probe: list[list[list[Crossing]]] = [[] for _ in PROBES]  # probe -> object -> crossings
    for mesh in scene.meshes:
        for objects, found in zip(per_probe, _mesh_crossings(mesh, transmits, position)):
            objects += found
    for objects, found in zip(per_probe, _sphere_crossings(scene.spheres, transmits, position)):
        objects += found
    stacks = [_enclosing(objects, materials) for objects in per_probe]
    stack, count = Counter(stacks).most_common(1)[0]
    return stack if count >= 2 else stacks[0]


def _enclosing(objects: list[list[Crossing]], materials: Materials) -> tuple[float, ...]:
    """The media around the camera, outermost first, from each object's probe crossings.

    Each object is walked on its own, outward from the camera (a crossing that
    leaves goes first at equal distances): a front face enters one of its shells,
    a back face leaves the shell entered last or, if none is open, one that
    encloses the camera. Enclosing shells of all objects are then ordered by the
    distance at which the probe leaves them, farthest (outermost) first.
    """
    enclosing: list[tuple[float, int]] = []
    for crossings in objects:
        entered: list[int] = []
        for t, material, leaving in sorted(crossings, key=lambda c: (c[0], not c[2])):
            if not leaving:
                entered.append(material)
            elif entered:
                entered.pop()
            else:
                enclosing.append((t, material))
    enclosing.sort(key=lambda item: -item[0])
    return tuple(float(materials.ior[material]) for _, material in enclosing)


def _mesh_crossings(
    mesh: Mesh, transmits: np.ndarray, position: np.ndarray
) -> list[list[list[Crossing]]]:
    """Per probe, one list of crossings with the mesh's transmissive triangles for every
    instance whose bounding box holds the camera."""
    found: list[list[list[Crossing]]] = [[] for _ in PROBES]
    tris = np.asarray(mesh.triangles, np.int64).reshape(-1, 3)
    rows = np.asarray(mesh.material_ids, np.int64).reshape(-1)
    if rows.shape[0] != tris.shape[0]:
        rows = np.zeros(tris.shape[0], np.int64)  # as the baking step does
    see_through = np.zeros(rows.shape[0], bool)
    known = (rows >= 0) & (rows < transmits.shape[0])
    see_through[known] = transmits[rows[known]]
    if not (mesh.visible_to_camera and see_through.any()):
        return found
    vertices = np.asarray(mesh.vertices, np.float64).reshape(-1, 3)
    if tris.size == 0 or tris.min() < 0 or tris.max() >= vertices.shape[0]:
        return found
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    inside_boxes = []
    for matrix in np.asarray(mesh.instances, np.float64).reshape(-1, 4, 4):
        linear = matrix[:3, :3]
        if not np.isfinite(matrix).all() or abs(np.linalg.det(linear)) < 1e-300:
            continue  # a zero-scale instance bounds no volume
        inverse = np.linalg.inv(linear)
        local = inverse @ (position - matrix[:3, 3])
        if (local >= lo).all() and (local <= hi).all():
            inside_boxes.append((local, inverse))
    if not inside_boxes or not is_closed(tris):
        return found
    corners = vertices[tris[see_through]]
    mats = rows[see_through]
    normals = cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    for local, inverse in inside_boxes:
        for k, probe in enumerate(PROBES):
            d = inverse @ probe  # object space: the distance along the ray is the same
            t = _triangle_distances(local, d, corners)
            hit = np.flatnonzero(np.isfinite(t))
            found[k].append([(float(t[i]), int(mats[i]), bool(normals[i] @ d > 0.0)) for i in hit])
    return found


def _sphere_crossings(
    spheres: Spheres, transmits: np.ndarray, position: np.ndarray
) -> list[list[list[Crossing]]]:
    """Per probe, one list of crossings for every transmissive sphere the probe meets."""
    found: list[list[list[Crossing]]] = [[] for _ in PROBES]
    if len(spheres) == 0:
        return found
    centers = np.asarray(spheres.centers, np.float64).reshape(-1, 3)
    radii = np.asarray(spheres.radii, np.float64).reshape(-1)
    rows = np.asarray(spheres.material_ids, np.int64).reshape(-1)
    ok = np.isfinite(centers).all(axis=1) & np.isfinite(radii) & (radii > 0.0)
    ok &= (rows >= 0) & (rows < transmits.shape[0])
    ok[ok] = transmits[rows[ok]]
    if spheres.visible_to_camera is not None:
        ok &= np.asarray(spheres.visible_to_camera, bool)
    origins = np.broadcast_to(position, PROBES.shape)
    for s in np.flatnonzero(ok):
        t_in, t_out, hit = intersect_one(origins, PROBES, centers[s], radii[s])
        for k in np.flatnonzero(hit & (t_in < t_out)):  # a grazing probe crosses nothing
            roots = ((t_in[k], False), (t_out[k], True))
            found[k].append([(float(t), int(rows[s]), leaving) for t, leaving in roots if t > 0.0])
    return found


def _triangle_distances(origin: np.ndarray, d: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """Distance along ``origin + t d`` to each triangle (m,), inf where the ray misses or
    the crossing is behind the origin (float64 Moller-Trumbore)."""
    e1 = corners[:, 1] - corners[:, 0]
    e2 = corners[:, 2] - corners[:, 0]
    s = origin - corners[:, 0]
    pv = cross(np.broadcast_to(d, e2.shape), e2)
    det = dot(pv, e1)
    ok = det != 0.0
    inv = 1.0 / np.where(ok, det, 1.0)
    q = cross(s, e1)
    u = dot(pv, s) * inv
    v = (q @ d) * inv
    t = dot(q, e2) * inv
    hit = ok & (u >= 0.0) & (v >= 0.0) & (u + v <= 1.0) & (t > 0.0)
    return np.where(hit, t, np.inf)
