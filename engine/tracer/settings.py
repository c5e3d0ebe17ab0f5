"""Render settings the tracer needs: image size, quality knobs, tiling."""

from __future__ import annotations

import enum
from dataclasses import dataclass


class PixelFilter(enum.IntEnum):
    BOX = 0
    BLACKMAN_HARRIS = 1


class WorkerKind(enum.IntEnum):
    """What renders the tiles when there is more than one worker."""

    AUTO = 0  # processes for renders of at least PROCESS_MIN_SAMPLES camera samples
    THREADS = 1  # threads in this process (no start-up cost, no extra memory)
    PROCESSES = 2  # one Python process per worker (see engine.tracer.processes)


# Below this many camera samples (1920 x 1080 at 2 samples, 1000 x 1000 at 4) a render
# starts no processes: their start-up (about 0.2 s, and a copy of the scene each) can cost
# more than the other cores give. Measured on 2 cores (./whitted bench workers
# --percentage 200): at 1.2 million samples processes won for whitted_1980 (1.04 s against
# 1.30 s on threads) and lost for light_point (0.58 s against 0.54 s).
PROCESS_MIN_SAMPLES = 4_000_000


@dataclass
class RenderSettings:
    """Image and quality settings.

    Pixel (x, y) has y = 0 at the bottom row, as in Blender's render results.
    ``region`` is the (x0, y0, x1, y1) pixel rectangle to render, end-exclusive;
    ``None`` renders the whole image (a render border sets it).
    """

    width: int = 640
    height: int = 480
    pixel_aspect_x: float = 1.0
    pixel_aspect_y: float = 1.0
    samples: int = 4  # anti-aliasing samples per pixel (at most, when adaptive)
    # Adaptive anti-aliasing: pixels whose first samples differ by less than this
    # (displayed colour in [0, 1], or coverage) stop there; 0 = every pixel takes all.
    adaptive_threshold: float = 0.0
    max_depth: int = 8  # camera ray = depth 0; reflection/refraction add one
    min_contribution: float = 1e-3  # rays whose weight falls below this end
    shadow_samples: int = 16  # per soft light per hit; hard lights take one
    # rays per hit that find the share of the world's ambient light reaching it past the
    # scene within World.ao_distance; 0: the classic ambient term, unoccluded
    ambient_occlusion_samples: int = 0
    pixel_filter: PixelFilter = PixelFilter.BLACKMAN_HARRIS
    filter_width_px: float = 1.5
    threads: int = 0  # workers; 0 = one per core
    workers: WorkerKind = WorkerKind.AUTO
    tile_size: int = 64
    seed: int = 0
    region: tuple[int, int, int, int] | None = None
    # Render passes beyond Combined, Depth and Normal (names of engine.tracer.aovs.AOVS)
    passes: tuple[str, ...] = ()
    crypto_levels: int = 6  # (id, coverage) pairs the Cryptomatte passes keep per pixel

    @property
    def pixel_samples(self) -> int:
        """Camera samples the renderer traces per pixel (at most, when adaptive): >= 1."""
        return max(1, int(self.samples))

    def pixel_region(self) -> tuple[int, int, int, int]:
        if self.region is None:
            return (0, 0, self.width, self.height)
        x0, y0, x1, y1 = self.region
        x0, x1 = max(0, min(x0, self.width)), max(0, min(x1, self.width))
        y0, y1 = max(0, min(y0, self.height)), max(0, min(y1, self.height))
        return (x0, y0, max(x0, x1), max(y0, y1))
