"""Blender camera -> tracer Camera (projection, lens, sensor, shift, clipping, depth of field)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..tracer.errors import SceneError
from ..tracer.panorama import Panorama, PanoramaType, fitted_sensor
from ..tracer.scene import Camera, DepthOfField, Projection, SensorFit
from .convert import matrix

if TYPE_CHECKING:
    import bpy

MIN_FSTOP = 1e-5  # Cycles' floor for the f-stop
MIN_FOCUS_DISTANCE = 1e-5  # metres, Cycles' floor: at 0 every lens ray would aim sideways

PROJECTIONS = {
    "PERSP": Projection.PERSPECTIVE,
    "ORTHO": Projection.ORTHOGRAPHIC,
    "PANO": Projection.PANORAMIC,
}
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
    no camera. A panoramic camera takes its projection (the render's image size fits the
    lens fisheyes' sensor).
    """
    if camera_object is None:
        raise SceneError("the scene has no active camera (set one in Scene Properties)")
    world = matrix(camera_object.matrix_world)
    if camera_object.type != "CAMERA":
        return Camera(matrix=world)
    data = camera_object.data
    if data.type not in PROJECTIONS:
        raise SceneError(f"camera '{camera_object.name}': {data.type} cameras are not supported")
    panorama = _panorama(data, depsgraph) if data.type == "PANO" else None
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
        panorama=panorama,
    )


def _panorama(data, depsgraph) -> Panorama:
    """A panoramic camera's projection as Cycles reads the camera data; the lens fisheyes'
    sensor is fitted to the render's image (pixel aspect included)."""
    size = (36.0, 24.0)
    if depsgraph is not None:
        render = depsgraph.scene.render
        size = (
            render.resolution_x * render.pixel_aspect_x,
            render.resolution_y * render.pixel_aspect_y,
        )
    width_mm, height_mm = fitted_sensor(
        float(data.sensor_width), float(data.sensor_height), data.sensor_fit, *size
    )
    radius = float(data.central_cylindrical_radius)
    angles = ("latitude_min", "latitude_max", "longitude_min", "longitude_max", "fisheye_fov")
    return Panorama(
        kind=PanoramaType[data.panorama_type],
        **{name: float(getattr(data, name)) for name in angles},
        fisheye_lens_mm=float(data.fisheye_lens),
        sensor_width_mm=width_mm,
        sensor_height_mm=height_mm,
        polynomial=tuple(float(getattr(data, f"fisheye_polynomial_k{i}")) for i in range(5)),
        cylinder_u=(
            float(data.central_cylindrical_range_u_min),
            float(data.central_cylindrical_range_u_max),
        ),
        cylinder_v=(
            float(data.central_cylindrical_range_v_min) / radius,
            float(data.central_cylindrical_range_v_max) / radius,
        ),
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
