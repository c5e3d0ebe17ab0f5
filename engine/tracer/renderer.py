"""Render a scene tile by tile on a pool of workers: threads, or worker processes.

A pixel depends only on its own samples, so the image is bit-identical for any
tile size, worker count or kind of worker. Small renders run on threads in this
process; larger ones with more than one worker on processes (see
:mod:`engine.tracer.processes` for why: the GIL).
"""

from __future__ import annotations

import os
import queue
import sys
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from .accel import Accelerator
from .aovs import AOVS, Reduce, check_names
from .errors import RenderAborted, SceneError
from .film import PixelSums, TileResult, accumulate, displayed_range, finish
from .filters import filter_offsets
from .geometry import SceneGeometry
from .heap import keep_freed_heap
from .integrator import Integrator, SampleBuffers
from .moment import Moment
from .plan import ADAPTIVE_FIRST_SAMPLES, Plan
from .processes import ProcessPool, WorkerFailed, first_line
from .sampling import FILTER_DIMENSION, LENS_DIMENSION, LENS_GENERATORS, pixel_samples_2d
from .scene import Scene
from .settings import PROCESS_MIN_SAMPLES, RenderSettings, WorkerKind
from .shutter import shutter_instants, still_first
from .stats import Stats
from .validate import ValidationReport

STOP_POLL_S = 0.1  # how often a running render asks whether to stop
_WORKER_DONE = object()  # a worker's last message to render_tiles


@dataclass
class Image:
    rgba: np.ndarray  # (H, W, 4) float32, row 0 = bottom
    depth: np.ndarray  # (H, W) float32
    normal: np.ndarray  # (H, W, 3) float32
    aovs: dict[str, np.ndarray]  # render passes asked for, (H, W) or (H, W, c) float32


def usable_cores() -> int:
    """Cores this process may run on (its CPU affinity where Python can read it, as a farm
    node's ``taskset`` sets it), at least 1."""
    count = getattr(os, "process_cpu_count", os.cpu_count)()  # Python 3.13+, else all
    return max(1, count or 1)


def _pixels(x0: int, y0: int, x1: int, y1: int) -> tuple[np.ndarray, np.ndarray]:
    """Pixel coordinates (x, y) of a rectangle, row by row from the bottom."""
    xs, ys = np.meshgrid(np.arange(x0, x1), np.arange(y0, y1))
    return xs.reshape(-1), ys.reshape(-1)


@dataclass
class SharedBVH:
    """What renders of one scene from different cameras (the viewport's views) share:
    they bake around one ``origin`` (metres, world space), so every mesh keeps its
    Embree scenes in ``scenes`` from one render to the next."""

    origin: np.ndarray
    scenes: dict = field(default_factory=dict)


class Renderer:
    """Validates and bakes a :class:`Scene` (or one per instant of the shutter) once, then
    renders any set of tiles."""

    def __init__(
        self,
        scene: Scene | Sequence[Scene],
        settings: RenderSettings,
        should_stop: Callable[[], bool] | None = None,
        shared: SharedBVH | None = None,
    ) -> None:
        """``scene``, or the scene at the instants of the shutter for motion blur (see
        :mod:`engine.tracer.shutter`; the first instant stands for the render in
        :attr:`plan` and the other per-render attributes). Raises :class:`RenderAborted`
        when ``should_stop`` says so between the instants' bakes. With ``shared``, one
        scene whose meshes are those of every render given the same ``shared`` (only the
        camera differs) reuses their Embree scenes."""
        keep_freed_heap()
        scenes = [scene] if isinstance(scene, Scene) else list(scene)
        if not scenes:
            raise SceneError("no scene to render: the shutter has no instants")
        self.scenes = scenes
        settings = replace(settings, passes=check_names(tuple(settings.passes)))
        self.settings = settings
        self.stats = Stats()
        self._abort = threading.Event()  # set when a render is cancelled
        # Instants bake around the first one's camera; what does not move shares its BVH.
        if shared is None:
            scenes, still = still_first(scenes)
            origin = np.asarray(scenes[0].camera.matrix, np.float64)[:3, 3]
            bvhs: dict = {}
        else:
            if len(scenes) != 1:
                raise SceneError("shared Embree scenes serve one instant, not a shutter")
            still, origin, bvhs = len(scenes[0].meshes), shared.origin, shared.scenes
        self.moments: list[Moment] = []
        with self.stats.timed("build", wall=True):
            for instant in scenes:
                if self.moments and should_stop is not None and should_stop():
                    raise RenderAborted
                moment = Moment(instant, settings, self._abort, self.stats, origin, still, bvhs)
                self.moments.append(moment)
        self.plan.reasons.append(
            f"motion blur: on, {len(scenes)} instants of the shutter"
            if len(scenes) > 1
            else "motion blur: off, one instant"
        )
        self._lens = any(m.plan.depth_of_field for m in self.moments)

    @property
    def scene(self) -> Scene:
        return self.moments[0].scene

    @property
    def geometry(self) -> SceneGeometry:
        return self.moments[0].geometry

    @property
    def plan(self) -> Plan:
        return self.moments[0].plan

    @property
    def camera_media(self) -> tuple[float, ...]:
        return self.moments[0].camera_media

    @property
    def integrator(self) -> Integrator:
        """The first instant's wavefront tracer with its Embree scenes, built on first use
        (counted in the ``build`` seconds)."""
        return self.moments[0].integrator

    @property
    def accel(self) -> Accelerator:
        return self.integrator.accel

    @property
    def validation(self) -> ValidationReport:
        return self.geometry.report

    def tiles(self) -> list[tuple[int, int, int, int]]:
        """Square tiles of ``tile_size`` pixels covering the render region, bottom row first."""
        x0, y0, x1, y1 = self.settings.pixel_region()
        size = max(1, int(self.settings.tile_size))
        return [
            (x, y, min(x + size, x1), min(y + size, y1))
            for y in range(y0, y1, size)
            for x in range(x0, x1, size)
        ]

    def render_tile(
        self, tile: tuple[int, int, int, int], samples: tuple[int, int] | None = None
    ) -> TileResult:
        """Render one tile (see :meth:`trace_tile`), its counts added to ``stats``."""
        result, tile_stats = self.trace_tile(tile, samples)
        self.stats.merge(tile_stats)
        return result

    def trace_tile(
        self, tile: tuple[int, int, int, int], samples: tuple[int, int] | None = None
    ) -> tuple[TileResult, Stats]:
        """One tile (x0, y0, x1, y1), end-exclusive, rows from the bottom, and its own
        ray counts and stage times.

        ``samples`` = (begin, end) traces only those of each pixel's samples (of the
        ``pixel_samples`` a full render takes), every pixel all of them: a progressive
        render's pass; the mean of the passes' pixels, weighted by their sample counts,
        is the full render's.

        With ``adaptive_threshold > 0`` every pixel first takes ``ADAPTIVE_FIRST_SAMPLES``
        samples, and so does a one-pixel ring around the tile; a pixel takes the
        rest of its samples when they spread by more than the threshold (displayed
        colour or coverage) or when its mean differs that much from a neighbour's
        (an edge its own first samples missed). The ring is traced by both tiles
        it borders, so the decision does not depend on the tiling; it costs about
        4 / tile_size more first samples (6 % at 64 px), counted as camera rays.
        """
        x0, y0, x1, y1 = tile
        s = self.settings
        spp = s.pixel_samples
        w, h = x1 - x0, y1 - y0
        start = time.perf_counter()
        tile_stats = Stats()
        if samples is None and s.adaptive_threshold > 0.0 and spp > ADAPTIVE_FIRST_SAMPLES:
            sums = self._adaptive_sums(tile, spp, tile_stats)
        else:
            begin, end = (0, spp) if samples is None else samples
            buf = self._trace_samples(*_pixels(x0, y0, x1, y1), begin, end, spp, tile_stats)
            with tile_stats.timed("film"):
                sums = accumulate(buf, w * h, end - begin, begin)
        with tile_stats.timed("film"):
            rgba, depth, normal, passes = finish(
                sums, w, h, self.scene.world.camera_sees_background, s.crypto_levels
            )
        tile_stats.add_seconds("tile", time.perf_counter() - start)
        return TileResult(x0, y0, x1, y1, rgba, depth, normal, passes), tile_stats

    def trace_pixels(self, px: np.ndarray, py: np.ndarray) -> np.ndarray:
        """(n, 4) float32 RGBA of pixels (px, py) from their first sample alone (through
        the pixel centre): a quick coarse look, traced in the caller's thread."""
        stats = Stats()
        buf = self._trace_samples(px, py, 0, 1, self.settings.pixel_samples, stats)
        rgba, _, _, _ = finish(
            accumulate(buf, len(px), 1), len(px), 1, self.scene.world.camera_sees_background
        )
        self.stats.merge(stats)
        return rgba.reshape(-1, 4)

    def _adaptive_sums(self, tile: tuple[int, int, int, int], spp: int, stats: Stats) -> PixelSums:
        x0, y0, x1, y1 = tile
        s = self.settings
        first = ADAPTIVE_FIRST_SAMPLES
        # The tile and a one-pixel ring around it, inside the image.
        rx0, ry0 = max(x0 - 1, 0), max(y0 - 1, 0)
        rx1, ry1 = min(x1 + 1, s.width), min(y1 + 1, s.height)
        rw, rh = rx1 - rx0, ry1 - ry0
        buf = self._trace_samples(*_pixels(rx0, ry0, rx1, ry1), 0, first, spp, stats)
        with stats.timed("film"):
            ring = accumulate(buf, rw * rh, first)
            spread = displayed_range(buf, rw * rh, first).reshape(rh, rw)
            # edges on transparent film and around holdouts count too
            coverage = ((ring.clear + ring.held_out) / first)[:, None]
            mean = np.concatenate([np.clip(ring.rgb / first, 0.0, 1.0), coverage], axis=1)
            mean = mean.reshape(rh, rw, 4)
            step = np.zeros((rh, rw))
            for a, b in (
                ((slice(1, None),), (slice(None, -1),)),
                ((slice(None), slice(1, None)), (slice(None), slice(None, -1))),
            ):
                jump = np.abs(mean[a] - mean[b]).max(axis=-1)
                step[a] = np.maximum(step[a], jump)
                step[b] = np.maximum(step[b], jump)
            inside = (slice(y0 - ry0, y1 - ry0), slice(x0 - rx0, x1 - rx0))
            # Written as "not within": a non-finite sample makes its pixel refine, not hide.
            within = np.maximum(spread, step) <= s.adaptive_threshold
            refine = ~within[inside].reshape(-1)
            keep = np.zeros((rh, rw), bool)
            keep[inside] = True
            sums = ring.take(np.flatnonzero(keep.reshape(-1)))
        rows = np.flatnonzero(refine)
        if rows.size:
            w = x1 - x0
            more = self._trace_samples(x0 + rows % w, y0 + rows // w, first, spp, spp, stats)
            with stats.timed("film"):
                sums.add(rows, accumulate(more, rows.size, spp - first, first))
        return sums

    def _trace_samples(
        self, px: np.ndarray, py: np.ndarray, begin: int, end: int, spp: int, stats: Stats
    ) -> SampleBuffers:
        """Samples ``begin..end-1`` of pixels (px, py), consecutive per pixel.

        ``spp`` is the pixel's full sample count. Sample 0 goes through the pixel centre (as
        in Cycles, so the passes taken from it are not jittered); the others are spread by
        the pixel filter.
        """
        s = self.settings
        n = end - begin
        with stats.timed("camera"):
            x = np.repeat(px, n) + 0.5
            y = np.repeat(py, n) + 0.5
            pixel_index = (py.astype(np.int64) * s.width + px).astype(np.uint64)
            pixel = np.repeat(pixel_index, n)
            sample = np.tile(np.arange(begin, end, dtype=np.uint64), px.shape[0])
            if spp > 1:
                fu, fv = pixel_samples_2d(pixel_index, begin, end, FILTER_DIMENSION, s.seed)
                ox, oy = filter_offsets(fu, fv, s.pixel_filter, s.filter_width_px)
                centre = sample == 0  # as in Cycles: unjittered first-sample passes
                ox[centre], oy[centre] = 0.0, 0.0
                x += ox
                y += oy
            lens = None
            if self._lens:
                lens = pixel_samples_2d(
                    pixel_index, begin, end, LENS_DIMENSION, s.seed, LENS_GENERATORS
                )
        if len(self.moments) == 1:
            return self.moments[0].trace(x, y, lens, pixel, sample, stats)
        instant = shutter_instants(pixel, sample, len(self.moments), s.seed)
        buf = SampleBuffers.zeros(len(pixel), s.passes)
        for k, moment in enumerate(self.moments):
            rows = np.flatnonzero(instant == k)
            if rows.size:
                part_lens = None if lens is None else (lens[0][rows], lens[1][rows])
                part = moment.trace(x[rows], y[rows], part_lens, pixel[rows], sample[rows], stats)
                buf.put(rows, part)
        return buf

    def render_tiles(
        self,
        tiles: list[tuple[int, int, int, int]] | None = None,
        should_stop: Callable[[], bool] | None = None,
        samples: tuple[int, int] | None = None,
    ) -> Iterator[TileResult]:
        """Yield tiles in the caller's thread as workers finish them.

        ``samples`` = (begin, end) renders only those samples of every pixel (see
        :meth:`trace_tile`), on threads.

        ``should_stop`` is polled from the caller's thread every ``STOP_POLL_S``
        seconds while it waits for tiles; once it returns true, no tile starts any
        more and running ones stop without a result (threads at their next bounce or
        shadow batch, worker processes at once), so only finished tiles are yielded.
        A caller that stops iterating early stops the running tiles the same way.
        The wall-clock ``trace`` time excludes the time the caller spends with
        each tile (writing it to Blender, say).
        """
        self._abort.clear()
        pending = deque(self.tiles() if tiles is None else tiles)
        if should_stop is not None and should_stop():
            return
        workers = max(1, min(int(self.settings.threads) or usable_cores(), len(pending)))
        try:
            processes = (
                None
                if samples is not None
                else self._start_processes(workers, list(pending), should_stop)
            )
        except RenderAborted:
            return
        if processes is None:
            for moment in self.moments:  # built before the clock starts, not in a tile
                if should_stop is not None and should_stop():
                    return
                _ = moment.integrator
        else:
            workers = len(processes.processes)  # fewer where memory allows fewer
        clock = time.perf_counter()
        lock = threading.Lock()
        # Tiles started and not yet yielded: one more than the workers (each process is
        # also sent its next tile ahead), so no worker waits while the caller writes a
        # tile, and a stop leaves few finished tiles to yield.
        slots = threading.Semaphore(workers + 1 if processes is None else 2 * workers)

        def next_tile() -> tuple[int, int, int, int] | None:
            while not slots.acquire(timeout=STOP_POLL_S):
                if self._abort.is_set():
                    return None
            with lock:
                if pending and not self._abort.is_set():
                    return pending.popleft()
            slots.release()
            return None

        finished: queue.SimpleQueue = queue.SimpleQueue()  # tiles, errors, and _WORKER_DONE
        if processes is None:
            loops = [(self._thread_loop, (samples,)) for _ in range(workers)]
        else:
            loops = [(self._process_loop, (index, processes)) for index in range(workers)]
        threads = [
            threading.Thread(target=loop, args=(*args, next_tile, finished), daemon=True)
            for loop, args in loops
        ]
        running = 0  # threads started and not yet done
        try:
            for thread in threads:
                thread.start()
                running += 1
            while running:
                if not self._abort.is_set() and should_stop is not None and should_stop():
                    self._stop(processes)
                try:
                    item = finished.get(timeout=STOP_POLL_S)
                except queue.Empty:
                    continue
                if item is _WORKER_DONE:
                    running -= 1
                elif isinstance(item, BaseException):
                    raise item
                else:
                    slots.release()
                    self.stats.add_seconds("trace", time.perf_counter() - clock, wall=True)
                    yield item
                    clock = time.perf_counter()
        finally:
            if running:  # left early (the caller stopped iterating, or an error)
                self._stop(processes)
            if not sys.is_finalizing():  # at interpreter exit daemon threads never finish
                for thread in threads:
                    if thread.ident is not None:
                        thread.join()
            if processes is not None:
                processes.close()
        self.stats.add_seconds("trace", time.perf_counter() - clock, wall=True)

    def _thread_loop(
        self,
        samples: tuple[int, int] | None,
        next_tile: Callable,
        finished: queue.SimpleQueue,
    ) -> None:
        """A worker thread: render tiles here until none is left or the render stops."""
        try:
            while (tile := next_tile()) is not None:
                finished.put(self.render_tile(tile, samples))
        except RenderAborted:
            pass
        except BaseException as error:  # noqa: BLE001 - raised again in the caller's thread
            self._abort.set()
            finished.put(error)
        finally:
            finished.put(_WORKER_DONE)

    def _process_loop(
        self, index: int, processes: ProcessPool, next_tile: Callable, finished: queue.SimpleQueue
    ) -> None:
        """A thread feeding worker process ``index`` and collecting its tiles."""
        try:
            for result, tile_stats in processes.stream(index, next_tile):
                self.stats.merge(tile_stats)
                finished.put(result)
        except RenderAborted:
            pass
        except BaseException as error:  # noqa: BLE001 - raised again in the caller's thread
            self._stop(processes)
            finished.put(error)
        finally:
            finished.put(_WORKER_DONE)

    def _start_processes(
        self,
        workers: int,
        tiles: list[tuple[int, int, int, int]],
        should_stop: Callable[[], bool] | None,
    ) -> ProcessPool | None:
        """Worker processes for this render, or None to render on threads here; says which
        in ``stats.workers``. Raises RenderAborted if ``should_stop`` says so meanwhile."""
        kind = self.settings.workers
        samples = sum((x1 - x0) * (y1 - y0) for x0, y0, x1, y1 in tiles)
        samples *= self.settings.pixel_samples
        threads = f"{workers} thread{'s' if workers > 1 else ''}"
        self.stats.workers = threads
        if (
            workers < 2
            or kind == WorkerKind.THREADS
            or (kind == WorkerKind.AUTO and samples < PROCESS_MIN_SAMPLES)
        ):
            return None
        try:
            with self.stats.timed("start workers", wall=True):
                processes = ProcessPool(
                    self.scenes,
                    self.settings,
                    workers,
                    should_stop,
                    triangles=sum(len(m.geometry.triangles) for m in self.moments),
                    tile_samples=max((x1 - x0 + 2) * (y1 - y0 + 2) for x0, y0, x1, y1 in tiles)
                    * self.settings.pixel_samples,  # with the adaptive ring
                )
        except RenderAborted:
            self.stats.workers = "none (stopped while worker processes started)"
            raise
        except WorkerFailed as error:
            self.stats.workers = f"{threads} (worker processes did not start: {first_line(error)})"
            return None
        count = len(processes.processes)
        limited = f" (memory allows {count} of {workers})" if count < workers else ""
        self.stats.workers = f"{count} processes{limited}"
        return processes

    def _stop(self, processes: ProcessPool | None) -> None:
        """Stop running tiles: threads at their next bounce, processes at once."""
        self._abort.set()
        if processes is not None:
            processes.kill()

    def render_image(self) -> Image:
        """The whole region as one image (convenience for tests and the CLI)."""
        x0, y0, x1, y1 = self.settings.pixel_region()
        h, w = y1 - y0, x1 - x0
        rgba = np.zeros((h, w, 4), np.float32)
        depth = np.zeros((h, w), np.float32)
        normal = np.zeros((h, w, 3), np.float32)
        passes = {}
        for name in self.settings.passes:
            spec = AOVS[name]
            channels = (
                2 * self.settings.crypto_levels if spec.reduce == Reduce.RANKED else spec.channels
            )
            passes[name] = np.zeros((h, w) if channels == 1 else (h, w, channels), np.float32)
        for t in self.render_tiles():
            sl = (slice(t.y0 - y0, t.y1 - y0), slice(t.x0 - x0, t.x1 - x0))
            rgba[sl], depth[sl], normal[sl] = t.rgba, t.depth, t.normal
            for name, values in t.aovs.items():
                passes[name][sl] = values
        return Image(rgba, depth, normal, passes)
