"""Rendered shading in the 3D viewport: the scene synced on Blender's main thread, traced
progressively in a thread of the tracer's own (:mod:`engine.tracer.progressive`).

``view_update`` syncs the scene (only a change in what is traced restarts the render:
selecting an object does not; an update of scene settings alone syncs only the world
and the settings); ``view_draw`` reads the view and restarts the render when it moved,
reusing the scene's Embree scenes. The worker never touches Blender data.
"""

from __future__ import annotations

import dataclasses
import functools
import weakref
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from .session import MissingDependency, load_renderer
from .sync import sync_scene
from .sync.camera import sync_camera
from .sync.objects import instances_signature
from .sync.render_settings import sync_render_settings
from .sync.textures import ImageCache
from .sync.world import scene_world
from .tracer.camera import camera_from_projection
from .tracer.errors import SceneError
from .tracer.scene import Camera, DepthOfField, Projection, Scene
from .tracer.settings import RenderSettings, WorkerKind

if TYPE_CHECKING:  # the progressive render needs embreex, which may be missing
    from .tracer.progressive import ProgressiveRender, Snapshot
    from .tracer.renderer import SharedBVH

NO_CAMERA = Camera(matrix=np.eye(4))  # stands in for the view's camera while syncing
# Passes of few samples trace few rays per tile: larger tiles keep numpy's batches long.
VIEWPORT_TILE_PX = 128
# what the view through a panoramic camera says: it shows the camera's frame in perspective
PANORAMIC_VIEW = "panoramic camera seen in perspective here (F12 renders the panorama)"


@dataclass(frozen=True)
class View:
    """What a viewport's rendered image shows: its camera as OpenGL matrices (row-major,
    metres) and its size in render pixels."""

    view_to_world: tuple[float, ...]  # 16 values: RegionView3D.view_matrix inverted
    projection: tuple[float, ...]  # 16 values: RegionView3D.window_matrix
    width: int
    height: int
    through_camera: bool  # looking through the scene's camera (its depth of field shows)

    def sized(self, settings: RenderSettings) -> RenderSettings:
        """``settings`` at this view's size."""
        return replace(settings, width=self.width, height=self.height)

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


def viewport_settings(settings: RenderSettings, samples: int) -> RenderSettings:
    """A final render's settings as the viewport traces them (at a view's size, see
    :meth:`View.sized`): ``samples`` samples, every pixel all of them, Combined only, on
    threads, in tiles of at least VIEWPORT_TILE_PX; what only final renders read is
    reset, so changing it restarts nothing."""
    defaults = RenderSettings()
    return replace(
        settings,
        width=defaults.width,
        height=defaults.height,
        pixel_aspect_x=1.0,
        pixel_aspect_y=1.0,
        samples=samples,
        adaptive_threshold=0.0,
        region=None,
        passes=(),
        crypto_levels=defaults.crypto_levels,
        workers=WorkerKind.THREADS,
        tile_size=VIEWPORT_TILE_PX,
    )


def same(a, b, compared: dict | None = None) -> bool:
    """Whether two synced values (dataclasses, arrays, sequences, numbers) are equal; each
    pair of dataclasses is compared once (``compared``), so texture graphs sharing nodes
    cost their nodes, not their paths."""
    compared = {} if compared is None else compared
    if type(a) is not type(b):
        return False
    if isinstance(a, np.ndarray):
        return a.shape == b.shape and a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True)
    if dataclasses.is_dataclass(a):
        key = (id(a), id(b))
        if key not in compared:
            compared[key] = all(
                same(getattr(a, f.name), getattr(b, f.name), compared)
                for f in dataclasses.fields(a)
            )
        return compared[key]
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(same(x, y, compared) for x, y in zip(a, b, strict=True))
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k], compared) for k in a)
    return a == b


def same_geometry(a: Scene, b: Scene) -> bool:
    """Whether two synced scenes build the same triangles: the same meshes and, where a
    material moves vertices (a true displacement), the same displacements."""
    if not same(a.meshes, b.meshes):
        return False
    if not (a.materials.moves_vertices.any() or b.materials.moves_vertices.any()):
        return True
    return same(_displacements(a), _displacements(b))


def _displacements(scene: Scene) -> tuple:
    """What moves the vertices of ``scene``'s meshes: the moving rows' displacement
    columns and height textures."""
    m = scene.materials
    rows = np.flatnonzero(m.moves_vertices)
    columns = (
        m.displacement_texture,
        m.displacement_scale,
        m.displacement_midlevel,
        m.displacement_object,
        m.displacement_method,
    )
    heights = [scene.textures[int(t)] for t in m.displacement_texture[rows]]
    return (rows, *(column[rows] for column in columns), heights)


@dataclass(frozen=True)
class Synced:
    """A scene as the viewport traces it, but for the view's camera and size."""

    scene: Scene
    settings: RenderSettings  # viewport_settings
    lens: DepthOfField | None  # the scene camera's depth of field, seen through it
    lens_error: str | None = None  # why the scene camera could not be read

    @functools.cached_property
    def bounds(self) -> np.ndarray:
        """(2, 3) world-space corners of the box around the scene's meshes and spheres."""
        return scene_bounds(self.scene)


def scene_bounds(scene: Scene) -> np.ndarray:
    """(2, 3) low and high world-space corners around every mesh instance and analytic
    sphere (zeros for an empty scene), metres."""
    points = []
    for mesh in scene.meshes:
        vertices = np.asarray(mesh.vertices, np.float64).reshape(-1, 3)
        vertices = vertices[np.isfinite(vertices).all(axis=1)]
        if len(vertices):  # each instance's box: its centre moved, its half-size |M| h
            low, high = vertices.min(axis=0), vertices.max(axis=0)
            instances = np.asarray(mesh.instances, np.float64).reshape(-1, 4, 4)
            centre = instances[:, :3, :3] @ ((low + high) * 0.5) + instances[:, :3, 3]
            half = np.abs(instances[:, :3, :3]) @ ((high - low) * 0.5)
            points += [centre - half, centre + half]
    if len(scene.spheres):
        centers = np.asarray(scene.spheres.centers, np.float64).reshape(-1, 3)
        radii = np.asarray(scene.spheres.radii, np.float64).reshape(-1, 1)
        points += [centers - radii, centers + radii]
    found = np.concatenate(points) if points else np.zeros((0, 3))
    found = found[np.isfinite(found).all(axis=1)]
    if not len(found):
        return np.zeros((2, 3))
    return np.stack([found.min(axis=0), found.max(axis=0)])


def _near_enough(origin: np.ndarray, eye: np.ndarray, bounds: np.ndarray) -> bool:
    """Whether geometry baked around ``origin`` keeps its float32 precision seen from
    ``eye``: the origin lies no farther from the eye than the scene's box does, or than
    the box is wide (so views inside a room never rebuild)."""
    distance_to_box = np.linalg.norm(eye - np.clip(eye, bounds[0], bounds[1]))
    diagonal = np.linalg.norm(bounds[1] - bounds[0])
    return bool(np.linalg.norm(eye - origin) <= max(distance_to_box, diagonal))


def _scene_settings_only(depsgraph) -> bool:
    """Whether the depsgraph's updates are all of the scene itself (its settings, the
    selection, or what shows: see :func:`instances_signature`), none of objects,
    materials, worlds or images."""
    return all(update.id.id_type == "SCENE" for update in depsgraph.updates)


class ViewportSession:
    """The viewport render of one RenderEngine instance."""

    def __init__(self) -> None:
        self.synced: Synced | None = None
        self.error: str | None = None  # why the scene could not be synced
        self.restarts = 0  # renders started so far
        self.paused = False
        self._view: View | None = None
        self._render: ProgressiveRender | None = None
        self._shared: SharedBVH | None = None  # the synced meshes' Embree scenes
        self._stale = False  # something changed while paused
        self._images = ImageCache()  # the pixels the last full sync read
        self._signature: tuple = ()  # the last update's instances_signature

    def update(self, depsgraph, camera_object=None) -> None:
        """Sync the evaluated ``depsgraph`` (main thread); ``camera_object`` is the one the
        view may look through. Restarts the render when what it traces changed."""
        signature = instances_signature(depsgraph)
        settings_only = _scene_settings_only(depsgraph) and signature == self._signature
        self._signature = signature
        if self.synced is not None and settings_only:
            synced = self._resync_settings(depsgraph, camera_object)
        else:
            try:
                self._images = ImageCache()
                scene, settings = sync_scene(
                    depsgraph, images=self._images, camera=NO_CAMERA, passes=()
                )
            except SceneError as error:
                self.error, self.synced = str(error), None
                self._restart()
                return
            samples = int(depsgraph.scene.whitted.viewport_samples)
            synced = Synced(
                scene, viewport_settings(settings, samples), *_lens(depsgraph, camera_object)
            )
        self.error = None
        if self.synced is not None and same(synced, self.synced):
            return
        if self.synced is None or not same_geometry(synced.scene, self.synced.scene):
            self._shared = None  # other geometry: other Embree scenes
        self.synced = synced
        self._restart()

    def _resync_settings(self, depsgraph, camera_object) -> Synced:
        """The last sync with the scene's settings, world and camera lens read again."""
        scene = depsgraph.scene
        world = scene_world(scene, [], self._images)  # no image changed since they were read
        settings = viewport_settings(
            sync_render_settings(scene), int(scene.whitted.viewport_samples)
        )
        traced = replace(self.synced.scene, world=world)
        return Synced(traced, settings, *_lens(depsgraph, camera_object))

    def draw(self, view: View) -> Snapshot | None:
        """The image to show for ``view`` now (None before the first one); a new view
        restarts the render."""
        if view != self._view:
            self._view = view
            self._restart()
        return None if self._render is None else self._render.snapshot()

    @property
    def version(self) -> int:
        """Of the latest image (see :class:`Snapshot`); -1 before any render."""
        return -1 if self._render is None else self._render.snapshot().version

    @property
    def refining(self) -> bool:
        """Whether the image will change without a new view or sync (poll for it)."""
        return self._render is not None and self._render.refining

    def status(self) -> str:
        """One line for the viewport's header."""
        if self.error is not None:
            return f"Whitted: {self.error}"
        snapshot = None if self._render is None else self._render.snapshot()
        if snapshot is None:
            return "Whitted"
        if snapshot.error is not None:
            return f"Whitted: {snapshot.error}"
        text = "Whitted | Preview"
        if snapshot.samples:
            text = f"Whitted | Sample {snapshot.samples}/{snapshot.total}"
        if self.paused:
            text += " | Paused"
        lens_error = None if self.synced is None else self.synced.lens_error
        if lens_error is not None and self._view is not None and self._view.through_camera:
            text += f" | {lens_error}"
        return text

    def pause(self) -> None:
        """Stop rendering until :meth:`resume`; what changes meanwhile waits."""
        self.paused = True
        if self._render is not None:
            self._stale = self._stale or self._render.refining
            self._render.stop()

    def resume(self) -> None:
        """Render again what changed, or was not finished, while paused."""
        self.paused = False
        if self._stale:
            self._restart()

    def close(self) -> None:
        """End the render thread (it ends at its next bounce; nothing waits)."""
        if self._render is not None:
            self._render.close()

    def _restart(self) -> None:
        if self.paused:
            self._stale = True
            return
        self._stale = False
        if self.synced is None or self._view is None:
            if self._render is not None:
                self._render.close()
            self._render = None
            return
        try:
            load_renderer()
        except MissingDependency as error:
            self.error = str(error)
            return
        from .tracer.progressive import ProgressiveRender
        from .tracer.renderer import SharedBVH

        synced, view = self.synced, self._view
        camera = view.camera(synced.lens)
        eye = np.asarray(camera.matrix, np.float64)[:3, 3].copy()
        if self._shared is None or not _near_enough(self._shared.origin, eye, synced.bounds):
            self._shared = SharedBVH(eye)
        if self._render is None:
            self._render = ProgressiveRender()
            # Blender frees the engine before Python collects it, so no __del__ can reach
            # the session then: the render thread ends when the session is collected.
            weakref.finalize(self, self._render.close)
        scene = replace(synced.scene, camera=camera)
        self._render.request(scene, view.sized(synced.settings), self._shared)
        self.restarts += 1


def _lens(depsgraph, camera_object) -> tuple[DepthOfField | None, str | None]:
    """The depth of field of the camera a view may look through, or what the view through
    it does not show (why it has none, or that it is panoramic)."""
    if camera_object is None:
        return None, None
    try:
        camera = sync_camera(camera_object.evaluated_get(depsgraph), depsgraph)
    except SceneError as error:
        return None, str(error)
    if camera.projection == Projection.PANORAMIC:
        return None, PANORAMIC_VIEW
    return camera.aperture, None
