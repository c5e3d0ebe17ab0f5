"""Motion blur: the scene synced at the instants of the shutter (see tracer.shutter).

Blender's shutter: ``motion_blur_shutter`` frames long, starting at the frame
(START), centred on it (CENTER) or ending there (END), as Cycles reads it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from ..tracer.errors import RenderAborted
from ..tracer.memory import BAKED_TRIANGLE_BYTES, available_memory
from ..tracer.scene import SURFACE_LIGHTS, LightType, Scene
from ..tracer.shutter import affordable_instants, instant_times, scene_triangles, scenes_match
from .materials import attribute_rows, lighting_radiance

POSITIONS = {"START": 0.0, "CENTER": 0.5, "END": 1.0}  # where the frame is in the shutter
SHUTTER_CURVE_SAMPLES = 257  # evaluations of the shutter curve over the shutter


def shutter_interval(render, frame: float) -> tuple[float, float]:
    """(open, close) of the shutter around ``frame``, in frames."""
    length = max(float(render.motion_blur_shutter), 0.0)
    open_frame = frame - POSITIONS[render.motion_blur_position] * length
    return open_frame, open_frame + length


def shutter_openness(curve_mapping) -> np.ndarray | None:
    """Blender's shutter curve sampled evenly over the shutter, or None for the default
    curve (open fully throughout). ``update`` first, as Cycles does: a script may have moved
    the points without it."""
    curve_mapping.update()
    curve = curve_mapping.curves[0]
    xs = np.linspace(0.0, 1.0, SHUTTER_CURVE_SAMPLES)
    openness = np.array([curve_mapping.evaluate(curve, float(x)) for x in xs])
    return None if np.all(openness == openness[0]) and openness[0] > 0 else openness


def shutter_times(render, frame: float, count: int) -> list[float]:
    """Frame times of ``count`` instants of the shutter around ``frame`` (see
    :func:`instant_times`), following the shutter curve."""
    openness = shutter_openness(render.motion_blur_shutter_curve)
    return instant_times(*shutter_interval(render, frame), count, openness)


def sync_shutter(
    frame_set: Callable[[int, float], None],
    sync_at: Callable[[], Scene],
    render,
    frame: float,
    count: int,
    at_frame: Scene,
    notes: list[str],
    should_stop: Callable[[], bool] | None = None,
) -> list[Scene]:
    """The scene at ``count`` instants of the shutter around ``frame``, or ``[at_frame]``
    alone when nothing moves (the first, middle and last instants match it). Fewer
    instants when memory holds fewer baked copies of the scene (see
    :func:`affordable_instants`).

    ``frame_set(frame, subframe)`` moves Blender's evaluation to a time (the render
    engine's ``frame_set``), ``sync_at()`` syncs the scene there; the evaluation is put
    back at ``frame`` before returning. As in Cycles, the lens keeps the frame's focus,
    lights the frame's placement (Cycles does not blur lights; emissive surfaces, being
    geometry, move), and shaders and the world the frame's values. Raises
    :class:`RenderAborted` when ``should_stop`` says so between instants.
    """
    times = shutter_times(render, frame, count)
    lens = at_frame.camera.depth_of_field
    lamps = [light for light in at_frame.lights if light.type not in SURFACE_LIGHTS]
    emission = lighting_radiance(at_frame.materials, at_frame.textures)
    own_light = attribute_rows(at_frame.materials, at_frame.textures)

    def at(time: float) -> Scene:
        if should_stop is not None and should_stop():
            raise RenderAborted
        whole = math.floor(time)
        frame_set(int(whole), time - whole)
        scene = sync_at()
        camera = replace(scene.camera, depth_of_field=lens)
        emitters = [light for light in scene.lights if light.type in SURFACE_LIGHTS]
        own = [light for light in scene.lights if light.type not in SURFACE_LIGHTS]
        placed = _linked_like(lamps, own)
        shaders = {}
        if scene.materials.names == at_frame.materials.names:  # the same rows in the same order
            shaders = {"materials": at_frame.materials, "textures": at_frame.textures}
            emitters = [_frame_emission(light, emission, own_light) for light in emitters]
        return replace(
            scene, camera=camera, lights=placed + emitters, world=at_frame.world, **shaders
        )

    try:
        probes = sorted({0, count // 2, count - 1})
        probed = {k: at(times[k]) for k in probes}
        if all(scenes_match(at_frame, scene) for scene in probed.values()):
            notes.append("motion blur: nothing moves while the shutter is open")
            return [at_frame]
        triangles = scene_triangles(at_frame)
        fit = affordable_instants(count, triangles, available_memory())
        if fit < count:
            size = BAKED_TRIANGLE_BYTES * triangles / 2**20
            share = f"half the available memory holds {fit} (about {size:,.0f} MB each)"
            if fit < 2:
                notes.append(f"motion blur: off, {share}")
                return [at_frame]
            notes.append(f"motion blur: {fit} of {count} shutter instants, {share}")
            return [at(time) for time in shutter_times(render, frame, fit)]
        return [probed[k] if k in probed else at(times[k]) for k in range(count)]
    finally:
        whole = math.floor(frame)
        frame_set(int(whole), frame - whole)


def _frame_emission(light, emission: np.ndarray, own_light: np.ndarray):
    """A surface light of a shutter instant with the frame's emission (``emission`` (n, 3)
    per materials row): per triangle for a mesh light, its sphere's for a sphere light.
    Rows in ``own_light`` (a colour attribute's emission, per triangle) keep the light's."""
    rows = light.triangle_material
    if rows is None:
        return light
    if light.type == LightType.SPHERE:
        if np.isin(rows[:1], own_light).all():
            return light
        return replace(light, color=tuple(emission[int(rows[0])].tolist()))
    keep = np.isin(rows, own_light)[:, None]
    given = np.asarray(light.triangle_radiance, np.float64)
    return replace(light, triangle_radiance=np.where(keep, given, emission[rows]))


def _linked_like(lamps: list, own: list) -> list:
    """The frame's lamps (their placement) with the light and shadow linking of the
    instant's own lamps: an instant numbers its objects itself, so masks over the frame's
    numbers would name other objects. Lamps pair by order (the same depsgraph walk)."""
    if len(own) != len(lamps):
        return lamps
    return [
        replace(lamp, receivers=mine.receivers, blockers=mine.blockers)
        for lamp, mine in zip(lamps, own, strict=True)
    ]
