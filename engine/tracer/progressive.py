"""An image refined while it is looked at: the viewport's render.

A :class:`ProgressiveRender` traces the latest scene asked of it in one thread of its
own: first coarse blocks of pixels (one sample through the centre of one pixel per
block, blocks halving in size), then pass after pass over every pixel, each pass taking
the next samples of the final render's sequence. After the pass that reaches sample
``n`` the image is the mean of each pixel's first ``n`` samples: what a final render
with ``n`` samples shows (to float32 rounding). A new request stops the running one at
its next bounce or chunk of pixels; until the new one has an image the old one stays
on show. It reads no Blender data.
"""

from __future__ import annotations

import itertools
import threading
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from .errors import RenderAborted, SceneError
from .renderer import Renderer, SharedBVH, usable_cores
from .scene import Scene
from .settings import RenderSettings

COARSE_BLOCK_PX = 16  # side of the first look's blocks; then 8, 4, 2, then every pixel
COARSE_CHUNK = 16384  # coarse pixels per task of the worker threads (each asks to stop)
PASS_SAMPLES_MAX = 8  # samples of one pass at most (passes double from 1 up to this)
_VERSIONS = itertools.count(1)  # of the images published, in every ProgressiveRender


@dataclass(frozen=True)
class Snapshot:
    """What a progressive render shows now."""

    version: int  # grows with every new image of any ProgressiveRender; 0: none yet
    rgba: np.ndarray | None  # (height, width, 4) float32 linear, premultiplied; row 0 = bottom
    samples: int  # samples per pixel of the request's image; 0: coarse blocks, or older
    total: int  # samples the request takes in all
    error: str | None = None  # one line, when the request failed

    @property
    def done(self) -> bool:
        return self.error is not None or self.samples >= self.total


def pass_sizes(total: int, maximum: int = PASS_SAMPLES_MAX) -> list[tuple[int, int]]:
    """Sample ranges (begin, end) of the passes up to ``total``: 1, 1, 2, 4, ... samples,
    at most ``maximum`` each, so the first images come fast and later passes waste
    little on starting."""
    ranges, begin, size = [], 0, 1
    while begin < total:
        end = min(begin + size, total)
        ranges.append((begin, end))
        if begin > 0:
            size = min(2 * size, maximum)
        begin = end
    return ranges


def coarse_pixels(width: int, height: int, block: int) -> tuple[np.ndarray, np.ndarray]:
    """Pixel coordinates (x, y) of the centre pixel of each ``block``-sized block, row by
    row from the bottom (a partial block at the top or right takes its own centre)."""
    xs = np.minimum(np.arange(0, width, block) + block // 2, width - 1)
    ys = np.minimum(np.arange(0, height, block) + block // 2, height - 1)
    gx, gy = np.meshgrid(xs, ys)
    return gx.reshape(-1), gy.reshape(-1)


def blocks_to_image(rgba: np.ndarray, width: int, height: int, block: int) -> np.ndarray:
    """The (height, width, 4) image whose blocks take the colours ``rgba`` (one per block,
    in :func:`coarse_pixels` order)."""
    rows = -(-height // block)
    grid = rgba.reshape(rows, -1, 4)
    image = np.repeat(np.repeat(grid, block, axis=0), block, axis=1)
    return np.ascontiguousarray(image[:height, :width])


class ProgressiveRender:
    """Progressive renders, one at a time, in a daemon thread; :meth:`snapshot` reads the
    latest image from any thread."""

    def __init__(self) -> None:
        self._lock = threading.Condition()
        self._request: tuple | None = None  # (scene, settings, shared), not yet taken
        self._generation = 0  # of the latest request (or stop)
        self._closed = False
        self._busy = False  # a request is being rendered
        self._snapshot = Snapshot(0, None, 0, 0)
        self._thread = threading.Thread(target=self._serve, daemon=True, name="whitted-viewport")
        self._thread.start()

    def request(self, scene: Scene, settings: RenderSettings, shared: SharedBVH | None) -> None:
        """Render ``scene`` to ``settings.samples`` samples (on ``settings.threads``
        threads, 0 = one per core), stopping the running render; renders given the same
        ``shared`` must differ only by their camera."""
        with self._lock:
            self._generation += 1
            self._request = (scene, settings, shared)
            old = self._snapshot
            self._snapshot = Snapshot(old.version, old.rgba, 0, settings.pixel_samples)
            self._lock.notify()

    def stop(self) -> None:
        """Stop the running render at its next bounce; its last image stays."""
        with self._lock:
            self._generation += 1
            self._request = None
            self._lock.notify_all()

    def close(self, wait: bool = False) -> None:
        """Stop, and end the thread (with ``wait``, until it has ended)."""
        with self._lock:
            self.stop()
            self._closed = True
            self._lock.notify()
        if wait:
            self._thread.join()

    def wait(self, timeout: float | None = None) -> bool:
        """Wait until no request is left to render; True when none is."""
        with self._lock:
            return self._lock.wait_for(lambda: not self.refining, timeout)

    @property
    def refining(self) -> bool:
        """Whether a newer image is still to come."""
        with self._lock:
            return self._request is not None or self._busy

    def snapshot(self) -> Snapshot:
        with self._lock:
            return self._snapshot

    def _serve(self) -> None:
        while True:
            with self._lock:
                self._lock.wait_for(lambda: self._closed or self._request is not None)
                if self._closed:
                    return
                scene, settings, shared = self._request
                self._request, self._busy = None, True
                generation = self._generation

            def stopped(generation: int = generation) -> bool:
                return self._generation != generation

            try:
                self._render(scene, settings, shared, stopped, generation)
            except RenderAborted:
                pass
            except SceneError as error:
                self._publish(generation, None, 0, str(error))
            except Exception as error:  # noqa: BLE001 - shown in the viewport in one line
                message = f"internal error: {type(error).__name__}: {error}".splitlines()[0]
                self._publish(generation, None, 0, message)
            finally:
                scene = settings = shared = None  # hold nothing while idle
                with self._lock:
                    self._busy = False
                    self._lock.notify_all()

    def _publish(
        self,
        generation: int,
        rgba: np.ndarray | None,
        samples: int,
        error: str | None = None,
    ) -> None:
        """A request's new image (or its error), unless a newer request came meanwhile."""
        with self._lock:
            if generation != self._generation:
                return
            old = self._snapshot
            shown = old.rgba if rgba is None else rgba
            self._snapshot = Snapshot(next(_VERSIONS), shown, samples, old.total, error)

    def _render(self, scene, settings, shared, stopped, generation: int) -> None:
        renderer = Renderer(scene, settings, stopped, shared)
        width, height = settings.width, settings.height
        workers = int(settings.threads) or usable_cores()
        with ThreadPoolExecutor(workers, thread_name_prefix="whitted-coarse") as pool:
            block = COARSE_BLOCK_PX
            while block > 1:
                px, py = coarse_pixels(width, height, block)

                def trace(start: int, px=px, py=py) -> np.ndarray | None:
                    chunk = slice(start, start + COARSE_CHUNK)
                    return None if stopped() else renderer.trace_pixels(px[chunk], py[chunk])

                parts = list(pool.map(trace, range(0, len(px), COARSE_CHUNK)))
                if stopped():
                    return
                image = blocks_to_image(np.concatenate(parts), width, height, block)
                self._publish(generation, image, 0)
                block //= 2
        sums = np.zeros((height, width, 4))
        for begin, end in pass_sizes(settings.pixel_samples):
            for tile in renderer.render_tiles(should_stop=stopped, samples=(begin, end)):
                sums[tile.y0 : tile.y1, tile.x0 : tile.x1] += tile.rgba * (end - begin)
            if stopped():
                return
            self._publish(generation, (sums / end).astype(np.float32), end)
