"""One render of one view layer: sync, build the tracer, write tiles as they finish.

The RenderEngine hands every callback to a :class:`RenderSession`; all reporting to the
user goes through ``engine.report`` (one line, never a traceback).
"""

from __future__ import annotations

import sys
import time
import traceback
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from .passes import PassSpec, enabled_passes
from .sync import sync_render
from .sync.cryptomatte import KINDS, manifests, stamp_manifests
from .sync.objects import GEOMETRY_TYPES
from .tracer.errors import RenderAborted, SceneError

if TYPE_CHECKING:  # annotations only: the renderer needs embreex, which may be missing
    from .tracer.film import TileResult
    from .tracer.renderer import Renderer
    from .tracer.stats import Stats

Tile = tuple[int, int, int, int]  # x0, y0, x1, y1 in pixels of the full frame

LAST_STATS: dict = {}  # statistics of the last finished render (read by the command line)


class MissingDependency(RuntimeError):
    """A Python package the tracer needs is not installed in Blender's Python."""


def load_renderer() -> type[Renderer]:
    """The tracer's Renderer class, imported on first use so the add-on registers without
    embreex; raises MissingDependency naming what is missing."""
    try:
        from .tracer.renderer import Renderer
    except ModuleNotFoundError as error:
        if (error.name or "").split(".")[0] != "embreex":
            raise
        version = f"{sys.version_info.major}.{sys.version_info.minor}"
        raise MissingDependency(
            f"the Python package 'embreex' (Intel Embree) is not installed for Blender's "
            f"Python {version}; install the Whitted build for your platform, which bundles it"
        ) from None
    return Renderer


def run_tiles(
    renderer: Renderer,
    tiles: list[Tile],
    write: Callable[[TileResult], None],
    should_stop: Callable[[], bool],
    on_tile: Callable[[int, int], None] | None = None,
) -> int:
    """Render ``tiles``, calling ``write(tile)`` for each as it finishes (caller's thread).

    ``should_stop`` (the engine's ``test_break``) goes to the renderer, which polls it from
    this thread while tiles run; once it says True no new tile starts and the ones already
    running are dropped (threads stop at their next bounce, worker processes are ended at
    once), so only finished tiles are written.
    ``on_tile(done, total)`` follows each write. Returns the number of tiles written.
    """
    done = 0
    for tile in renderer.render_tiles(tiles, should_stop=should_stop):
        write(tile)
        done += 1
        if on_tile is not None:
            on_tile(done, len(tiles))
    return done


def tile_pixels(tile: TileResult, spec: PassSpec) -> np.ndarray:
    """Flattened float32 pixels of one pass of a tile (rows bottom-up, as Blender wants)."""
    core = {"Combined": tile.rgba, "Depth": tile.depth, "Normal": tile.normal}
    data = core[spec.name] if spec.aov is None else tile.aovs[spec.aov]
    if data.ndim == 3:  # a Cryptomatte pass is one RGBA of the tracer's pairs
        data = data[..., spec.offset : spec.offset + spec.channels]
    return np.ascontiguousarray(data, dtype=np.float32).ravel()


def total_rays(stats: Stats) -> int:
    """Rays of every kind traced so far."""
    return int(sum(stats.rays.values()))


class RenderSession:
    """State of the engine's renders; created by the RenderEngine's ``__init__``."""

    def __init__(self, engine) -> None:
        self.engine = engine

    def render(self, depsgraph) -> None:
        """``RenderEngine.render``: report failures as one-line errors."""
        try:
            self._render(depsgraph)
        except (SceneError, MissingDependency) as error:
            self.engine.report({"ERROR"}, f"Whitted: {error}")
        except Exception as error:  # noqa: BLE001 - a bug: name it in one line, no traceback
            if getattr(getattr(sys.modules.get("bpy"), "app", None), "debug", False):
                traceback.print_exc()
            self.engine.report(
                {"ERROR"},
                f"Whitted: internal error: {type(error).__name__}: {error}".splitlines()[0],
            )

    def _render(self, depsgraph) -> None:
        engine = self.engine
        started = time.perf_counter()
        notes: list[str] = []
        try:
            scenes, settings = sync_render(
                depsgraph,
                engine.frame_set,
                engine.camera_override,
                engine.is_preview,
                notes,
                engine.test_break,
            )
        except RenderAborted:
            return
        synced = time.perf_counter()
        try:
            renderer = load_renderer()(scenes, settings, engine.test_break)
        except RenderAborted:
            return
        for message in [*notes, *renderer.validation.messages]:
            engine.report({"INFO"}, f"Whitted: {message}")
        layer = depsgraph.view_layer.name
        specs = enabled_passes(depsgraph.view_layer)
        x0, y0, _, _ = settings.pixel_region()

        def write(tile) -> None:
            result = engine.begin_result(
                tile.x0 - x0, tile.y0 - y0, tile.x1 - tile.x0, tile.y1 - tile.y0, layer=layer
            )
            passes = result.layers[0].passes
            for spec in specs:
                target = passes.find_by_name(spec.name, "")
                if target is not None:
                    target.rect.foreach_set(tile_pixels(tile, spec))
            engine.end_result(result)

        def progress(done: int, total: int) -> None:
            seconds = max(time.perf_counter() - synced, 1e-9)
            engine.update_progress(done / total)
            engine.update_stats(
                "",
                f"Whitted | Tile {done}/{total} | "
                f"{total_rays(renderer.stats) / seconds:,.0f} rays/s",
            )

        tiles = renderer.tiles()
        done = run_tiles(renderer, tiles, write, engine.test_break, progress)
        kinds = [kind for kind in KINDS if f"crypto_{kind}" in settings.passes]
        if kinds and done:
            found = manifests(depsgraph, GEOMETRY_TYPES)
            stamp_manifests(engine.get_result(), layer, kinds, found)
        finished = time.perf_counter()
        seconds = dict(renderer.stats.seconds)
        seconds.update(sync=synced - started, total=finished - started)
        LAST_STATS.clear()
        LAST_STATS.update(
            width=settings.width,
            height=settings.height,
            samples=settings.samples,
            rays=dict(renderer.stats.rays),
            retried_casts=renderer.stats.retried,
            seconds=seconds,
            tiles=len(tiles),
            tiles_done=done,
            plan=renderer.plan.summary(),
            workers=renderer.stats.workers,
        )
        engine.update_stats(
            "",
            f"Whitted | {renderer.plan.summary()} | {renderer.stats.workers} | "
            f"{finished - started:.2f} s",
        )
