"""Scene render and Whitted settings -> tracer RenderSettings (image size, border, quality)."""

from __future__ import annotations

import numpy as np

from ..tracer.settings import PixelFilter, RenderSettings, WorkerKind

PIXEL_FILTERS = {"BOX": PixelFilter.BOX, "BLACKMAN_HARRIS": PixelFilter.BLACKMAN_HARRIS}
PREVIEW = {
    "samples": 2,
    "max_depth": 3,
    "shadow_samples": 4,
    "ambient_occlusion_samples": 4,
}  # material preview thumbnails


def image_size(render) -> tuple[int, int]:
    """Pixels after the resolution percentage, as Blender computes them."""
    percentage = render.resolution_percentage
    return (render.resolution_x * percentage // 100, render.resolution_y * percentage // 100)


def border_region(render, width: int, height: int) -> tuple[int, int, int, int] | None:
    """The render border as an end-exclusive pixel rectangle (y = 0 at the bottom), or None.

    Blender truncates ``border * size``, a float32 product, to whole pixels (0.7 x 40 is
    28 in float32, 27.9999995 in float64); the render result then covers exactly this
    rectangle (cropped or not).
    """
    if not render.use_border:
        return None

    def pixel(border: float, size: int) -> int:
        return int(np.float32(border) * np.float32(size))

    x0, x1 = pixel(render.border_min_x, width), pixel(render.border_max_x, width)
    y0, y1 = pixel(render.border_min_y, height), pixel(render.border_max_y, height)
    if (x0, y0, x1, y1) == (0, 0, width, height):
        return None
    return (x0, y0, x1, y1)


def threads(scene) -> int:
    """Worker threads: Whitted's own setting, else Blender's fixed count, else 0 (all cores)."""
    if scene.whitted.threads:
        return int(scene.whitted.threads)
    render = scene.render
    return int(render.threads) if render.threads_mode == "FIXED" else 0


def sync_render_settings(scene, is_preview: bool = False) -> RenderSettings:
    """Render settings of a scene; a material preview takes few samples and a low depth."""
    render, whitted = scene.render, scene.whitted
    width, height = image_size(render)
    settings = RenderSettings(
        width=width,
        height=height,
        pixel_aspect_x=float(render.pixel_aspect_x),
        pixel_aspect_y=float(render.pixel_aspect_y),
        samples=int(whitted.samples),
        adaptive_threshold=float(whitted.adaptive_threshold),
        max_depth=int(whitted.max_depth),
        min_contribution=float(whitted.min_contribution),
        shadow_samples=int(whitted.shadow_samples),
        ambient_occlusion_samples=int(whitted.ambient_occlusion_samples),
        pixel_filter=PIXEL_FILTERS[whitted.pixel_filter],
        filter_width_px=float(whitted.filter_width),
        threads=threads(scene),
        workers=WorkerKind[whitted.workers],
        tile_size=int(whitted.tile_size),
        seed=int(whitted.seed),
        region=None if is_preview else border_region(render, width, height),
    )
    if is_preview:
        for key, value in PREVIEW.items():
            setattr(settings, key, min(getattr(settings, key), value))
    return settings
