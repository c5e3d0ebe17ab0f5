"""Hair: Curves objects and particle hair systems as strands (object space, metres).

Read as Cycles reads them (intern/cycles/blender/curves.cpp):

- a Curves object's control points with their ``radius`` attribute (0.005 m without
  one), round through the points unless its first curve is a poly curve, all in the
  material of its first slot; the UV map is its first 2D vector attribute on curves
  (Geometry Nodes' ``surface_uv_coordinate``);
- a particle hair system's paths at its Render Steps (2^steps + 1 keys per strand; the
  viewport's Display Steps in the viewport), children in place of their parents when it
  has any, the radius from Hair Shape (half the diameter times Radius Scale, from root to
  tip along the strand's length by Shape, 0 at a closed tip), in the material of its
  Material slot, the UV map the emitter's at each strand's root.

The strands become tubes of triangles (tracer.strands) with ``sides`` vertices around and
``subdivisions`` pieces per interval: Render Properties > Curves.
"""

from __future__ import annotations

import numpy as np

from ..tracer.noise import hash_uint2
from ..tracer.strands import Strands, Tubes, tube_mesh
from ..tracer.vec import apply_point
from .convert import matrix
from .meshes import MeshArrays
from .points import attribute_values, bounds_space

HAIR_RADIUS_M = 0.005  # the radius of curve points without a radius attribute, as in Cycles
POLY_CURVE = 1  # Blender's curve_type attribute: CATMULL_ROM 0, POLY 1, BEZIER 2, NURBS 3


def curves_strands(data) -> Strands | None:
    """The strands of evaluated Curves data, None: it has no points."""
    if data is None or not len(data.curves) or not len(data.points):
        return None
    positions = attribute_values(data, "position", "vector", 3, np.float32)
    if positions is None:
        return None
    offsets = np.empty(len(data.curves) + 1, np.int32)
    data.curve_offset_data.foreach_get("value", offsets)
    radii = attribute_values(data, "radius", "value", 1, np.float32)
    if radii is None:
        radii = np.full(len(positions), HAIR_RADIUS_M, np.float32)
    types = attribute_values(data, "curve_type", "value", 1, np.int32, "CURVE")
    root_uvs = next(
        (
            attribute_values(data, a.name, "vector", 2, np.float32, "CURVE")
            for a in data.attributes
            if a.domain == "CURVE" and a.data_type == "FLOAT2"
        ),
        None,
    )
    return Strands(
        points=positions.astype(np.float64),
        radii=radii.astype(np.float64),
        offsets=offsets.astype(np.int64),
        smooth=types is None or int(types[0]) != POLY_CURVE,
        root_uvs=root_uvs,
    )


def _shape_radius(shape: float, root: float, tip: float, along: np.ndarray) -> np.ndarray:
    """Hair Shape's radius at fractions ``along`` (0 root, 1 tip) of a strand's length:
    (1 - along) raised to 1 + shape below 0, to 1 / (1 - shape) above, from root to tip."""
    falloff = 1.0 - along
    if shape < 0.0:
        falloff = falloff ** (1.0 + shape)
    elif shape > 0.0:  # at 1 the exponent is infinite: the root's radius at the root alone
        falloff = falloff ** (1.0 / (1.0 - shape) if shape < 1.0 else np.inf)
    return falloff * (root - tip) + tip


def particle_system_modifier(obj, system):
    """The Particle System modifier that holds ``system`` on ``obj``, or None."""
    return next(
        (m for m in obj.modifiers if m.type == "PARTICLE_SYSTEM" and m.particle_system == system),
        None,
    )


def particle_strands(obj, system, modifier, render: bool, uv_layer: int | None) -> Strands | None:
    """The strands of an evaluated object's hair particle system (one drawing paths, held
    by the Particle System ``modifier``) in object space, None: it has none. ``render``:
    the Render Steps (else the Display Steps); ``uv_layer``: the emitter's UV map to read
    at the roots (index), or None for none.

    Blender gives a path's keys one call each (ParticleSystem.co_hair, world space): this
    loop over strands and keys is the one per-element loop of the sync, about 1.5 us a key.
    """
    settings = system.settings
    parents, children = len(system.particles), len(system.child_particles)
    if not render:  # the viewport's share of the children, as Cycles shows them there
        children = int(children * settings.display_percentage / 100.0)
    first = parents if settings.child_type != "NONE" and children else 0
    strands = range(first, parents + children)
    steps = 2 ** (settings.render_step if render else settings.display_step) + 1
    if settings.kink == "SPIRAL":
        steps += settings.kink_extra_steps
    if not len(strands):
        return None
    world = np.array(
        [
            tuple(system.co_hair(object=obj, particle_no=p, step=s))
            for p in strands
            for s in range(steps)
        ],
        np.float64,
    )
    world = world.reshape(-1, steps, 3)
    for step in range(1, steps):  # keys past a path's cache (a spiral's extra steps) stay
        unset = ~world[:, step].any(axis=1)  # where the previous one was, as in Cycles
        world[unset, step] = world[unset, step - 1]
    points = apply_point(np.linalg.inv(matrix(obj.matrix_world)), world)
    step_lengths = np.linalg.norm(np.diff(points, axis=1), axis=2)
    along = np.concatenate((np.zeros((len(points), 1)), np.cumsum(step_lengths, axis=1)), axis=1)
    length = along[:, -1:]
    kept = length[:, 0] > 0.0  # a path Blender did not compute is all at the origin
    along = np.divide(along, length, out=np.zeros_like(along), where=length > 0.0)
    scale = 0.5 * settings.radius_scale
    radii = _shape_radius(
        settings.shape, scale * settings.root_radius, scale * settings.tip_radius, along
    )
    if settings.use_close_tip:
        radii[:, -1] = 0.0
    root_uvs = None
    if uv_layer is not None:
        root_uvs = np.array(
            [
                tuple(
                    system.uv_on_emitter(
                        modifier,
                        particle=system.particles[min(p, parents - 1)],
                        particle_no=p,
                        uv_no=uv_layer,
                    )
                )
                for p in strands
            ],
            np.float32,
        ).reshape(-1, 2)[kept]
    count = int(kept.sum())
    return Strands(
        points=points[kept].reshape(-1, 3),
        radii=radii[kept].reshape(-1),
        offsets=np.arange(count + 1, dtype=np.int64) * steps,
        smooth=True,
        root_uvs=root_uvs,
    )


def strand_arrays(
    strands: Strands | None, sides: int, subdivisions: int, with_uvs: bool, with_info: bool
) -> MeshArrays | None:
    """The strands' tube mesh as mesh arrays (smooth, one material slot), None: no triangles.
    ``with_uvs``: each strand's corners take its root's UV (0, 0 without a UV map);
    ``with_info``: the corners carry the Hair Info node's values."""
    if strands is None:
        return None
    tubes = tube_mesh(strands, sides, subdivisions)
    if not len(tubes.triangles):
        return None
    uvs = None
    if with_uvs:
        roots = strands.root_uvs
        if roots is None:
            roots = np.zeros((len(strands.offsets) - 1, 2), np.float32)
        uvs = np.repeat(roots[tubes.strand][:, None, :], 3, axis=1)
    space = bounds_space(strands.points)
    return MeshArrays(
        vertices=tubes.vertices,
        triangles=tubes.triangles,
        material_index=np.zeros(len(tubes.triangles), np.int32),
        corner_normals=tubes.corner_normals,
        corner_uvs=uvs,
        corner_hair=_hair_info(tubes) if with_info else None,
        texture_space=(space[0], space[1]),
    )


def _hair_info(tubes: Tubes) -> np.ndarray:
    """(m, 3, 4) float32 per corner: intercept, strand length, thickness, strand random."""
    curves = np.arange(len(tubes.lengths))
    random = hash_uint2(curves, np.zeros_like(curves)) / float(0xFFFFFFFF)  # as Cycles
    per_strand = np.stack((tubes.lengths, random), axis=1)[tubes.strand]
    return np.stack(
        (
            tubes.intercept,
            np.repeat(per_strand[:, :1], 3, axis=1),
            tubes.thickness,
            np.repeat(per_strand[:, 1:], 3, axis=1),
        ),
        axis=-1,
    ).astype(np.float32)
