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
    corner_tangents: np.ndarray | None = None  # (m, 3, 4) tangent + bitangent sign, when asked
    # (m, 3, 3) float32 linear RGB of the render colour attribute, when asked for and present
    corner_colors: np.ndarray | None = None
    # (m, 3, 4) float32 Hair Info per corner of a hair tube (tracer.scene.Mesh.corner_hair)
    corner_hair: np.ndarray | None = None
    # (m,) bool the triangle's face is shaded smooth, where the mesh has normals and some
    # face is flat (None: all smooth, or no normals)
    smooth: np.ndarray | None = None
    # the normals are Blender's per face corner (its Corner domain: sharp edges, smooth by
    # angle, custom normals), not one per vertex
    split_normals: bool = False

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


def mesh_arrays(
    mesh,
    with_uvs: bool = False,
    original=None,
    with_tangents: bool = False,
    notes: list[str] | None = None,
    colors: str | None = None,
) -> MeshArrays:
    """Arrays of an (evaluated) Mesh: positions, loop triangles, material slots, normals,
    its texture space and, ``with_uvs``, the render UV map per triangle corner.

    With the ``original`` (undeformed) Mesh, generated coordinates come from it, as in
    Cycles: its texture space, and its positions when the vertices still correspond (shape
    keys, armatures and other deformations keep the count). ``with_tangents`` adds the
    render UV map's tangents per corner (see :func:`corner_tangents`), ``colors`` (a name,
    or "" for the render one) a colour attribute per corner (its linear colours, of points,
    corners or faces; none when the mesh has no such attribute).

    Normals follow ``mesh.normals_domain`` as Cycles does: FACE is flat (None), POINT uses
    vertex normals, CORNER uses corner normals, which carry sharp edges, smooth-by-angle and
    custom normals.
    """
    n, m = len(mesh.vertices), len(mesh.loop_triangles)
    vertices = _get(mesh.vertices, "co", n, 3, np.float32).astype(np.float64)
    triangles = _get(mesh.loop_triangles, "vertices", m, 3, np.int32)
    material_index = _get(mesh.loop_triangles, "material_index", m, 1, np.int32)
    domain = getattr(mesh, "normals_domain", "CORNER")
    uv_layer = mesh.uv_layers.active_render if with_uvs and m else None
    colors = _color_attribute(mesh, colors) if colors is not None and m else None
    by_corner = m > 0 and domain not in {"FACE", "POINT"}
    loops = None  # each triangle's corners (loops), read once where normals or UVs need them
    if by_corner or uv_layer is not None or colors is not None:
        loops = _get(mesh.loop_triangles, "loops", m, 3, np.int32)
    if domain == "FACE" or m == 0:
        normals = None
    elif domain == "POINT":
        normals = _get(mesh.vertex_normals, "vector", n, 3, np.float32)[triangles]
    else:
        corners = _get(mesh.corner_normals, "vector", len(mesh.corner_normals), 3, np.float32)
        normals = corners[loops]
    smooth = None
    if normals is not None:
        smooth = _get(mesh.loop_triangles, "use_smooth", m, 1, bool)
        smooth = None if smooth.all() else smooth
    corner_uvs = None
    if uv_layer is not None:
        corner_uvs = _get(uv_layer.uv, "vector", len(uv_layer.uv), 2, np.float32)[loops]
    corner_colors = None
    if colors is not None:
        rgba = _attribute_rgb(colors)
        if colors.domain == "POINT":
            corner_colors = rgba[triangles]
        elif colors.domain == "FACE":
            faces = _get(mesh.loop_triangles, "polygon_index", m, 1, np.int32)
            corner_colors = np.repeat(rgba[faces][:, None], 3, axis=1)
        else:
            corner_colors = rgba[loops]
    space_of = mesh if original is None else original
    undeformed = None
    if original is not None and len(original.vertices) == n:
        undeformed = _get(original.vertices, "co", n, 3, np.float32).astype(np.float64)
    tangents = None
    if with_tangents and uv_layer is not None:
        tangents = corner_tangents(mesh, uv_layer, loops, vertices, triangles, corner_uvs, notes)
    return MeshArrays(
        vertices=vertices,
        triangles=triangles,
        material_index=material_index,
        corner_normals=None if normals is None else normals.astype(np.float64),
        corner_uvs=corner_uvs,
        corner_tangents=tangents,
        corner_colors=corner_colors,
        smooth=smooth,
        split_normals=normals is not None and domain not in {"FACE", "POINT"},
        texture_space=(np.array(space_of.texspace_location), np.array(space_of.texspace_size)),
        undeformed=undeformed,
    )


# attribute data types read as colours (an Attribute node): the property holding each
# element's value and its width; a float is a grey, a 2D vector (x, y, 0)
ATTRIBUTE_VALUES = {
    "FLOAT_COLOR": ("color", 4),
    "BYTE_COLOR": ("color", 4),
    "FLOAT_VECTOR": ("vector", 3),
    "FLOAT2": ("vector", 2),
    "FLOAT": ("value", 1),
}


def _color_attribute(mesh, name: str):
    """The mesh's attribute ``name`` ("" for its render colour attribute) of a type read as
    a colour (``ATTRIBUTE_VALUES``) on points, corners or faces, or None."""
    if name:
        colors = mesh.attributes.get(name)
    else:
        attributes = mesh.color_attributes
        index = attributes.render_color_index
        colors = attributes[index] if 0 <= index < len(attributes) else None
    if colors is None or colors.data_type not in ATTRIBUTE_VALUES:
        return None
    return colors if colors.domain in {"POINT", "CORNER", "FACE"} else None


def _attribute_rgb(attribute) -> np.ndarray:
    """(k, 3) float32 of an attribute's elements as colours: RGB, XYZ, (x, y, 0) or a grey."""
    prop, width = ATTRIBUTE_VALUES[attribute.data_type]
    values = _get(attribute.data, prop, len(attribute.data), width, np.float32)
    if width == 1:
        return np.repeat(values.reshape(-1, 1), 3, axis=1)
    if width == 2:
        return np.concatenate([values, np.zeros((len(values), 1), np.float32)], axis=1)
    return values[:, :3]


def corner_tangents(
    mesh,
    uv_layer,
    loops: np.ndarray,
    vertices: np.ndarray,
    triangles: np.ndarray,
    corner_uvs: np.ndarray,
    notes: list[str] | None,
) -> np.ndarray:
    """Tangents of the UV map per triangle corner (m, 3, 4): unit tangent and bitangent
    sign, object space. Blender's MikkTSpace tangents (what Cycles uses) where the mesh has
    only triangles and quads; otherwise each triangle's own, from its UV derivatives.
    ``loops`` (m, 3) are the triangles' corners."""
    m = len(triangles)
    try:
        mesh.calc_tangents(uvmap=uv_layer.name)
    except RuntimeError as error:  # n-gons: MikkTSpace needs triangles and quads
        if notes is not None:
            notes.append(f"mesh '{mesh.name}': per-triangle tangents for its normal map ({error})")
        return face_tangents(vertices, triangles, corner_uvs)
    count = len(mesh.loops)
    tangent = _get(mesh.loops, "tangent", count, 3, np.float32)
    sign = _get(mesh.loops, "bitangent_sign", count, 1, np.float32)
    out = np.empty((m, 3, 4))
    out[..., :3], out[..., 3] = tangent[loops], sign[loops]
    return out


def face_tangents(vertices: np.ndarray, triangles: np.ndarray, uvs: np.ndarray) -> np.ndarray:
    """Each triangle's tangent (d position / d u) and bitangent sign (whether d position /
    d v lies on the normal's left of it), repeated at its corners (m, 3, 4)."""
    p = vertices[triangles]
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    d1, d2 = uvs[:, 1] - uvs[:, 0], uvs[:, 2] - uvs[:, 0]
    det = d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1]
    scale = np.linalg.norm(d1, axis=1) * np.linalg.norm(d2, axis=1)
    mapped = np.abs(det) > 1e-9 * scale  # collinear UVs give no frame: the normal stays
    safe = np.where(mapped, det, 1.0)[:, None]
    tangent = (e1 * d2[:, 1:2] - e2 * d1[:, 1:2]) / safe
    bitangent = (e2 * d1[:, 0:1] - e1 * d2[:, 0:1]) / safe
    length = np.linalg.norm(tangent, axis=1, keepdims=True)
    usable = mapped[:, None] & (length > 0.0)
    tangent = np.where(usable, tangent / np.where(usable, length, 1.0), 0.0)
    normal = np.cross(e1, e2)
    sign = np.where((np.cross(normal, tangent) * bitangent).sum(axis=1) < 0.0, -1.0, 1.0)
    out = np.zeros((len(triangles), 3, 4))
    out[..., :3] = tangent[:, None, :]
    out[..., 3] = sign[:, None]
    return out
