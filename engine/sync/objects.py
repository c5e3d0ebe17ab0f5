"""Walk ``depsgraph.object_instances`` into shared meshes (with instance matrices), analytic
spheres and lights. Objects hidden for render never appear in the walk."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..tracer.displace import displaced_mesh
from ..tracer.scene import Light, LightType, Mesh, Spheres
from ..tracer.textures import HAIR_INFO, Texture, TextureCoordinates, through_nodes
from ..tracer.vec import apply_point
from .convert import matrix
from .cryptomatte import object_ids
from .hair import curves_strands, particle_strands, particle_system_modifier, strand_arrays
from .light_linking import COLLECTIONS, LinkedObjects
from .lights import sync_light
from .materials import MaterialTable
from .meshes import MeshArrays, mesh_arrays
from .object_info import object_info
from .points import SphereParts, bounds_space, cloud_points

GEOMETRY_TYPES = {"MESH", "CURVE", "SURFACE", "FONT", "META", "CURVES"}
# What Cycles renders and Whitted does not, by object type (noted once per object)
UNRENDERED_TYPES = {"VOLUME": "volumes"}


@dataclass
class _Shared:
    """One unique mesh (data + materials + visibility) and the matrices that place it."""

    arrays: MeshArrays
    material_ids: np.ndarray
    name: str
    visibility: tuple[bool, bool, bool, bool]  # camera, shadow, glossy, transmission
    lights_scene: bool = True  # its emission may light others (see _lights_others)
    instances: list[np.ndarray] = field(default_factory=list)
    objects: list[int] = field(default_factory=list)  # light-linking number per instance
    pass_indices: list[int] = field(default_factory=list)  # object pass index per instance
    crypto: list[tuple[float, float]] = field(default_factory=list)  # Cryptomatte ids per instance
    info: list[tuple[float, ...]] = field(default_factory=list)  # Object Info per instance


@dataclass
class FrameHold:
    """What objects that Cycles would not blur keep from the frame at every shutter instant.

    Cycles' Object Properties > Motion Blur: with *Motion Blur* off an object keeps the
    frame's placement and shape, with *Deformation* off the frame's shape. The frame's sync
    records them (``recording``); the instants' syncs read them back.
    """

    recording: bool = True
    placements: dict[tuple, np.ndarray] = field(default_factory=dict)  # (object, instance) id
    # object name (and "/" hair system) -> arrays
    shapes: dict[str, MeshArrays | None] = field(default_factory=dict)

    def hold(self, instance, world: np.ndarray, arrays: MeshArrays | None, part: str = ""):
        """The placement and shape the object instance renders with (``part``: which of
        its shapes, "" for its own, a hair system's name for its hair)."""
        original = instance.object.original
        settings = getattr(original, "cycles", None)
        moves = bool(getattr(settings, "use_motion_blur", True))
        deforms = moves and bool(getattr(settings, "use_deform_motion", True))
        if moves and deforms:
            return world, arrays
        key = (original.name, tuple(instance.persistent_id))
        shape = original.name + (f"/{part}" if part else "")
        if self.recording:
            self.placements[key] = world
            self.shapes[shape] = arrays
            return world, arrays
        if not moves:
            world = self.placements.get(key, world)
        return world, self.shapes.get(shape, arrays)


@dataclass
class SceneObjects:
    meshes: list[Mesh]
    spheres: Spheres
    lights: list[Light]


def _original_mesh(obj):
    """The undeformed mesh of an evaluated mesh object, or None: a curve or text object
    has none, nor has a mesh instanced by another object's geometry nodes (its original
    object's data is the host's)."""
    data = getattr(obj.original, "data", None)
    if obj.original.type != "MESH" or data is None or data.name != obj.data.name:
        return None
    return data


def _object_arrays(
    obj,
    cache: dict,
    reads: set,
    tangents: bool,
    notes: list[str],
    colors: str | None = None,
    strand_detail: tuple[int, int] = (5, 4),
) -> MeshArrays | None:
    """Arrays of an evaluated geometry object, extracted once per evaluated data block and
    texture coordinates read (``reads``: the UV map, the undeformed mesh for generated;
    ``colors`` the colour attribute, by name or "" for the render one; ``tangents`` for
    normal maps; ``strand_detail`` a Curves object's tube sides and subdivisions)."""
    with_uvs = TextureCoordinates.UV in reads or tangents
    generated = TextureCoordinates.GENERATED in reads
    with_info = not reads.isdisjoint(HAIR_INFO) and obj.type == "CURVES"
    key = (obj.data.as_pointer(), with_uvs, generated, tangents, colors, with_info)
    if key not in cache:
        if obj.type == "CURVES":
            strands = curves_strands(obj.data)
            cache[key] = strand_arrays(strands, *strand_detail, with_uvs, with_info)
        elif obj.type == "MESH":
            original = _original_mesh(obj) if generated else None
            cache[key] = mesh_arrays(obj.data, with_uvs, original, tangents, notes, colors)
            if original is not None and cache[key].undeformed is None:
                notes.append(
                    f"object '{obj.name}': its modifiers change the vertices, so generated "
                    "coordinates follow the modified mesh"
                )
        else:
            mesh = obj.to_mesh()
            try:
                cache[key] = (
                    mesh_arrays(mesh, with_uvs, None, tangents, notes, colors)
                    if mesh is not None
                    else None
                )
            finally:
                obj.to_mesh_clear()
    arrays = cache[key]
    return arrays if arrays is not None and len(arrays.triangles) else None


def _slot_rows(obj, table: MaterialTable) -> tuple[int, ...]:
    return tuple(table.row_of(slot.material) for slot in obj.material_slots)


def _triangle_rows(material_index: np.ndarray, rows: tuple[int, ...]) -> np.ndarray:
    """Materials-table row per triangle; indices past the last slot use the last slot."""
    if not rows:
        return np.zeros(len(material_index), np.int32)
    lookup = np.asarray(rows, dtype=np.int32)
    return lookup[np.clip(material_index, 0, len(rows) - 1)]


def _is_analytic_sphere(obj) -> bool:
    settings = getattr(obj.original, "whitted", None)
    return bool(getattr(settings, "analytic_sphere", False)) and obj.type == "MESH"


def is_held_out(obj, view_layer) -> bool:
    """The object is held out: its own Holdout flag, or a holdout collection of the view
    layer (Blender's ``holdout_get``; instanced objects outside the layer have only the
    flag)."""
    original = obj.original
    if getattr(original, "is_holdout", False):
        return True
    try:
        return bool(original.holdout_get(view_layer=view_layer))
    except (RuntimeError, TypeError):
        return False


def instances_signature(depsgraph) -> tuple:
    """What of the view layer's objects shows, cheaply: each instance's object, persistent
    id, whether it shows itself and its particles and whether it is held out, and how
    hair is made (the view layer's hair filter, the tubes' sides and pieces). Hiding an
    object, a collection's visibility, its holdout or the hair settings change it;
    selecting does not."""
    layer = depsgraph.view_layer
    whitted = getattr(depsgraph.scene, "whitted", None)
    hair = (layer.use_strand, whitted and whitted.hair_sides, whitted and whitted.hair_subdivisions)
    return hair + tuple(
        (
            instance.object.original.as_pointer(),
            tuple(instance.persistent_id),
            instance.show_self,
            instance.show_particles,
            is_held_out(instance.object, layer),
        )
        for instance in depsgraph.object_instances
    )


def _lights_others(obj) -> bool:
    """Whether Cycles would use the object's emission as a light: it is seen by diffuse,
    glossy or transmission rays (Object Properties > Visibility > Ray Visibility)."""
    return any(
        bool(getattr(obj, name, True))
        for name in ("visible_diffuse", "visible_glossy", "visible_transmission")
    )


def _ray_visibility(obj) -> tuple[bool, bool, bool, bool]:
    """Object ray visibility: camera, shadow, glossy (mirror rays), transmission."""
    return tuple(
        bool(getattr(obj, name, True))
        for name in ("visible_camera", "visible_shadow", "visible_glossy", "visible_transmission")
    )


def sync_objects(
    depsgraph, table: MaterialTable, hold: FrameHold | None = None, passes: tuple[str, ...] = ()
) -> SceneObjects:
    """Meshes (one per unique evaluated mesh, materials and visibility), spheres, lights;
    objects that do not blur take their placement and shape from ``hold``. The render
    ``passes`` (engine.tracer.aovs) decide what else instances carry: Cryptomatte ids, the
    UV map."""
    crypto = any(name.startswith("crypto_") for name in passes)
    uv_pass = {TextureCoordinates.UV} if "uv" in passes else set()
    arrays_cache: dict[tuple, MeshArrays | None] = {}
    shared: dict[tuple, _Shared] = {}
    spheres, lights = SphereParts(), []
    linked = LinkedObjects(depsgraph)
    lamps = []  # (light, its object): receivers are resolved once every object is numbered
    unrendered: set[str] = set()  # objects of UNRENDERED_TYPES noted already
    render = depsgraph.mode == "RENDER"
    whitted = getattr(depsgraph.scene, "whitted", None)
    strand_detail = (int(whitted.hair_sides), int(whitted.hair_subdivisions)) if whitted else (5, 4)
    hair = depsgraph.view_layer.use_strand
    for instance in depsgraph.object_instances:
        obj = instance.object
        world = matrix(instance.matrix_world)
        if hair and instance.show_particles and _grows_hair(obj, depsgraph):
            rows = _object_rows(obj, table, depsgraph.view_layer)
            for name, arrays, hair_rows in _particle_hair(
                obj, arrays_cache, rows, uv_pass, table, render, strand_detail
            ):
                placed = world
                if hold is not None:
                    placed, arrays = hold.hold(instance, world, arrays, name)
                if arrays is not None:
                    _add_instance(
                        shared,
                        arrays,
                        hair_rows,
                        f"{obj.name}/{name}",
                        obj,
                        instance,
                        placed,
                        linked,
                    )
        if not instance.show_self:
            continue
        if obj.type == "LIGHT":
            light = sync_light(obj, world, table.notes)
            if light is not None:
                lamps.append((light, obj))
            continue
        if obj.type in UNRENDERED_TYPES and obj.name not in unrendered:
            unrendered.add(obj.name)
            table.notes.append(
                f"object '{obj.name}': {UNRENDERED_TYPES[obj.type]} are not rendered "
                "(convert them to a mesh)"
            )
        if obj.type not in GEOMETRY_TYPES | {"POINTCLOUD"} or obj.data is None:
            continue
        rows = _object_rows(obj, table, depsgraph.view_layer)
        _note_emitter_linking(obj, rows, table)
        if obj.type == "POINTCLOUD":
            _add_cloud(spheres, obj, instance, world, rows, linked, table)
            continue
        reads = _coordinates_read(rows, uv_pass, table)
        tangents = any(table.normal_mapped(row) for row in rows)
        colors = None
        if TextureCoordinates.COLOR in reads:
            colors = next(filter(None, map(table.color_layer, rows)), "")
        if obj.type == "CURVES" and not hair:
            continue
        arrays = _object_arrays(
            obj, arrays_cache, reads, tangents, table.notes, colors, strand_detail
        )
        if hold is not None:
            world, arrays = hold.hold(instance, world, arrays)
        if arrays is None:
            continue
        if _is_analytic_sphere(obj):
            if rows and table.normal_mapped(rows[0]):
                table.notes.append(
                    f"object '{obj.name}': an analytic sphere has no tangents; its normal map "
                    "is ignored"
                )
            if rows and table.rows[rows[0]].get("displacement_texture", -1) >= 0:
                table.notes.append(
                    f"object '{obj.name}': an analytic sphere has no vertices or edges; its "
                    "displacement is ignored"
                )
            radius = arrays.bounding_radius * float(np.linalg.norm(world[:3, :3], axis=0).max())
            row = rows[0] if rows else 0
            spheres.add(
                world,
                np.stack(arrays.texture_space),
                world[None, :3, 3],
                np.array([radius]),
                np.array([row]),
                _ray_visibility(obj),
                linked.id_of(instance),
                int(obj.pass_index),
                object_ids(obj),
                object_info(instance),
            )
            radiance = table.radiance(row)
            attribute = table.attribute_emission(row)
            if attribute is not None:  # an analytic sphere has no colour attribute: black
                shown = through_nodes(attribute, np.zeros((1, 3)))[0]
                radiance = np.maximum(shown, 0.0) * table.emission_scale(row)
            if radiance.any() and _lights_others(obj):
                light = _sphere_light(world[:3, 3], radius, radiance, obj.name)
                lights.append(replace(light, triangle_material=np.array([row])))
            continue
        _add_instance(shared, arrays, rows, obj.data.name, obj, instance, world, linked)
    meshes = [
        Mesh(
            vertices=s.arrays.vertices,
            triangles=s.arrays.triangles,
            material_ids=s.material_ids,
            corner_normals=s.arrays.corner_normals,
            smooth=s.arrays.smooth,
            split_normals=s.arrays.split_normals,
            corner_uvs=s.arrays.corner_uvs,
            corner_colors=s.arrays.corner_colors,
            corner_hair=s.arrays.corner_hair,
            corner_tangents=s.arrays.corner_tangents,
            texture_space=s.arrays.texture_space,
            undeformed=s.arrays.undeformed,
            instances=np.stack(s.instances),
            name=s.name,
            visible_to_camera=s.visibility[0],
            casts_shadows=s.visibility[1],
            visible_to_glossy=s.visibility[2],
            visible_to_transmission=s.visibility[3],
            instance_objects=np.array(s.objects, np.int32),
            instance_pass_index=np.array(s.pass_indices, np.int32),
            instance_crypto=np.array(s.crypto, np.float32) if crypto else None,
            instance_info=np.array(s.info, np.float64),
        )
        for s in shared.values()
    ]
    resolved = [
        replace(
            light,
            receivers=linked.linked(obj, "receiver_collection"),
            blockers=linked.linked(obj, "blocker_collection"),
        )
        for light, obj in lamps
    ]
    lights = resolved + lights + _mesh_lights(list(shared.values()), meshes, table)
    return SceneObjects(meshes=meshes, spheres=spheres.spheres(crypto), lights=lights)


def _object_rows(obj, table: MaterialTable, view_layer) -> tuple[int, ...]:
    """The materials-table rows of the object's slots, made holdouts or shadow catchers
    when the object is one."""
    rows = _slot_rows(obj, table)
    if is_held_out(obj, view_layer):
        return tuple(table.holdout_row(row) for row in rows or (0,))
    if getattr(obj.original, "is_shadow_catcher", False):
        return tuple(table.catcher_row(row) for row in rows or (0,))
    return rows


def _coordinates_read(rows: tuple[int, ...], uv_pass: set, table: MaterialTable) -> set:
    """The texture coordinate kinds the materials ``rows`` (the default material when none)
    read, and the UV map when the UV pass asks for it (``uv_pass``)."""
    return uv_pass.union(*(table.texture_coordinates(row) for row in rows or (0,)))


def _add_instance(
    shared: dict,
    arrays: MeshArrays,
    rows: tuple[int, ...],
    name: str,
    obj,
    instance,
    world: np.ndarray,
    linked: LinkedObjects,
) -> None:
    """One placement of ``arrays`` (an object's mesh, or its hair) in ``rows``' materials,
    shared with every other placement of the same arrays, rows and visibility."""
    visibility = _ray_visibility(obj)
    lights_scene = _lights_others(obj)
    key = (id(arrays), rows, visibility, lights_scene)  # arrays: per evaluated mesh, or held
    if key not in shared:
        shared[key] = _Shared(
            arrays, _triangle_rows(arrays.material_index, rows), name, visibility, lights_scene
        )
    shared[key].instances.append(world)
    shared[key].objects.append(linked.id_of(instance))
    shared[key].pass_indices.append(int(obj.pass_index))  # the instance's object, as Cycles
    shared[key].crypto.append(object_ids(obj))
    shared[key].info.append(object_info(instance))


def _grows_hair(obj, depsgraph) -> bool:
    """Whether an evaluated instance's object shows its hair particle systems, as Cycles
    decides: a mesh with particle systems, placed as itself (not as geometry its Geometry
    Nodes instance, which carries the object's systems along), not being edited."""
    if obj.type != "MESH" or not len(obj.particle_systems) or obj.data is None:
        return False
    if obj.original.mode in {"EDIT", "PARTICLE_EDIT"}:
        return False
    own = obj.original.evaluated_get(depsgraph).data
    return own is not None and obj.data.as_pointer() == own.as_pointer()


def _particle_hair(
    obj,
    cache: dict,
    rows: tuple[int, ...],
    uv_pass: set,
    table: MaterialTable,
    render: bool,
    strand_detail: tuple[int, int],
):
    """(system name, tube arrays or None, its material row) of each hair system of ``obj``
    that draws paths and whose modifier shows in this mode, its arrays made once per
    evaluated object."""
    uv_layers = obj.data.uv_layers
    active = next((i for i, layer in enumerate(uv_layers) if layer.active_render), None)
    for system in obj.particle_systems:
        settings = system.settings
        modifier = particle_system_modifier(obj, system)
        shown = modifier is not None and (
            modifier.show_render if render else modifier.show_viewport
        )
        if not shown or settings.type != "HAIR" or settings.render_type != "PATH":
            continue
        slot = max(int(settings.material) - 1, 0)
        hair_rows = (rows[min(slot, len(rows) - 1)],) if rows else ()
        reads = _coordinates_read(hair_rows, uv_pass, table)
        with_uvs = TextureCoordinates.UV in reads
        with_info = not reads.isdisjoint(HAIR_INFO)
        key = (system.as_pointer(), with_uvs, with_info)  # the object is a per-instance copy
        if key not in cache:
            uv_layer = active if with_uvs else None
            strands = particle_strands(obj, system, modifier, render, uv_layer)
            cache[key] = strand_arrays(strands, *strand_detail, with_uvs, with_info)
        yield system.name, cache[key], hair_rows


def _add_cloud(spheres: SphereParts, obj, instance, world, rows, linked, table) -> None:
    """A point cloud's points as analytic spheres in its object's frame: centres placed by
    ``world``, radii scaled by its largest axis (as Blender scales points), each point of
    the slot of its material index. An emitting cloud glows where rays meet it but lights
    nothing (a light per point would cost a shadow ray each; noted)."""
    points = cloud_points(obj)
    if points is None:
        return
    positions, radii, index = points
    point_rows = _triangle_rows(index, rows)
    if any(table.radiance(int(row)).any() for row in np.unique(point_rows)):
        table.notes.append(
            f"object '{obj.name}': an emitting point cloud glows but lights nothing "
            "(convert it to a mesh to light the scene)"
        )
    scale = float(np.linalg.norm(world[:3, :3], axis=0).max())
    spheres.add(
        world,
        bounds_space(positions),
        apply_point(world, positions),
        radii * scale,
        point_rows,
        _ray_visibility(obj),
        linked.id_of(instance),
        int(obj.pass_index),
        object_ids(obj),
        object_info(instance),
    )


def _note_emitter_linking(obj, rows: tuple[int, ...], table: MaterialTable) -> None:
    """Note, once per object, an emitting object's own light or shadow linking, which the
    tracer does not simulate (its emission lights and is blocked by everything)."""
    linking = getattr(obj, "light_linking", None)
    if linking is None or not any(getattr(linking, kind, None) for kind in COLLECTIONS):
        return
    if not any(table.radiance(row).any() for row in rows):
        return
    note = f"object '{obj.name}': the light and shadow linking of emitting objects is ignored"
    if note not in table.notes:
        table.notes.append(note)


def _attribute_radiance(
    texture: Texture, scale: np.ndarray, arrays: MeshArrays, picked: np.ndarray
) -> np.ndarray:
    """Radiance (t, 3) of the ``picked`` triangles of a mesh whose emission shows a colour
    attribute: ``scale`` (see MaterialTable.emission_scale) times what the texture shows
    at each triangle's mean corner colour (black without the attribute, then the colour
    nodes), none below 0."""
    count = int(picked.sum())
    if arrays.corner_colors is None:
        colors = np.zeros((count, 3))
    else:
        colors = arrays.corner_colors[picked].mean(axis=1).astype(np.float64)
    return np.maximum(through_nodes(texture, colors), 0.0) * scale


def _sphere_light(centre: np.ndarray, radius: float, radiance: np.ndarray, name: str) -> Light:
    """An emissive analytic sphere as a light of its radiance (both sides of a mesh
    sphere's faces emit in Cycles; the outside is what other objects see)."""
    placed = np.eye(4)
    placed[:3, 3] = centre
    return Light(
        LightType.SPHERE,
        tuple(radiance.tolist()),
        1.0,
        placed,
        radius_m=float(radius),
        name=f"{name} (emission)",
    )


def _mesh_lights(shared: list[_Shared], meshes: list[Mesh], table: MaterialTable) -> list[Light]:
    """Cycles lights the scene with emissive surfaces: one mesh light holding the
    world-space triangles of every instance of every emitting material, each with its
    material's radiance, so shadow rays go to them by power, not one set per material.
    ``meshes`` are the tracer's meshes of ``shared``: a true displacement moves the light's
    triangles with the surface (engine.tracer.displace)."""
    corners, radiances, rows = [], [], []
    materials = None  # the materials table, made once where a displacement moves vertices
    for mesh, tracer_mesh in zip(shared, meshes, strict=True):
        if not mesh.lights_scene:
            continue
        glowing = [int(row) for row in np.unique(mesh.material_ids) if table.radiance(row).any()]
        if not glowing:
            continue
        vertices = mesh.arrays.vertices
        if table.moves_vertices(mesh.material_ids):
            materials = table.materials() if materials is None else materials
            vertices = displaced_mesh(tracer_mesh, materials, table.textures)[0].vertices
        for row in glowing:
            radiance = table.radiance(row)
            picked = mesh.material_ids == row
            per_triangle = np.broadcast_to(radiance, (int(picked.sum()), 3))
            attribute = table.attribute_emission(int(row))
            if attribute is not None:  # each triangle glows with its corners' mean colour
                scale = table.emission_scale(int(row))
                per_triangle = _attribute_radiance(attribute, scale, mesh.arrays, picked)
                lit = per_triangle.any(axis=1)
                picked[picked], per_triangle = lit, per_triangle[lit]
                if not picked.any():
                    continue
            local = vertices[mesh.arrays.triangles[picked]]
            for world in mesh.instances:
                corners.append(apply_point(world, local.reshape(-1, 3)).reshape(-1, 3, 3))
                radiances.append(per_triangle)
                rows.append(np.full(local.shape[0], row, np.int32))
    if not corners:
        return []
    return [
        Light(
            LightType.MESH,
            (1.0, 1.0, 1.0),
            1.0,
            np.eye(4),
            name="emissive surfaces",
            triangles=np.concatenate(corners),
            triangle_radiance=np.concatenate(radiances),
            triangle_material=np.concatenate(rows),
        )
    ]
