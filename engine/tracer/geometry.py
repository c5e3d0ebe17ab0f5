"""The scene baked for tracing: camera-relative, validated, one table per primitive.

Everything is translated so the camera sits at the origin, in float64, before
any value becomes float32 (pbrt-v4's "camera-world" space): far from the world
origin float32 keeps its precision where the rays are.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field, replace

import numpy as np

from .displace import displaced_mesh
from .errors import SceneError
from .scene import DisplacementMethod, Light, LightType, Scene
from .spawn import vertex_extent
from .spheres import SphereSet
from .texcoords import NO_INFO, corner_coordinates, kinds_read, per_object
from .textures import PER_HIT, PER_OBJECT, TextureCoordinates
from .validate import ValidationReport, check_scene, degenerate_mask, triangle_mask
from .vec import (
    apply_linear,
    apply_point,
    cofactor_matrix,
    cross,
    divide,
    dot,
    finite_nonzero,
    length,
    normalize,
    select,
)

VISIBILITY_KINDS = ("camera", "shadow", "reflection", "refraction")


@dataclass
class Triangles:
    """All triangle instances in camera-relative world space."""

    vertices32: np.ndarray  # (m, 3, 3) float32: exactly what Embree sees
    extent: np.ndarray  # (m, 3) float32 max_i |v_i| per component, sizes hit-point error bounds
    normal: np.ndarray  # (m, 3) unit geometric normal, winding order (v1-v0)x(v2-v0)
    corner_normals: np.ndarray  # (m, 3, 3) unit shading normals per corner
    smooth: np.ndarray  # (m,) bool: corner normals differ from the face normal
    material_ids: np.ndarray  # (m,) int32
    visible: dict[str, np.ndarray]  # ray kind -> (m,) bool
    # (m,) bool: the triangle belongs to a closed transmissive mesh (rays inside it must
    # leave through it, see Accelerator.retry_misses)
    closed: np.ndarray
    # texture coordinate kind -> (m, 3, 3) float32 per corner, only the kinds a texture
    # reads (zero on triangles whose materials read none)
    texcoords: dict[TextureCoordinates, np.ndarray] = field(default_factory=dict)
    # (m, 3, 6) float32 corner tangent T and bitangent B (world orientation, see
    # _placed_frames), where a material has a normal map (None: no normal maps)
    tangents: np.ndarray | None = None
    objects: np.ndarray | None = None  # (m,) int32 light-linking object, -1: none
    pass_index: np.ndarray | None = None  # (m,) int32 object pass index; None: all 0
    crypto: np.ndarray | None = None  # (m, 2) float32 Cryptomatte object, asset ids; None: 0
    # (m,) float32 |M^T n| for the instance's object-to-world matrix M and the world face
    # normal n: the world length an object-space displacement of 1 along the normal takes
    # (as Cycles' Displacement node in object space); None: no material displaces so
    normal_scale: np.ndarray | None = None
    # (m, 3, 3) float32 each triangle's corners before true displacement (camera-relative
    # world space), and their object coordinates: what the bump of Displacement and Bump
    # reads, made on the undisplaced surface as in Cycles; None: no material displaces so
    # (zero on other meshes' rows), or no texture reads object coordinates
    undisplaced: np.ndarray | None = None
    undisplaced_object: np.ndarray | None = None
    # the same corners as placed vertices (p, 3) float32 and each triangle's three rows of
    # them (m, 3) int32, ``points32[corner_index] == vertices32``: Embree takes them
    # indexed, which embreex copies 2.4 times faster than corners (shared vertices are
    # copied once); None: only the corners
    points32: np.ndarray | None = None
    corner_index: np.ndarray | None = None

    def __len__(self) -> int:
        return int(self.material_ids.shape[0])


@dataclass
class SphereTable:
    centers: np.ndarray  # (s, 3) float64, camera-relative
    radii: np.ndarray  # (s,)
    material_ids: np.ndarray  # (s,) int32
    visible: dict[str, np.ndarray]  # ray kind -> (s,) bool
    to_object: np.ndarray  # (f, 4, 4) camera-relative world -> object space, per frame
    texture_space: np.ndarray  # (f, 2, 3) location and half size, object space, per frame
    frame_of: np.ndarray  # (s,) int32 the frame (row of the two above) of each sphere
    objects: np.ndarray | None = None  # (s,) int32 light-linking object, -1: none
    pass_index: np.ndarray | None = None  # (s,) int32 object pass index; None: all 0
    crypto: np.ndarray | None = None  # (s, 2) float32 Cryptomatte object, asset ids; None: 0
    info: np.ndarray | None = None  # (s, 4) Object Info: random number, colour
    locations: np.ndarray | None = None  # (s, 3) world-space object locations
    _sets: dict = field(default_factory=dict, repr=False)
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

    def ids(self, kind: str) -> np.ndarray:
        """Indices of the spheres rays of ``kind`` can hit."""
        return np.flatnonzero(self.visible[kind])

    def subset(self, ids: np.ndarray) -> SphereSet:
        """The spheres ``ids`` as one :class:`SphereSet`, built once (any thread may ask)."""
        key = np.asarray(ids, np.int64).tobytes()
        with self._lock:
            found = self._sets.get(key)
            if found is None:
                found = self._sets[key] = SphereSet(self.centers, self.radii, ids)
        return found

    def __len__(self) -> int:
        return int(self.radii.shape[0])


@dataclass
class SceneGeometry:
    origin: np.ndarray  # world position subtracted from everything: the camera's (float64)
    triangles: Triangles
    spheres: SphereTable
    lights: list[Light]  # camera-relative, only those that emit
    report: ValidationReport
    # baked triangles of each of the scene's meshes, in order (0 for a mesh dropped whole)
    mesh_triangles: tuple[int, ...] = ()


def bake(
    scene: Scene,
    origin: np.ndarray | None = None,
    coordinates: frozenset[TextureCoordinates] = frozenset(),
) -> SceneGeometry:
    """Validate ``scene`` and bake it into primitive tables relative to ``origin`` (world
    position; default the camera's), with the texture coordinates its textures read and
    ``coordinates`` (what a render pass reads) on every triangle."""
    check_scene(scene)
    report = ValidationReport()
    if origin is None:
        origin = np.asarray(scene.camera.matrix, np.float64)[:3, 3]
    origin = np.array(origin, np.float64)
    n_mat = len(scene.materials)
    fallback_material = n_mat  # a default row appended by the renderer
    transmits = scene.materials.transmits
    parts = [
        _bake_mesh(
            *displaced_mesh(mesh, scene.materials, scene.textures),
            origin,
            n_mat,
            fallback_material,
            transmits,
            report,
            scene,
            coordinates,
        )
        for mesh in scene.meshes
    ]
    counts = tuple(0 if p is None else int(p["vertices"].shape[0]) for p in parts)
    parts = [p for p in parts if p is not None]
    triangles = _concatenate(parts)
    spheres = _bake_spheres(scene, origin, n_mat, fallback_material, report)
    lights = []
    for light in scene.every_light:
        if not np.any(np.asarray(light.color, np.float64) * float(light.power_w) != 0.0):
            continue  # a light animated to zero power costs no rays
        m = np.asarray(light.matrix, np.float64).copy()
        m[:3, 3] -= origin
        moved = replace(light, matrix=m)
        if light.type == LightType.SPHERE:
            sane = np.isfinite(light.radius_m) and light.radius_m > 0.0
            sane = sane and np.isfinite(np.asarray(light.color, np.float64) * light.power_w).all()
            if not sane:
                report.add(
                    "bad_light",
                    1,
                    f"light '{light.name}': a sphere light's radius or "
                    "radiance is not a positive finite number; dropped",
                )
                continue
        if light.type == LightType.MESH:
            emitting, radiance = _emitting_triangles(light, report)
            if emitting.shape[0] == 0:
                continue
            moved = replace(  # the source rows are the sync's business, not the tracer's
                moved,
                triangles=emitting - origin,
                triangle_radiance=radiance,
                triangle_material=None,
            )
        lights.append(moved)
    return SceneGeometry(origin, triangles, spheres, lights, report, counts)


MAX_EMITTER_AREA = 1e30  # m^2 (twice the area): larger triangles are dropped, as are
MAX_RADIANCE = 1e30  # W/(m^2 sr): brighter ones, so sums of power stay finite


def _emitting_triangles(
    light: Light, report: ValidationReport
) -> tuple[np.ndarray, np.ndarray | None]:
    """A mesh light's triangles (k, 3, 3) and per-triangle radiance (k, 3) (or None) without
    the non-finite, zero-area, dark and absurd (area or radiance beyond any scene's, where
    the sampling's running power sum would overflow) triangles."""
    triangles = np.asarray(
        np.zeros((0, 3, 3)) if light.triangles is None else light.triangles, np.float64
    ).reshape(-1, 3, 3)
    radiance = light.triangle_radiance
    with np.errstate(invalid="ignore", over="ignore", under="ignore"):
        twice_area = length(
            cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
        )
        finite = np.isfinite(triangles).all(axis=(1, 2)) & np.isfinite(twice_area)
        keep = finite & (twice_area > 0.0) & (twice_area < MAX_EMITTER_AREA)
    if radiance is not None:
        radiance = np.asarray(radiance, np.float64).reshape(-1, 3)
        if radiance.shape[0] != triangles.shape[0]:
            raise SceneError(
                f"light '{light.name}': {radiance.shape[0]} radiances for "
                f"{triangles.shape[0]} triangles"
            )
        sane = np.isfinite(radiance).all(axis=1) & (radiance >= 0.0).all(axis=1)
        keep &= sane & (radiance.max(axis=1) > 0.0) & (radiance.max(axis=1) < MAX_RADIANCE)
    report.add(
        "bad_emitter",
        (~keep).sum(),
        f"light '{light.name}': {(~keep).sum()} non-finite, zero-area or dark emitting "
        "triangles dropped",
    )
    return triangles[keep], None if radiance is None else radiance[keep]


def is_closed(triangles: np.ndarray) -> bool:
    """Whether every edge of the indexed triangles (m, 3) is shared by exactly two of them."""
    tris = np.asarray(triangles, np.int64).reshape(-1, 3)
    if tris.shape[0] < 4:
        return False
    a = np.concatenate([tris[:, 0], tris[:, 1], tris[:, 2]])
    b = np.concatenate([tris[:, 1], tris[:, 2], tris[:, 0]])
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    keys = np.sort(lo * (int(hi.max()) + 1) + hi)
    starts = np.flatnonzero(np.concatenate([[True], keys[1:] != keys[:-1], [True]]))
    return bool((np.diff(starts) == 2).all())


def _bake_mesh(
    mesh, undisplaced, origin, n_mat, fallback_material, transmits, report, scene, coordinates
) -> dict | None:
    verts = np.asarray(mesh.vertices, np.float64).reshape(-1, 3)
    tris = np.asarray(mesh.triangles, np.int64).reshape(-1, 3)
    if tris.shape[0] == 0:
        return None
    keep = triangle_mask(mesh.name, verts, tris, report)
    kept_all = bool(keep.all())  # then the arrays as they are: a million triangles, no copy
    if not kept_all:
        tris = tris[keep]
    mat = np.asarray(mesh.material_ids, np.int64).reshape(-1)
    if mat.shape[0] != keep.shape[0]:
        report.add(
            "material_count",
            1,
            f"mesh '{mesh.name}': {mat.shape[0]} material indices for {keep.shape[0]} "
            "triangles; all use material 0",
        )
        mat = np.zeros(keep.shape[0], np.int64)
    mat = _remap_materials(mat[keep], n_mat, fallback_material, report, f"mesh '{mesh.name}'")
    known = mat < n_mat
    closed = bool(transmits[mat[known]].any()) and is_closed(tris)
    corners = None
    if mesh.corner_normals is not None:
        corners = np.asarray(mesh.corner_normals, np.float64).reshape(-1, 3, 3)
        corners = corners if kept_all else corners[keep]
        bad = ~finite_nonzero(corners)
        report.add(
            "bad_normal",
            bad.sum(),
            f"mesh '{mesh.name}': {bad.sum()} zero-length or non-finite corner normals replaced by face normals",
        )
        if bad.any():  # NaN corners take the face normal when triangles are joined
            corners = corners.copy()
            corners[bad] = np.nan
    kinds = kinds_read(mat[known], scene.materials, scene.textures) | coordinates
    kinds -= PER_HIT  # read from the hits themselves, nothing to bake
    coords = {kind: corner_coordinates(mesh, kind, tris, keep) for kind in kinds - PER_OBJECT}
    frames = _tangent_frames(mesh, mat[known], scene.materials, keep, verts, tris, corners)
    displacing = scene.materials.bends_by_displacement[mat[known]]
    scaled, before = False, None  # only where a material bends normals by displacement
    if displacing.any():
        both = displacing & (
            scene.materials.displacement_method[mat[known]] == DisplacementMethod.BOTH
        )
        # how far the object's scale carries a height along the normal: read by object-space
        # displacement, and by Displacement and Bump, whose bump Cycles makes in object space
        scaled = bool((displacing & scene.materials.displacement_object[mat[known]]).any())
        scaled = scaled or bool(both.any())
        if undisplaced is not None and both.any():
            before = undisplaced[tris]  # the triangles before true displacement, object space
    out_g: list[np.ndarray] = []
    out_s: list[np.ndarray] = []
    out_u: list[np.ndarray] = []
    out_uo: list[np.ndarray] = []
    out_v, out_c, out_m, out_o, out_i, out_k = [], [], [], [], [], []
    out_p, out_x = [], []  # each instance's placed vertices, its triangles' rows of them
    placed_count = 0
    count = len(np.asarray(mesh.instances).reshape(-1, 4, 4))
    instance_objects = _per_instance(mesh.instance_objects, count, -1)
    pass_indices = _per_instance(mesh.instance_pass_index, count, 0)
    crypto = _crypto_ids(mesh.instance_crypto, count)
    infos = _object_info(mesh.instance_info, count)
    out_t: dict = {kind: [] for kind in kinds}
    dropped = 0
    for matrix, linked, pass_index, ids, info in zip(
        np.asarray(mesh.instances, np.float64).reshape(-1, 4, 4),
        instance_objects,
        pass_indices,
        crypto,
        infos,
        strict=True,
    ):
        m = matrix.copy()
        m[:3, 3] -= origin
        mirrored = np.linalg.det(m[:3, :3]) < 0.0
        # the vertices placed once, then gathered per corner (a vertex has several corners)
        with np.errstate(over="ignore", invalid="ignore"):  # NaN vertices: dropped triangles'
            points = apply_point(m, verts)
            index = _outward(tris, mirrored)
            points32 = points.astype(np.float32)  # exactly what Embree will see
            world32 = points32[index]
            placed = ~degenerate_mask(world32)
        dropped += int((~placed).sum())
        kept = int(placed.sum())
        pick = slice(None) if kept == placed.shape[0] else placed  # all kept: views, no copies
        out_v.append(world32[pick])
        out_p.append(points32)
        out_x.append(index[pick] + placed_count)
        placed_count += points32.shape[0]
        out_m.append(mat[pick])
        out_o.append(np.full(kept, linked, np.int32))
        out_i.append(np.full(kept, pass_index, np.int32))
        out_k.append(np.broadcast_to(ids, (kept, 2)))
        for kind, corner in coords.items():
            out_t[kind].append(_outward(corner, mirrored)[pick])
        for kind in kinds & PER_OBJECT:  # one value over the whole instance
            value = per_object(kind, info[None], matrix[None, :3, 3])[0]
            out_t[kind].append(np.broadcast_to(value, (kept, 3, 3)))
        surface = None  # the surface the bump is made on: before true displacement
        if before is not None:
            surface = _outward(apply_point(m, before.reshape(-1, 3)).reshape(-1, 3, 3), mirrored)
            out_u.append(surface[pick])
            if TextureCoordinates.OBJECT in coords:
                out_uo.append(_outward(before, mirrored)[pick])
        if scaled:
            if surface is None:  # the placed corners, float64 (made only where needed)
                surface = points[index]
            face = normalize(cross(surface[:, 1] - surface[:, 0], surface[:, 2] - surface[:, 0]))
            out_s.append(length(face @ m[:3, :3])[pick])
        normal_matrix = cofactor_matrix(m[:3, :3])
        if frames is not None:
            out_g.append(_placed_frames(frames, normal_matrix, mirrored)[pick])
        if corners is not None:
            c = corners  # normalised when the triangles are joined: a uniform scale can stay
            if not _scales_uniformly(normal_matrix):
                c = apply_linear(normal_matrix, corners.reshape(-1, 3)).reshape(-1, 3, 3)
            out_c.append(_outward(c, mirrored)[pick])
    report.add(
        "zero_area",
        dropped,
        f"mesh '{mesh.name}': {dropped} zero-area triangles dropped",
    )
    if not out_v:  # no instances
        return None
    vertices = np.concatenate(out_v)
    if vertices.shape[0] == 0:
        return None
    vis = {
        "camera": mesh.visible_to_camera,
        "shadow": mesh.casts_shadows,
        "reflection": mesh.visible_to_glossy,
        "refraction": mesh.visible_to_transmission,
    }
    return {
        "vertices": vertices,
        "points": np.concatenate(out_p),
        "corner_index": np.concatenate(out_x),
        "corners": np.concatenate(out_c) if corners is not None else None,
        "material_ids": np.concatenate(out_m),
        "visible": {k: np.full(vertices.shape[0], bool(v)) for k, v in vis.items()},
        "closed": closed,
        "texcoords": {kind: np.concatenate(parts) for kind, parts in out_t.items()},
        "tangents": np.concatenate(out_g) if out_g else None,
        "normal_scale": np.concatenate(out_s) if out_s else None,
        "undisplaced": np.concatenate(out_u) if out_u else None,
        "undisplaced_object": np.concatenate(out_uo) if out_uo else None,
        "objects": np.concatenate(out_o),
        "pass_index": np.concatenate(out_i),
        "crypto": np.concatenate(out_k),
    }


def _outward(per_corner: np.ndarray, mirrored: bool) -> np.ndarray:
    """Per-corner values (m, 3, ...) in the corner order that keeps a placed triangle's
    winding outward: a mirrored instance swaps its last two corners."""
    return per_corner[:, [0, 2, 1]] if mirrored else per_corner


def _scales_uniformly(linear: np.ndarray) -> bool:
    """Whether a 3x3 is a positive multiple of the identity (it leaves directions be)."""
    return bool(linear[0, 0] > 0.0 and np.array_equal(linear, np.eye(3) * linear[0, 0]))


def _crypto_ids(values: np.ndarray | None, count: int) -> np.ndarray:
    """(count, 2) float32 Cryptomatte object and asset ids per instance (0 where none)."""
    if values is None:
        return np.zeros((count, 2), np.float32)
    return np.asarray(values, np.float32).reshape(-1, 2)


def _object_info(values: np.ndarray | None, count: int) -> np.ndarray:
    """(count, 4) Object Info rows (random number, colour), 0 and white where none."""
    if values is None:
        return np.broadcast_to(NO_INFO, (count, 4))
    return np.asarray(values, np.float64).reshape(-1, 4)


def _per_instance(values: np.ndarray | None, count: int, default: int) -> np.ndarray:
    """(count,) int32 per-instance numbers, ``default`` for each where none are given."""
    if values is None:
        return np.full(count, default, np.int32)
    return np.asarray(values, np.int32).reshape(-1)


def _concatenate(parts: list[dict]) -> Triangles:
    if not parts:
        empty = np.zeros((0, 3, 3))
        return Triangles(
            empty.astype(np.float32),
            np.zeros((0, 3), np.float32),
            np.zeros((0, 3)),
            empty,
            np.zeros(0, bool),
            np.zeros(0, np.int32),
            {k: np.zeros(0, bool) for k in VISIBILITY_KINDS},
            np.zeros(0, bool),
        )
    v32 = np.concatenate([p["vertices"] for p in parts]).astype(np.float32, copy=False)
    corner0 = v32[:, 0].astype(np.float64)  # edges in float64, without a float64 copy of all
    face_n = normalize(
        cross(v32[:, 1].astype(np.float64) - corner0, v32[:, 2].astype(np.float64) - corner0)
    )
    del corner0
    spans = _spans(parts)
    if len(parts) == 1 and parts[0]["corners"] is not None:  # one smooth mesh: no copy
        c, smooth = _corner_normals(parts[0]["corners"], face_n)
    else:
        c = np.empty((v32.shape[0], 3, 3))
        c[:] = face_n[:, None, :]  # flat triangles shade with their face normal
        smooth = np.zeros(v32.shape[0], bool)
        for p, rows in zip(parts, spans, strict=True):
            if p["corners"] is not None:
                c[rows], smooth[rows] = _corner_normals(p["corners"], face_n[rows])
    visible = {k: np.concatenate([p["visible"][k] for p in parts]) for k in VISIBILITY_KINDS}
    mat = np.concatenate([p["material_ids"] for p in parts]).astype(np.int32)
    closed = np.concatenate([np.full(p["vertices"].shape[0], p["closed"]) for p in parts])
    kinds = {kind for p in parts for kind in p["texcoords"]}
    texcoords = {kind: _joined([p["texcoords"].get(kind) for p in parts], spans) for kind in kinds}
    tangents = _joined([p["tangents"] for p in parts], spans)
    normal_scale = _joined([p["normal_scale"] for p in parts], spans)
    undisplaced = _joined([p["undisplaced"] for p in parts], spans)
    undisplaced_object = _joined([p["undisplaced_object"] for p in parts], spans)
    objects = np.concatenate([p["objects"] for p in parts])
    pass_index = np.concatenate([p["pass_index"] for p in parts])
    crypto = np.concatenate([p["crypto"] for p in parts])
    offsets = np.cumsum([0] + [p["points"].shape[0] for p in parts[:-1]])
    corner_index = np.concatenate(
        [p["corner_index"] + offset for p, offset in zip(parts, offsets, strict=True)]
    ).astype(np.int32)
    return Triangles(
        v32,
        vertex_extent(v32),
        face_n,
        c,
        smooth,
        mat,
        visible,
        closed,
        texcoords,
        tangents,
        objects if (objects >= 0).any() else None,
        pass_index if pass_index.any() else None,
        crypto if crypto.any() else None,
        normal_scale,
        undisplaced,
        undisplaced_object,
        np.concatenate([p["points"] for p in parts]),
        corner_index,
    )


def _tangent_frames(
    mesh, mesh_materials, materials, keep, verts, tris, corners
) -> np.ndarray | None:
    """Object-space corner frames (m, 3, 9) of the kept triangles when a material of the
    mesh has a normal map, else None: tangent T, bitangent B = s (N x T) and normal N (the
    corner normal, or the face normal where flat). Zero T and B where the mesh has no
    tangents: such hits keep their normal."""
    if not (materials.normal_texture[np.unique(mesh_materials)] >= 0).any():
        return None
    obj_tri = verts[tris]  # (m, 3, 3) the kept triangles' corners, object space
    face = cross(obj_tri[:, 1] - obj_tri[:, 0], obj_tri[:, 2] - obj_tri[:, 0])
    normal = np.repeat(normalize(face)[:, None, :], 3, axis=1)
    if corners is not None:
        normal = np.where(np.isfinite(corners), corners, normal)
    frames = np.zeros((obj_tri.shape[0], 3, 9))
    frames[..., 6:] = normal
    if mesh.corner_tangents is not None:
        given = np.asarray(mesh.corner_tangents, np.float64).reshape(-1, 3, 4)[keep]
        frames[..., :3] = given[..., :3]
        frames[..., 3:6] = given[..., 3:4] * cross(normal, given[..., :3])
    return frames


def _placed_frames(frames: np.ndarray, normal_matrix: np.ndarray, mirrored: bool) -> np.ndarray:
    """One instance's corner frames (m, 3, 6): T and B carried by its ``normal_matrix``, as
    Cycles transforms a normal-mapped normal built in object space, and divided by the
    length the corner normal gets, so that with the unit world normal they still combine
    into the transformed object-space normal (scale and shear included)."""
    n = frames.shape[0]
    moved = [
        apply_linear(normal_matrix, frames[..., k : k + 3].reshape(-1, 3)).reshape(n, 3, 3)
        for k in (0, 3, 6)
    ]
    stretch = length(moved[2])[..., None]
    safe = np.where(stretch > 0.0, stretch, 1.0)
    placed = np.concatenate([moved[0] / safe, moved[1] / safe], axis=2)
    return placed[:, [0, 2, 1]] if mirrored else placed


def _spans(parts: list[dict]) -> list[slice]:
    """The rows of the joined triangle table each baked mesh takes, in order."""
    ends = np.cumsum([p["vertices"].shape[0] for p in parts])
    return [slice(int(end - p["vertices"].shape[0]), int(end)) for p, end in zip(parts, ends)]


def _joined(blocks: list[np.ndarray | None], spans: list[slice]) -> np.ndarray | None:
    """Per-triangle blocks of the meshes that have one, in one float32 table over all the
    triangles (zero on the rows of meshes without); None when no mesh has one."""
    present = [block for block in blocks if block is not None]
    if not present:
        return None
    out = np.zeros((spans[-1].stop, *present[0].shape[1:]), np.float32)
    for block, rows in zip(blocks, spans, strict=True):
        if block is not None:
            out[rows] = block
    return out


def _corner_normals(corners: np.ndarray, face_n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit corner normals (n, 3, 3) on the side of their faces' normals ``face_n`` (n, 3),
    the face normal where a corner's is missing or zero, and which triangles are smooth
    (a corner normal more than 1e-7 from the face normal). Component by component: numpy
    reduces axes of three slowly."""
    face = face_n[:, None, :]
    square = dot(corners, corners)
    valid = (square > 0.0) & (square < np.inf)  # NaN fails both
    unit = divide(corners, np.sqrt(np.where(valid, square, 1.0)))
    c = unit if valid.all() else select(valid, unit, face)
    # A corner normal on the far side of the face would turn shading inside out.
    behind = dot(c, face) < 0.0
    if behind.any():
        c = select(behind, -c, c)
    deviation = np.abs(c[..., 0] - face[..., 0])
    for k in (1, 2):
        np.maximum(deviation, np.abs(c[..., k] - face[..., k]), out=deviation)
    most = np.maximum(np.maximum(deviation[:, 0], deviation[:, 1]), deviation[:, 2])
    return c, ~(most < 1e-7)


def _bake_spheres(scene: Scene, origin, n_mat, fallback_material, report) -> SphereTable:
    s = scene.spheres
    centers = np.asarray(s.centers, np.float64).reshape(-1, 3)
    radii = np.asarray(s.radii, np.float64).reshape(-1)
    mat = np.asarray(s.material_ids, np.int64).reshape(-1)
    ok = np.isfinite(centers).all(axis=1) & np.isfinite(radii) & (radii > 0.0)
    report.add(
        "bad_sphere",
        (~ok).sum(),
        f"{(~ok).sum()} spheres with a non-positive or non-finite radius or centre dropped",
    )
    mat = _remap_materials(mat[ok], n_mat, fallback_material, report, "spheres")
    flags = {
        "camera": s.visible_to_camera,
        "shadow": s.casts_shadows,
        "reflection": s.visible_to_glossy,
        "refraction": s.visible_to_transmission,
    }
    visible = {}
    for kind, flag in flags.items():
        mask = np.ones(ok.shape[0], bool) if flag is None else np.asarray(flag, bool).reshape(-1)
        if mask.shape[0] != ok.shape[0]:
            raise SceneError(
                f"{mask.shape[0]} {kind} visibility flags for {ok.shape[0]} analytic spheres"
            )
        visible[kind] = mask[ok]
    to_object, spaces, frame_of = _sphere_frames(s, centers, radii, origin)
    objects = None if s.objects is None else np.asarray(s.objects, np.int32).reshape(-1)[ok]
    pass_index = _per_instance(s.pass_index, ok.shape[0], 0)[ok]
    crypto = _crypto_ids(s.crypto, ok.shape[0])[ok]
    info = _object_info(s.info, ok.shape[0])[ok]
    return SphereTable(
        centers[ok] - origin,
        radii[ok],
        mat,
        visible,
        to_object,
        spaces,
        frame_of[ok],
        objects,
        pass_index if pass_index.any() else None,
        crypto if crypto.any() else None,
        np.array(info),
        centers[ok],
    )


def _sphere_frames(
    s, centers: np.ndarray, radii: np.ndarray, origin: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Camera-relative world-to-object matrices (f, 4, 4) and texture spaces (f, 2, 3) of
    the spheres' frames, and the frame (k,) of each sphere: one frame per sphere, or those
    ``frame_index`` picks. A frame is its object's where given and invertible, else (and
    without matrices) each sphere's centre and radius; the unit cube without spaces."""
    k = radii.shape[0]
    shared = s.frame_index is not None and s.object_matrices is not None
    frame_of = np.arange(k, dtype=np.int32)
    if shared:
        frame_of = np.asarray(s.frame_index, np.int32).reshape(-1)
        if frame_of.shape[0] != k:
            raise SceneError(f"{frame_of.shape[0]} frame indices for {k} analytic spheres")
    given = None if s.object_matrices is None else np.asarray(s.object_matrices, np.float64)
    f = given.reshape(-1, 4, 4).shape[0] if shared else k
    if shared and k and not ((frame_of >= 0) & (frame_of < f)).all():
        raise SceneError(f"a frame index out of range for {f} sphere frames")
    matrices = np.tile(np.eye(4), (f, 1, 1))
    if not shared:  # each sphere's centre and radius, unless its object's matrix is usable
        sane = np.isfinite(radii) & (radii > 0.0)
        matrices[:, :3, :3] *= np.where(sane, radii, 1.0)[:, None, None]
        matrices[:, :3, 3] = np.where(np.isfinite(centers), centers, 0.0)
    if given is not None:
        given = given.reshape(-1, 4, 4)
        if given.shape[0] != f:
            raise SceneError(f"{given.shape[0]} object matrices for {f} analytic spheres")
        with np.errstate(invalid="ignore", over="ignore"):
            usable = np.isfinite(given).all(axis=(1, 2)) & (
                np.abs(np.linalg.det(np.where(np.isfinite(given), given, 0.0)[:, :3, :3])) > 1e-300
            )
        matrices[usable] = given[usable]
    matrices[:, :3, 3] -= origin
    spaces = np.tile(np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]]), (f, 1, 1))
    if s.texture_spaces is not None:
        spaces = np.asarray(s.texture_spaces, np.float64).reshape(-1, 2, 3)
        if spaces.shape[0] != f:
            raise SceneError(f"{spaces.shape[0]} texture spaces for {f} analytic spheres")
    return np.linalg.inv(matrices), spaces, frame_of


def _remap_materials(mat, n_mat, fallback_material, report, what: str) -> np.ndarray:
    """Material rows with out-of-range indices sent to the fallback row (and reported)."""
    bad = (mat < 0) | (mat >= n_mat)
    report.add(
        "bad_material",
        bad.sum(),
        f"{what}: {bad.sum()} with a material index out of range use the default material",
    )
    return np.where(bad, fallback_material, mat).astype(np.int32)
