"""The scene's analytic spheres: objects drawn as one sphere, and point clouds.

Cycles renders a point cloud's points as spheres of their ``radius`` attribute (0.01 m
where there is none) in the object's space, each with the material of its
``material_index``. Whitted makes them the tracer's analytic spheres, which share their
object's frame (matrix and texture space), so a cloud of a million points costs arrays
of points, not a matrix each.
"""

from __future__ import annotations

import numpy as np

from ..tracer.scene import Spheres

POINT_RADIUS_M = 0.01  # the radius of points without a radius attribute, as in Cycles


def attribute_values(
    data, name: str, field: str, size: int, dtype, domain: str = "POINT"
) -> np.ndarray | None:
    """A point cloud's or curves' attribute values (n,) or (n, size) on ``domain`` (POINT,
    or CURVE for curves), None where the data has none of that name there."""
    attribute = data.attributes.get(name)
    if attribute is None or attribute.domain != domain:
        return None
    count = len(data.points) if domain == "POINT" else len(data.curves)
    values = np.empty(count * size, dtype)
    try:
        attribute.data.foreach_get(field, values)
    except (TypeError, RuntimeError):  # another data type than the one Cycles reads
        return None
    return values if size == 1 else values.reshape(-1, size)


def cloud_points(obj) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """(positions (n, 3), radii (n,), material indices (n,)) of an evaluated point cloud's
    points in object space, float64 and int32; None: it has none."""
    data = obj.data
    if data is None or len(data.points) == 0:
        return None
    positions = attribute_values(data, "position", "vector", 3, np.float32)
    if positions is None:
        return None
    radii = attribute_values(data, "radius", "value", 1, np.float32)
    if radii is None:
        radii = np.full(positions.shape[0], POINT_RADIUS_M, np.float32)
    index = attribute_values(data, "material_index", "value", 1, np.int32)
    if index is None:
        index = np.zeros(positions.shape[0], np.int32)
    return positions.astype(np.float64), radii.astype(np.float64), index


def bounds_space(points: np.ndarray) -> np.ndarray:
    """(2, 3) the texture space of points (n, 3): their bounding box's centre and half
    size (Blender's automatic texture space), a unit half size along a flat axis."""
    low, high = points.min(axis=0), points.max(axis=0)
    half = 0.5 * (high - low)
    return np.stack([0.5 * (low + high), np.where(half > 0.0, half, 1.0)])


class SphereParts:
    """The spheres gathered while syncing, an object at a time: one sphere for an object
    drawn as a sphere, all its points for a point cloud. Each object is one frame: its
    object-to-world matrix and texture space."""

    def __init__(self) -> None:
        self._parts: dict[str, list[np.ndarray]] = {
            name: []
            for name in (
                "centers",
                "radii",
                "rows",
                "visibility",
                "frame",
                "objects",
                "pass_index",
                "crypto",
                "info",
            )
        }
        self._matrices: list[np.ndarray] = []
        self._spaces: list[np.ndarray] = []

    def add(
        self,
        world: np.ndarray,
        space: np.ndarray,
        centers: np.ndarray,
        radii: np.ndarray,
        rows: np.ndarray,
        visibility: tuple[bool, bool, bool, bool],
        linked_object: int,
        pass_index: int,
        crypto: np.ndarray,
        info: np.ndarray,
    ) -> None:
        """The spheres of one object: world-space ``centers`` (k, 3) and ``radii`` (k,) of
        materials-table ``rows`` (k,), in the frame of its object-to-world ``world``
        matrix and texture ``space`` (2, 3), with the object's ray visibility (camera,
        shadow, glossy, transmission), light-linking number, pass index, Cryptomatte ids
        and Object Info."""
        k = radii.shape[0]
        parts = self._parts
        parts["centers"].append(np.asarray(centers, np.float64).reshape(-1, 3))
        parts["radii"].append(np.asarray(radii, np.float64))
        parts["rows"].append(np.asarray(rows, np.int32))
        parts["visibility"].append(np.tile(np.array(visibility, bool), (k, 1)))
        parts["frame"].append(np.full(k, len(self._matrices), np.int32))
        parts["objects"].append(np.full(k, linked_object, np.int32))
        parts["pass_index"].append(np.full(k, pass_index, np.int32))
        parts["crypto"].append(np.tile(np.asarray(crypto, np.float32), (k, 1)))
        parts["info"].append(np.tile(np.asarray(info, np.float64), (k, 1)))
        self._matrices.append(np.asarray(world, np.float64))
        self._spaces.append(np.asarray(space, np.float64))

    def spheres(self, crypto: bool) -> Spheres:
        """Every sphere gathered (Cryptomatte ids only when a pass asks for them)."""
        if not self._matrices:
            return Spheres.empty()
        joined = {name: np.concatenate(values) for name, values in self._parts.items()}
        flags = joined["visibility"]
        return Spheres(
            joined["centers"],
            joined["radii"],
            joined["rows"],
            visible_to_camera=flags[:, 0],
            casts_shadows=flags[:, 1],
            visible_to_glossy=flags[:, 2],
            visible_to_transmission=flags[:, 3],
            object_matrices=np.stack(self._matrices),
            texture_spaces=np.stack(self._spaces),
            frame_index=joined["frame"],
            objects=joined["objects"],
            pass_index=joined["pass_index"],
            crypto=joined["crypto"] if crypto else None,
            info=joined["info"],
        )
