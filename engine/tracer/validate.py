"""Scene validation: clear errors for what cannot render, counted clean-ups for the rest."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field, fields

import numpy as np

from .color_nodes import (
    BLENDS,
    CLAMP_TYPES,
    COLOR_INPUTS,
    COLOR_MODES,
    COMBINE_MODES,
    LAYER_WEIGHT_OUTPUTS,
    MAP_RANGE_MODES,
    MAPPING_TYPES,
    MATH_OPERATIONS,
    ROTATE_TYPES,
    VECTOR_OPERATIONS,
    WHITE_NOISE_OUTPUTS,
    ColorNode,
)
from .errors import SceneError
from .scene import Projection, Scene
from .textures import ColorOp, ImageTexture, Texture, leaves, nodes
from .vec import cross, finite_nonzero


@dataclass
class ValidationReport:
    """What was cleaned up, as counts and one line per finding."""

    counts: dict[str, int] = field(default_factory=dict)
    messages: list[str] = field(default_factory=list)

    def add(self, key: str, count: int, message: str) -> None:
        if count:
            self.counts[key] = self.counts.get(key, 0) + int(count)
            self.messages.append(message)


def check_scene(scene: Scene) -> None:
    """Raise :class:`SceneError` for input that has no sensible clean-up."""
    cam = scene.camera
    m = np.asarray(cam.matrix, np.float64)
    if m.shape != (4, 4) or not np.isfinite(m).all():
        raise SceneError("camera transform is not a finite 4x4 matrix")
    if abs(np.linalg.det(m[:3, :3])) < 1e-300:
        raise SceneError("camera transform is singular (zero scale)")
    if not (cam.clip_end > cam.clip_start):
        raise SceneError(f"camera clip end {cam.clip_end} must exceed clip start {cam.clip_start}")
    if cam.projection == Projection.PERSPECTIVE and not (cam.lens_mm > 0 and cam.clip_start > 0):
        raise SceneError("perspective camera needs a positive focal length and clip start")
    if cam.projection == Projection.PANORAMIC and not cam.clip_start >= 0:
        raise SceneError("panoramic camera needs a clip start of 0 or more")
    if cam.projection == Projection.ORTHOGRAPHIC and not cam.ortho_scale > 0:
        raise SceneError("orthographic camera needs a positive orthographic scale")
    dof = cam.depth_of_field
    if dof is not None:
        if not (np.isfinite(dof.radius) and dof.radius >= 0.0):
            raise SceneError(f"depth of field: aperture radius {dof.radius} must be 0 or more")
        if dof.radius > 0.0 and not (np.isfinite(dof.focus_distance) and dof.focus_distance > 0):
            raise SceneError(
                f"depth of field: focus distance {dof.focus_distance} must be positive"
            )
        if not (np.isfinite(dof.ratio) and dof.ratio > 0.0 and np.isfinite(dof.rotation)):
            raise SceneError("depth of field: aperture ratio must be positive, rotation finite")
    if len(scene.materials) == 0:
        raise SceneError("the materials table is empty")
    for name in ("transmission", "reflection_tint", "emission_mean"):
        tint = np.asarray(getattr(scene.materials, name), np.float64)
        if tint.shape != (len(scene.materials), 3) or not (np.isfinite(tint) & (tint >= 0)).all():
            raise SceneError(f"a material's {name} is not a finite, non-negative colour")
    _check_textures(scene)
    _check_linking(scene)
    for light in scene.every_light:
        if not np.isfinite(np.asarray(light.matrix, np.float64)).all():
            raise SceneError(f"light '{light.name}' has a non-finite transform")


def _check_textures(scene: Scene) -> None:
    """Raise :class:`SceneError` for a texture that cannot be looked up, or a material that
    refers to a texture the scene does not have."""
    count = len(scene.textures)
    materials = scene.materials
    for column in materials.texture_columns():
        texture = np.asarray(column).reshape(-1)
        bad = (texture < -1) | (texture >= count)
        if texture.shape[0] != len(scene.materials) or bad.any():
            raise SceneError(f"a material refers to a texture the scene's {count} do not include")
    mixed = np.asarray(materials.mix_rows)
    if mixed.shape != (len(materials), 2) or ((mixed < 0) | (mixed >= len(materials))).any():
        raise SceneError("a material mixes rows the materials table does not have")
    strengths = (
        materials.normal_strength,
        materials.bump_strength,
        materials.bump_distance,
        materials.displacement_scale,
    )
    if not all(np.isfinite(np.asarray(s, np.float64)).all() for s in strengths):
        raise SceneError(
            "a material's normal or bump map strength or displacement scale is not a finite number"
        )
    world_texture = scene.world.background_texture
    for node in [*scene.textures, *([world_texture] if world_texture is not None else [])]:
        _check_color_nodes(node)
        for tex in leaves(node):
            _check_base_texture(tex)


def _check_base_texture(tex) -> None:
    """Raise :class:`SceneError` for an image, checker or procedural texture that cannot be
    looked up."""
    mapping = np.asarray(tex.mapping, np.float64)
    if mapping.shape != (4, 4) or not np.isfinite(mapping).all():
        raise SceneError(f"texture '{tex.name}': mapping is not a finite 4x4 matrix")
    if isinstance(tex, ImageTexture):
        values = np.asarray(tex.pixels)
        if values.ndim != 3 or values.shape[2] != 3 or 0 in values.shape:
            raise SceneError(f"texture '{tex.name}': pixels must be (h, w, 3), h, w >= 1")
        if values.dtype not in (np.float32, np.float64, np.uint8):
            raise SceneError(f"texture '{tex.name}': pixels must be float or uint8")
    else:
        values = _parameters(tex)
    if not np.isfinite(values).all():
        raise SceneError(f"texture '{tex.name}' holds values that are not finite numbers")


def _parameters(texture) -> np.ndarray:
    """The numbers a checker's or procedural texture's parameters hold (its colours and
    scalars; not its flags, coordinate kind or mapping), float64."""
    numbers = []
    for item in fields(texture):
        value = getattr(texture, item.name)
        if isinstance(value, tuple):
            numbers += value
        elif isinstance(value, (int, float)) and not isinstance(value, (bool, enum.Enum)):
            numbers.append(value)
    return np.array(numbers, np.float64)


def _check_linking(scene: Scene) -> None:
    """Raise :class:`SceneError` for light-linking numbers, pass indices, Cryptomatte ids,
    Object Info rows or masks of the wrong shape, or not finite."""
    fields = (
        ("light-linking number", "objects", 1),
        ("pass index", "pass_index", 1),
        ("pair of Cryptomatte ids", "crypto", 2),
        ("Object Info row", "info", 4),
    )
    for what, field_name, width in fields:
        for mesh in scene.meshes:
            numbers = getattr(mesh, f"instance_{field_name}")
            count = np.asarray(mesh.instances).reshape(-1, 4, 4).shape[0]
            if numbers is not None and np.asarray(numbers).size != count * width:
                raise SceneError(f"mesh '{mesh.name}': one {what} per instance")
            if numbers is not None and not np.isfinite(np.asarray(numbers, np.float64)).all():
                raise SceneError(f"mesh '{mesh.name}': a {what} is not a finite number")
        spheres = getattr(scene.spheres, field_name)
        if spheres is not None and np.asarray(spheres).size != len(scene.spheres) * width:
            raise SceneError(f"analytic spheres: one {what} per sphere")
        if spheres is not None and not np.isfinite(np.asarray(spheres, np.float64)).all():
            raise SceneError(f"analytic spheres: a {what} is not a finite number")
    for light in scene.every_light:
        for name in ("receivers", "blockers"):
            mask = getattr(light, name)
            if mask is not None and np.asarray(mask).dtype != np.bool_:
                raise SceneError(f"light '{light.name}': {name} must be a boolean mask")


# the operations or modes each kind's ``blend`` may name
KNOWN_OPERATIONS = {
    ColorNode.MIX: BLENDS,
    ColorNode.MATH: MATH_OPERATIONS,
    ColorNode.MAP_RANGE: MAP_RANGE_MODES,
    ColorNode.CLAMP: CLAMP_TYPES,
    ColorNode.SEPARATE: COLOR_MODES,
    ColorNode.COMBINE: COMBINE_MODES,
    ColorNode.VECTOR_MATH: VECTOR_OPERATIONS,
    ColorNode.MAPPING: MAPPING_TYPES,
    ColorNode.LAYER_WEIGHT: LAYER_WEIGHT_OUTPUTS,
    ColorNode.WHITE_NOISE: WHITE_NOISE_OUTPUTS,
    ColorNode.VECTOR_ROTATE: ROTATE_TYPES,
}
# kinds reading a (size >= 2, 3) table
TABLE_KINDS = {ColorNode.RAMP, ColorNode.CURVES, ColorNode.FLOAT_CURVE, ColorNode.VECTOR_CURVES}


def _check_color_nodes(texture: Texture) -> None:
    """Raise :class:`SceneError` for a colour node with the wrong inputs, an unknown
    operation or values that are not finite, anywhere in a texture graph."""
    if all(getattr(leaf, "vector", None) is not None for leaf in leaves(texture)):
        raise SceneError("a texture graph reads no texture")
    for node in nodes(texture):
        if not isinstance(node, ColorOp):
            continue
        if len(node.inputs) != len(COLOR_INPUTS[node.kind]):
            raise SceneError(f"colour node '{node.name}': {len(node.inputs)} inputs for its kind")
        constants = [x for x in node.inputs if not isinstance(x, Texture)]
        values = [float(v) for c in constants for v in np.ravel(c)] + list(node.params)
        if node.kind in TABLE_KINDS:
            table = np.asarray(node.table, np.float64)
            if table.ndim != 2 or table.shape[1] != 3 or table.shape[0] < 2:
                raise SceneError(f"colour node '{node.name}': its table must be (n >= 2, 3)")
            values += table.ravel().tolist()
        known = KNOWN_OPERATIONS.get(node.kind)
        if known is not None and node.blend not in known:
            raise SceneError(f"colour node '{node.name}': unknown operation {node.blend}")
        if not np.isfinite(np.asarray(values, np.float64)).all():
            raise SceneError(f"colour node '{node.name}' holds values that are not finite")


def triangle_mask(
    name: str, vertices: np.ndarray, triangles: np.ndarray, report: ValidationReport
) -> np.ndarray:
    """Boolean mask of the triangles worth keeping; counts the rest in ``report``.

    Dropped: indices out of range, NaN/Inf vertices and repeated indices.
    Zero-area triangles are found later, where they are placed (see
    :func:`degenerate_mask`).
    """
    n_vert = vertices.shape[0]
    keep = np.ones(triangles.shape[0], bool)
    in_range = ((triangles >= 0) & (triangles < n_vert)).all(axis=1)
    report.add(
        "bad_index",
        (~in_range).sum(),
        f"mesh '{name}': {(~in_range).sum()} triangles with vertex indices out of range dropped",
    )
    keep &= in_range
    if not keep.any():  # also a mesh without vertices: nothing left to index
        return keep
    safe = np.where(in_range[:, None], triangles, 0)
    finite_vertex = np.isfinite(vertices).all(axis=1)
    finite = finite_vertex[safe].all(axis=1)
    report.add(
        "non_finite",
        (keep & ~finite).sum(),
        f"mesh '{name}': {(keep & ~finite).sum()} triangles with NaN/Inf vertices dropped",
    )
    keep &= finite
    repeated = (safe[:, 0] == safe[:, 1]) | (safe[:, 1] == safe[:, 2]) | (safe[:, 0] == safe[:, 2])
    report.add(
        "repeated_index",
        (keep & repeated).sum(),
        f"mesh '{name}': {(keep & repeated).sum()} triangles with a repeated vertex dropped",
    )
    return keep & ~repeated


def degenerate_mask(vertices32: np.ndarray) -> np.ndarray:
    """True for placed triangles (m, 3, 3) that are collinear or non-finite in float32.

    Tested on the camera-relative float32 vertices Embree will see (it never
    hits such triangles and their normal would be 0/0), so a fine mesh far from
    the world origin but near the camera is kept.
    """
    v = vertices32.astype(np.float64)
    return ~finite_nonzero(cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]))
