"""Blender camera -> tracer Camera (projection, lens, sensor, shift, clipping)."""

from __future__ import annotations

from ..tracer.errors import SceneError
from ..tracer.scene import Camera, Projection, SensorFit
from .convert import matrix

PROJECTIONS = {"PERSP": Projection.PERSPECTIVE, "ORTHO": Projection.ORTHOGRAPHIC}
SENSOR_FITS = {
    "AUTO": SensorFit.AUTO,
    "HORIZONTAL": SensorFit.HORIZONTAL,
    "VERTICAL": SensorFit.VERTICAL,
}


def sync_camera(camera_object) -> Camera:
    """The tracer camera for an evaluated camera object (its world matrix, metres).

    An object of another type used as the scene camera looks down its -Z with Blender's
    default lens, as in Cycles. Raises SceneError when there is no camera or it is
    panoramic.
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
    )
