"""Blender's camera framing (``BKE_camera_params_compute_viewplane``) against hand-computed numbers.

Perspective: the view plane sits at clip_start and spans sensor * clip_start / lens
along the fitted axis. AUTO fits the larger image side to the sensor *width*;
HORIZONTAL/VERTICAL use sensor width/height along x/y. Shift is in units of the
fitted side; pixel aspect rescales y by aspect_y / aspect_x.
"""

from __future__ import annotations

import numpy as np
import pytest
import scenes

from engine.tracer.camera import camera_rays, view_plane
from engine.tracer.scene import Camera, Projection, SensorFit
from engine.tracer.settings import RenderSettings


def plane(width, height, **camera_kw):
    aspect = camera_kw.pop("aspect", (1.0, 1.0))
    cam = Camera(np.eye(4), clip_start=0.1, **camera_kw)
    st = RenderSettings(
        width=width, height=height, pixel_aspect_x=aspect[0], pixel_aspect_y=aspect[1]
    )
    vp = view_plane(cam, st)
    return vp.left, vp.right, vp.bottom, vp.top


# (width, height, camera keywords) -> (left, right, bottom, top), worked out by hand:
CASES = {
    # 36 mm * 0.1 / 50 mm = 0.072 across the width
    "auto_landscape": ((64, 48, {}), (-0.036, 0.036, -0.027, 0.027)),
    # portrait AUTO: the sensor width (36 mm) goes along the taller side, y
    "auto_portrait": ((48, 64, {}), (-0.027, 0.027, -0.036, 0.036)),
    # VERTICAL: 24 mm * 0.1 / 50 = 0.048 along y
    "vertical": ((64, 48, {"sensor_fit": SensorFit.VERTICAL}), (-0.032, 0.032, -0.024, 0.024)),
    # HORIZONTAL on a portrait image: 0.072 along x, y follows from the pixel count
    "horizontal_portrait": (
        (48, 64, {"sensor_fit": SensorFit.HORIZONTAL}),
        (-0.036, 0.036, -0.048, 0.048),
    ),
    # shift x 0.1 of the fitted width (0.072): +0.0072 on both sides
    "shift_x": ((64, 48, {"shift_x": 0.1}), (-0.0288, 0.0432, -0.027, 0.027)),
    "shift_y": ((64, 48, {"shift_y": 0.1}), (-0.036, 0.036, -0.0198, 0.0342)),
    # pixel aspect 2:1 halves the height of the frame
    "pixel_aspect": ((64, 48, {"aspect": (2.0, 1.0)}), (-0.036, 0.036, -0.0135, 0.0135)),
    # 85 mm lens, 32 mm sensor: 32 * 0.1 / 85
    "lens_sensor": (
        (100, 50, {"lens_mm": 85.0, "sensor_width_mm": 32.0}),
        (-0.0188235294, 0.0188235294, -0.0094117647, 0.0094117647),
    ),
    # orthographic: ortho_scale spans the fitted side
    "ortho": (
        (64, 48, {"projection": Projection.ORTHOGRAPHIC, "ortho_scale": 6.0}),
        (-3.0, 3.0, -2.25, 2.25),
    ),
    "ortho_portrait_shift": (
        (48, 64, {"projection": Projection.ORTHOGRAPHIC, "ortho_scale": 6.0, "shift_x": 0.25}),
        (-0.75, 3.75, -3.0, 3.0),
    ),
}


@pytest.mark.parametrize("case", CASES, ids=list(CASES))
def test_view_plane_matches_blender_framing(case):
    (w, h, kw), want = CASES[case]
    np.testing.assert_allclose(plane(w, h, **kw), want, rtol=1e-9, atol=1e-12)


def test_perspective_rays_go_through_pixel_centres_from_the_near_plane():
    cam = Camera(scenes.translation((1.0, 2.0, 3.0)), clip_start=0.1, clip_end=50.0)
    st = RenderSettings(width=64, height=48)
    i, j = np.array([0, 63, 10]), np.array([0, 47, 30])
    o, d, far = camera_rays(cam, st, i + 0.5, j + 0.5)
    # pixel i spans [-0.036 + 0.072 i/64, ...]; its centre at (i + 0.5)
    x = -0.036 + 0.072 * (i + 0.5) / 64
    y = -0.027 + 0.054 * (j + 0.5) / 48
    want = np.stack([x, y, np.full(3, -0.1)], 1)  # on the near plane, camera-relative
    np.testing.assert_allclose(o, want, rtol=1e-6)  # origins are float32 values
    np.testing.assert_allclose(d, want / np.linalg.norm(want, axis=1, keepdims=True), rtol=1e-12)
    # the far clip is a z-plane: along the ray it ends at z = -clip_end
    np.testing.assert_allclose((o + far[:, None] * d)[:, 2], -50.0, rtol=1e-6)


def test_orthographic_rays_are_parallel_and_start_on_the_near_plane():
    m = scenes.look_at((0, 0, 0), (1.0, 0.0, 0.0))
    cam = Camera(m, projection=Projection.ORTHOGRAPHIC, ortho_scale=4.0, clip_start=0.5)
    st = RenderSettings(width=4, height=2)
    o, d, _ = camera_rays(cam, st, np.array([0.5, 3.5]), np.array([0.5, 1.5]))
    np.testing.assert_allclose(d, [[1.0, 0.0, 0.0]] * 2, atol=1e-15)
    # camera X is world -Y here, camera Y is world +Z; pixel size 1
    np.testing.assert_allclose(o, [[0.5, 1.5, -0.5], [0.5, -1.5, 0.5]], atol=1e-7)
