"""One instant of the scene baked for tracing, and the camera samples that see it.

A render without motion blur has one; with motion blur, one per instant of the
shutter (see :mod:`engine.tracer.shutter`), each with its own geometry, plan and
Embree scenes.
"""

from __future__ import annotations

import threading
from dataclasses import fields

import numpy as np

from .accel import Accelerator
from .camera import camera_rays, camera_rotation
from .camera_media import camera_media
from .geometry import bake
from .integrator import KIND_CAMERA, CameraView, Integrator, Rays, SampleBuffers
from .plan import make_plan
from .scene import Materials, Projection, Scene, default_material
from .settings import RenderSettings
from .shadows import linked_kind, linked_to
from .stats import Stats
from .textures import TextureCoordinates

MAX_NESTED_MEDIA = 8  # dielectrics inside dielectrics tracked exactly per ray


def _with_fallback(materials: Materials) -> Materials:
    """The materials table plus a last default row, for out-of-range indices."""
    default = Materials.from_rows([default_material()])
    columns = {
        f.name: np.concatenate([getattr(materials, f.name), getattr(default, f.name)])
        for f in fields(Materials)
        if f.name != "names"
    }
    return Materials(**columns, names=[*materials.names, "default"])


class Moment:
    """``scene`` validated, baked and planned; its integrator is built on first use (timed
    as ``build`` in ``stats``): a render whose tiles all go to worker processes needs none
    in this process.

    Instants of one shutter bake around one ``origin`` (the first instant's camera), so
    the triangles of their first ``still_meshes`` meshes, which do not move, are the same
    in each and share their Embree scenes through ``shared``; camera rays start at
    ``eye``, this instant's camera relative to that origin.
    """

    def __init__(
        self,
        scene: Scene,
        settings: RenderSettings,
        abort: threading.Event,
        stats: Stats,
        origin: np.ndarray | None = None,
        still_meshes: int = 0,
        shared: dict | None = None,
    ) -> None:
        self.scene = scene
        self.settings = settings
        uv = frozenset({TextureCoordinates.UV}) if "uv" in settings.passes else frozenset()
        self.geometry = bake(scene, origin, uv)
        self.eye = np.asarray(scene.camera.matrix, np.float64)[:3, 3] - self.geometry.origin
        self.still_triangles = sum(self.geometry.mesh_triangles[:still_meshes])
        self._shared = shared
        self.materials = _with_fallback(scene.materials)
        self.plan = make_plan(self.geometry, self.materials, scene.camera, settings, scene.world)
        media = scene.camera.media
        if media is None:  # only refraction rays read the stack
            media = camera_media(scene, scene.materials) if self.plan.refraction else ()
        self.camera_media = tuple(float(ior) for ior in media)
        if self.camera_media:
            iors = ", ".join(f"{ior:g}" for ior in self.camera_media)
            self.plan.reasons.append(f"camera inside media of ior {iors} (outermost first)")
        self._abort = abort
        self._stats = stats
        self._integrator: Integrator | None = None
        self._lock = threading.Lock()

    @property
    def integrator(self) -> Integrator:
        """The wavefront tracer with its Embree scenes."""
        with self._lock:
            if self._integrator is None:
                with self._stats.timed("build", wall=True):
                    self._integrator = self._make_integrator()
            return self._integrator

    def _make_integrator(self) -> Integrator:
        tri = self.geometry.triangles
        visible = dict(tri.visible)
        opaque = ~self.materials.transmits[tri.material_ids]
        for index, light in [(None, None), *enumerate(self.geometry.lights)]:
            if index is not None and light.blockers is None:
                continue
            casts = tri.visible["shadow"]
            if light is not None:
                casts = casts & linked_to(light.blockers, tri.objects, len(tri))
                if not self.plan.transparent_shadows:  # else the two kinds below serve
                    visible[linked_kind("shadow", index)] = casts
            if self.plan.transparent_shadows:
                visible[linked_kind("shadow_opaque", index)] = casts & opaque
                visible[linked_kind("shadow_transmissive", index)] = casts & ~opaque
        camera = self.scene.pass_camera or self.scene.camera
        view = CameraView(
            np.asarray(camera.matrix, np.float64)[:3, 3] - self.geometry.origin,
            -camera_rotation(camera)[:, 2],
            camera.projection == Projection.ORTHOGRAPHIC,
            camera.projection == Projection.PANORAMIC,
        )
        return Integrator(
            self.geometry,
            Accelerator(
                tri.vertices32,
                visible,
                self.still_triangles,
                self._shared,
                None if tri.points32 is None else (tri.points32, tri.corner_index),
            ),
            self.materials,
            self.scene.world,
            self.settings,
            self.plan,
            view,
            self._abort,
            self.scene.textures,
        )

    def trace(
        self,
        x: np.ndarray,
        y: np.ndarray,
        lens: tuple[np.ndarray, np.ndarray] | None,
        pixel: np.ndarray,
        sample: np.ndarray,
        stats: Stats,
    ) -> SampleBuffers:
        """Camera samples through image positions (x, y) in pixels, ``lens`` their points on
        the aperture (see :func:`camera_rays`), keyed by global ``pixel`` and ``sample``."""
        with stats.timed("camera"):
            origins, directions, far = camera_rays(self.scene.camera, self.settings, x, y, lens)
            if self.eye.any():  # an instant whose camera is not at the shared origin
                origins = (origins + self.eye).astype(np.float32).astype(np.float64)
            rays = self._camera_batch(origins, directions, far)
        return self.integrator.run(rays, pixel, sample, stats)

    def _camera_batch(self, origins: np.ndarray, directions: np.ndarray, far: np.ndarray) -> Rays:
        n = origins.shape[0]
        weight = np.ones((n, 3))
        weight[far <= 0.0] = 0.0  # sees nothing: black and opaque, as in Cycles
        # Air, the camera's media, then the media rays enter (deeper nesting reuses the
        # innermost kept entry).
        start = (1.0, *self.camera_media)
        entered = min(self.settings.max_depth, MAX_NESTED_MEDIA) + 1 if self.plan.refraction else 1
        media = np.ones((n, len(start) + entered))
        media[:, : len(start)] = start
        size = np.full(n, len(start), np.int64)
        return Rays(
            origins,
            directions,
            far,
            weight,
            np.arange(n),
            np.full(n, KIND_CAMERA, np.int8),
            np.full(n, -1, np.int64),
            media,
            size,
            np.ones(n, bool),
            np.zeros(n, bool),
            np.zeros(n, np.int8),  # aovs.CAMERA_PATH
            np.full(n, -1, np.int32),
            np.full(n, KIND_CAMERA, np.int8),
            np.full(n, -1, np.int32),
        )
