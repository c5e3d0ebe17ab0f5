"""An image refined while it is looked at: the viewport's render.

A :class:`ProgressiveRender` traces one scene in a thread of its own: first coarse
blocks of pixels (one sample through the centre of one pixel per block, blocks halving
in size), then pass after pass over every pixel, each pass taking the next samples of
the final render's sequence. After the pass that reaches sample ``n`` the image is the
mean of each pixel's first ``n`` samples: what a final render with ``n`` samples shows
(to float32 rounding). It reads no Blender data and can be stopped at any time.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

import numpy as np

from .errors import RenderAborted, SceneError
from .renderer import Renderer
from .scene import Scene
from .settings import RenderSettings

COARSE_BLOCK_PX = 16  # side of the first look's blocks; then 8, 4, 2, then every pixel
PASS_SAMPLES_MAX = 8  # samples of one pass at most (passes double from 1 up to this)


@dataclass(frozen=True)
class Snapshot:
    """What a progressive render shows now."""

    version: int  # grows with every new image; 0: none yet
    rgba: np.ndarray | None  # (height, width, 4) float32 linear, premultiplied; row 0 = bottom
    samples: int  # samples per pixel in ``rgba``; 0 while it shows coarse blocks
    total: int  # samples the render takes in all
    error: str | None = None  # one line, when the render failed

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
    """One scene rendered progressively in a daemon thread; :meth:`snapshot` reads the
    latest image from any thread. A new scene or view needs a new ProgressiveRender
    (stop the old one first)."""

    def __init__(self, scene: Scene, settings: RenderSettings) -> None:
        """``settings.samples`` is the number of samples the image converges to; the
        render uses threads only (``settings.threads`` of them, 0 = one per core)."""
        self.scene = scene
        self.settings = settings
        self._stop = threading.Event()
        self._lock = threading.Lock()
        total = settings.pixel_samples
        self._snapshot = Snapshot(0, None, 0, total)
        self._thread = threading.Thread(target=self._run, daemon=True, name="whitted-viewport")

    def start(self) -> ProgressiveRender:
        self._thread.start()
        return self

    def stop(self, wait: bool = True) -> None:
        """Stop at the next bounce of the running tiles; with ``wait``, until the thread ends."""
        self._stop.set()
        if wait and self._thread.ident is not None:
            self._thread.join()

    def join(self, timeout: float | None = None) -> bool:
        """Wait for the render to finish (or stop); True when it has."""
        self._thread.join(timeout)
        return not self._thread.is_alive()

    @property
    def refining(self) -> bool:
        """Whether a newer image is still to come (not done, not stopped)."""
        return not self._stop.is_set() and not self.snapshot().done

    def snapshot(self) -> Snapshot:
        with self._lock:
            return self._snapshot

    def _publish(self, rgba: np.ndarray | None, samples: int, error: str | None = None) -> None:
        with self._lock:
            old = self._snapshot
            self._snapshot = Snapshot(old.version + 1, rgba, samples, old.total, error)

    def _run(self) -> None:
        try:
            self._render()
        except RenderAborted:
            pass
        except SceneError as error:
            self._publish(self.snapshot().rgba, 0, str(error))
        except Exception as error:  # noqa: BLE001 - shown in the viewport in one line
            message = f"internal error: {type(error).__name__}: {error}".splitlines()[0]
            self._publish(self.snapshot().rgba, 0, message)

    def _render(self) -> None:
        stopped = self._stop.is_set
        renderer = Renderer(self.scene, self.settings, stopped)
        width, height = self.settings.width, self.settings.height
        block = COARSE_BLOCK_PX
        while block > 1 and not stopped():
            rgba = renderer.trace_pixels(*coarse_pixels(width, height, block))
            self._publish(blocks_to_image(rgba, width, height, block), 0)
            block //= 2
        sums = np.zeros((height, width, 4))
        for begin, end in pass_sizes(self.settings.pixel_samples):
            tiles = renderer.render_tiles(should_stop=stopped, samples=(begin, end))
            for tile in tiles:
                sums[tile.y0 : tile.y1, tile.x0 : tile.x1] += tile.rgba * (end - begin)
            if stopped():
                return
            self._publish((sums / end).astype(np.float32), end)
