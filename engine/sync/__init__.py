"""Blender -> tracer: the only code that reads Blender data.

:func:`sync_scene` turns an evaluated depsgraph into a :class:`tracer.scene.Scene` and
:class:`tracer.settings.RenderSettings`; everything else works on those plain arrays.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

from ..passes import crypto_levels, traced_passes
from ..tracer.scene import Camera, Scene, World
from ..tracer.settings import RenderSettings
from .camera import sync_camera
from .materials import MaterialTable
from .motion import sync_shutter
from .objects import FrameHold, sync_objects
from .render_settings import sync_render_settings
from .textures import ImageCache
from .world import scene_world


def sync_scene(
    depsgraph,
    camera_override=None,
    is_preview: bool = False,
    notes: list[str] | None = None,
    hold: FrameHold | None = None,
    images: ImageCache | None = None,
    world: World | None = None,
    camera: Camera | None = None,
    passes: tuple[str, ...] | None = None,
) -> tuple[Scene, RenderSettings]:
    """The tracer scene and settings of an evaluated depsgraph.

    ``camera_override`` (an object) replaces the scene camera, as ``RenderEngine.camera_override``
    asks; a given ``camera`` (the viewport's view) is used as it is, with no camera object.
    ``passes`` are the render passes to trace (default: those the view layer asks for). Approximations made along the way are appended to ``notes``; ``hold`` records (at
    the frame) or supplies (at shutter instants) the objects that do not blur; ``images``
    holds the pixels of images already read (shared between instants); a given ``world``
    is used as it is (the frame's, at shutter instants: Cycles does not blur it). Raises
    ``tracer.errors.SceneError`` (one-line message) for what cannot be rendered.
    """
    notes = [] if notes is None else notes
    scene = depsgraph.scene
    if camera is None:
        camera_object = camera_override if camera_override is not None else scene.camera
        if camera_object is not None and not camera_object.is_evaluated:
            camera_object = camera_object.evaluated_get(depsgraph)
        camera = sync_camera(camera_object, depsgraph, notes)
    table = MaterialTable(notes, images)
    passes = traced_passes(depsgraph.view_layer) if passes is None else passes
    objects = sync_objects(depsgraph, table, hold, passes)
    if world is None:
        world = scene_world(scene, notes, table.images)
    tracer_scene = Scene(
        camera=camera,
        materials=table.materials(),
        meshes=objects.meshes,
        spheres=objects.spheres,
        lights=objects.lights,
        world=world,
        textures=table.textures,
    )
    settings = sync_render_settings(scene, is_preview)
    settings.passes = passes
    settings.crypto_levels = crypto_levels(depsgraph.view_layer)
    return tracer_scene, settings


def sync_render(
    depsgraph,
    frame_set: Callable[[int, float], None],
    camera_override=None,
    is_preview: bool = False,
    notes: list[str] | None = None,
    should_stop: Callable[[], bool] | None = None,
    instants: int | None = None,
) -> tuple[list[Scene], RenderSettings]:
    """What a render traces: the frame's scene, or with motion blur (not in previews) the
    scene at ``instants`` instants of the shutter (default: the scene's Shutter Instants;
    see :func:`motion.sync_shutter`), and the render settings.

    ``frame_set(frame, subframe)`` moves the evaluation (the render engine's). The frame's
    camera is kept throughout (``frame_set`` would follow camera markers), and objects whose
    motion blur is off keep the frame's placement and shape. Raises ``RenderAborted`` when
    ``should_stop`` says so between instants.
    """
    notes = [] if notes is None else notes
    scene = depsgraph.scene
    blurs = scene.render.use_motion_blur and not is_preview
    hold = FrameHold() if blurs else None
    images = ImageCache()
    at_frame, settings = sync_scene(depsgraph, camera_override, is_preview, notes, hold, images)
    if not blurs:
        return [at_frame], settings
    hold.recording = False
    camera = camera_override or scene.camera
    scenes = sync_shutter(
        frame_set,
        lambda: sync_scene(depsgraph, camera, is_preview, None, hold, images, at_frame.world)[0],
        scene.render,
        scene.frame_current + scene.frame_subframe,
        scene.whitted.shutter_instants if instants is None else instants,
        at_frame,
        notes,
        should_stop,
    )
    return [replace(s, pass_camera=at_frame.camera) for s in scenes], settings
