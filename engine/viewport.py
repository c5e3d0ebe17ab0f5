"""Rendered shading in the 3D viewport: the scene synced on Blender's main thread, traced
progressively in a thread of the tracer's own (:mod:`engine.tracer.progressive`).

``view_update`` syncs the scene (only a change in what is traced restarts the render:
selecting an object does not); ``view_draw`` reads the view and restarts the render
when it moved. The worker never touches Blender data; the engine polls it from
``view_draw``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from .session import MissingDependency, load_renderer
from .sync import sync_scene
from .sync.camera import sync_camera
from .tracer.camera import camera_from_projection
from .tracer.errors import SceneError
from .tracer.scene import Camera, DepthOfField, Scene
from .tracer.settings import RenderSettings, WorkerKind

if TYPE_CHECKING:  # the progressive render needs embreex, which may be missing
    from .tracer.progressive import ProgressiveRender, Snapshot

NO_CAMERA = Camera(matrix=np.eye(4))  # stands in for the view's camera while syncing


@dataclass(frozen=True)
class View:
    """What a viewport's rendered image shows: its camera as OpenGL matrices (row-major,
    metres) and its size in render pixels."""

    view_to_world: tuple[float, ...]  # 16 values: RegionView3D.view_matrix inverted
    projection: tuple[float, ...]  # 16 values: RegionView3D.window_matrix
    width: int
    height: int
    through_camera: bool  # looking through the scene's camera (its depth of field shows)

    def camera(self, lens: DepthOfField | None) -> Camera:
        view_to_world = np.array(self.view_to_world, np.float64).reshape(4, 4)
        projection = np.array(self.projection, np.float64).reshape(4, 4)
        camera = camera_from_projection(view_to_world, projection)
        return replace(camera, depth_of_field=lens) if self.through_camera else camera


def view_of(region, region_3d, pixel_size: int = 1) -> View:
    """The View of a 3D viewport's region, rendered at one pixel per ``pixel_size``
    screen pixels (``RenderEngine.get_preview_pixel_size``)."""
    step = max(1, int(pixel_size))
    return View(
        view_to_world=flat_matrix(region_3d.view_matrix.inverted()),
        projection=flat_matrix(region_3d.window_matrix),
        width=max(1, int(region.width) // step),
        height=max(1, int(region.height) // step),
        through_camera=region_3d.view_perspective == "CAMERA",
    )


def flat_matrix(matrix) -> tuple[float, ...]:
    """A 4x4 matrix (mathutils or nested sequences) as 16 floats, row by row."""
    return tuple(float(matrix[row][col]) for row in range(4) for col in range(4))


def viewport_settings(settings: RenderSettings, samples: int, view: View) -> RenderSettings:
    """A final render's settings for a view: its size in full, ``samples`` samples, every
    pixel all of them, Combined only, on threads."""
    return replace(
        settings,
        width=view.width,
        height=view.height,
        pixel_aspect_x=1.0,
        pixel_aspect_y=1.0,
        samples=samples,
        adaptive_threshold=0.0,
        region=None,
        passes=(),
        workers=WorkerKind.THREADS,
    )


def same(a, b) -> bool:
    """Whether two synced values (dataclasses, arrays, sequences, numbers) are equal."""
    if type(a) is not type(b):
        return False
    if isinstance(a, np.ndarray):
        return a.shape == b.shape and a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True)
    if dataclasses.is_dataclass(a):
        return all(same(getattr(a, f.name), getattr(b, f.name)) for f in dataclasses.fields(a))
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    return a == b


@dataclass(frozen=True)
class Synced:
    """A scene as the viewport traces it, but for the view's camera."""

    scene: Scene
    settings: RenderSettings
    samples: int
    lens: DepthOfField | None  # the scene camera's depth of field, seen through it


class ViewportSession:
    """The viewport render of one RenderEngine instance."""

    def __init__(self) -> None:
        self.synced: Synced | None = None
        self.error: str | None = None  # why the scene could not be synced
        self.restarts = 0  # renders started so far
        self._view: View | None = None
        self._render: ProgressiveRender | None = None

    def update(self, depsgraph, camera_object=None) -> None:
        """Sync the evaluated ``depsgraph`` (main thread); ``camera_object`` is the one the
        view may look through. Restarts the render when what it traces changed."""
        try:
            scene, settings = sync_scene(depsgraph, camera=NO_CAMERA)
            lens = None
            if camera_object is not None:
                lens = sync_camera(camera_object.evaluated_get(depsgraph), depsgraph).aperture
        except SceneError as error:
            self.error, self.synced = str(error), None
            self._restart()
            return
        synced = Synced(scene, settings, int(depsgraph.scene.whitted.viewport_samples), lens)
        self.error = None
        if self.synced is not None and same(synced, self.synced):
            return
        self.synced = synced
        self._restart()

    def draw(self, view: View) -> Snapshot | None:
        """The image to show for ``view`` now (None before the first sync); a new view
        restarts the render."""
        if view != self._view:
            self._view = view
            self._restart()
        return None if self._render is None else self._render.snapshot()

    def status(self) -> str:
        """One line for the viewport's header."""
        if self.error is not None:
            return f"Whitted: {self.error}"
        snapshot = None if self._render is None else self._render.snapshot()
        if snapshot is None:
            return "Whitted"
        if snapshot.error is not None:
            return f"Whitted: {snapshot.error}"
        if snapshot.samples == 0:
            return "Whitted | Preview"
        return f"Whitted | Sample {snapshot.samples}/{snapshot.total}"

    @property
    def refining(self) -> bool:
        """Whether the image will change without a new view or sync (poll for it)."""
        return self._render is not None and self._render.refining

    def stop(self) -> None:
        """Stop the running render (it ends at its next bounce; nothing waits). Its last
        image stays on show."""
        if self._render is not None:
            self._render.stop(wait=False)

    def resume(self) -> None:
        """Render again after :meth:`stop` (the image starts over)."""
        self._restart()

    def _restart(self) -> None:
        self.stop()
        if self.synced is None or self._view is None:
            self._render = None
            return
        try:
            load_renderer()
        except MissingDependency as error:
            self.error, self._render = str(error), None
            return
        from .tracer.progressive import ProgressiveRender

        synced, view = self.synced, self._view
        scene = replace(synced.scene, camera=view.camera(synced.lens))
        settings = viewport_settings(synced.settings, synced.samples, view)
        self._render = ProgressiveRender(scene, settings).start()
        self.restarts += 1
