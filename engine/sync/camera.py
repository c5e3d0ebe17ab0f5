"""Blender camera -> tracer Camera (projection, lens, sensor, shift, clipping, depth of field)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..tracer.errors import SceneError
from ..tracer.scene import Camera, DepthOfField, Projection, SensorFit
from .convert import matrix

if TYPE_CHECKING:
    import bpy

MIN_FSTOP = 1e-5  # Cycles' floor for the f-stop
MIN_FOCUS_DISTANCE = 1e-5  # metres, Cycles' floor: at 0 every lens ray would aim sideways

PROJECTIONS = {"PERSP": Projection.PERSPECTIVE, "ORTHO": Projection.ORTHOGRAPHIC}
SENSOR_FITS = {
    "AUTO": SensorFit.AUTO,
    "HORIZONTAL": SensorFit.HORIZONTAL,
    "VERTICAL": SensorFit.VERTICAL,
}


def sync_camera(
    camera_object: bpy.types.Object | None,
    depsgraph: bpy.types.Depsgraph | None = None,
    notes: list[str] | None = None,
) -> Camera:
    """The tracer camera for an evaluated camera object (its world matrix, metres).

    An object of another type used as the scene camera looks down its -Z with Blender's
    default lens, as in Cycles. ``depsgraph`` evaluates the depth of field's focus
    object; clamped settings are appended to ``notes``. Raises SceneError when there is
    no camera or it is panoramic.
    """
    if camera_object is None:
        raise SceneError("the scene has no active camera (set one in Scene Properties)")
    world = matrix(camera_object.matrix_world)
    if camera_object.type != "CAMERA":
        return Camera(matrix=world)
    data = camera_object.data
    if data.type not in PROJECTIONS:
        raise SceneError(f"camera '{camera_object.name}': panoramic cameras are not supported")
    return Camera(
        matrix=world,
        projection=PROJECTIONS[data.type],
        lens_mm=float(data.lens),
        sensor_width_mm=float(data.sensor_width),
        sensor_height_mm=float(data.sensor_height),
        sensor_fit=SENSOR_FITS[data.sensor_fit],
        ortho_scale=float(data.ortho_scale),
        shift_x=float(data.shift_x),
        shift_y=float(data.shift_y),
        clip_start=float(data.clip_start),
        clip_end=float(data.clip_end),
        depth_of_field=_depth_of_field(camera_object, world, depsgraph, notes),
    )


def _depth_of_field(
    camera_object, world: np.ndarray, depsgraph, notes: list[str] | None
) -> DepthOfField | None:
    """The lens of Cycles' Blender sync: aperture radius ``lens / (2 * f-stop)`` with the
    lens in metres (``1 / (2 * f-stop)`` for orthographic cameras), in focus at the focus
    distance or at the focus object's (or its bone's) distance along the view axis."""
    data = camera_object.data
    dof = data.dof
    if not dof.use_dof:
        return None
    fstop = max(float(dof.aperture_fstop), MIN_FSTOP)
    if data.type == "ORTHO":
        radius = 1.0 / (2.0 * fstop)
    else:
        radius = float(data.lens) * 1e-3 / (2.0 * fstop)
    focus = _focus_distance(world, dof, depsgraph)
    if focus < MIN_FOCUS_DISTANCE:
        if notes is not None:
            notes.append(
                f"camera '{camera_object.name}': focus distance {focus:g} m raised to "
                f"{MIN_FOCUS_DISTANCE:g} m"
            )
        focus = MIN_FOCUS_DISTANCE
    return DepthOfField(
        radius=radius,
        focus_distance=focus,
        blades=int(dof.aperture_blades),
        rotation=float(dof.aperture_rotation),
        ratio=float(dof.aperture_ratio),
    )


def _focus_distance(camera: np.ndarray, dof, depsgraph) -> float:
    """Metres to the plane of focus: the focus distance, or the focus object's (or its
    bone's head's) distance from the camera (world matrix ``camera``) along its view axis."""
    target = dof.focus_object
    if target is None:
        return float(dof.focus_distance)
    if depsgraph is not None:
        target = target.evaluated_get(depsgraph)
    place = matrix(target.matrix_world)
    bone_name = dof.focus_subtarget
    if target.pose is not None and bone_name and bone_name in target.pose.bones:
        place = place @ matrix(target.pose.bones[bone_name].matrix)
    axis = camera[:3, 2] / max(np.linalg.norm(camera[:3, 2]), 1e-300)
    return float(abs(np.dot(axis, camera[:3, 3] - place[:3, 3])))
