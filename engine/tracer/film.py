"""Samples to pixels: every sample has weight one (the filter was importance
sampled when the camera rays were made), so a pixel is the mean of its own
samples and tiles never share pixels. With adaptive anti-aliasing a pixel
takes its remaining samples only when its first ones disagree."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .aovs import AOVS, Reduce
from .cryptomatte import ranked
from .integrator import SampleBuffers
from .vec import divide

BACKGROUND_DEPTH = 1e10  # Blender's depth value where nothing was hit


@dataclass
class TileResult:
    """One rendered rectangle; rows go bottom-up, as in Blender's render results."""

    x0: int
    y0: int
    x1: int
    y1: int
    rgba: np.ndarray  # (h, w, 4) float32 linear RGB, premultiplied alpha
    depth: np.ndarray  # (h, w) float32 camera z-depth, BACKGROUND_DEPTH on a miss
    normal: np.ndarray  # (h, w, 3) float32 world-space shading normal, 0 on a miss
    # the render passes asked for (engine.tracer.aovs), name -> (h, w) or (h, w, c) float32
    aovs: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def width(self) -> int:
        return self.x1 - self.x0

    @property
    def height(self) -> int:
        return self.y1 - self.y0


@dataclass
class PixelSums:
    """Per-pixel sums over the samples taken so far, float64."""

    rgb: np.ndarray  # (p, 3) radiance
    clear: np.ndarray  # (p,) see-through weight that reached the background
    held_out: np.ndarray  # (p,) weight of camera paths that met a holdout
    depth: np.ndarray  # (p,) sample 0's first-hit depth (0 where it hit nothing)
    hits: np.ndarray  # (p,) 1 where sample 0 hit something
    normal: np.ndarray  # (p, 3)
    count: np.ndarray  # (p,) samples taken
    aovs: dict[str, np.ndarray]  # render pass -> (p,) or (p, c) sums (FIRST: sample 0's)
    # ranked pass -> its hits as (pixel, id, weight) arrays, ranked when the pixel is done
    crypto: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]] = field(default_factory=dict)

    def take(self, rows: np.ndarray) -> PixelSums:
        """The sums of the pixels ``rows`` only."""
        position = np.full(self.count.shape[0], -1, np.int64)
        position[rows] = np.arange(len(rows))
        crypto = {}
        for name, (pixel, ids, weight) in self.crypto.items():
            keep = np.flatnonzero(position[pixel] >= 0)
            crypto[name] = (position[pixel[keep]], ids[keep], weight[keep])
        return PixelSums(
            self.rgb[rows],
            self.clear[rows],
            self.held_out[rows],
            self.depth[rows],
            self.hits[rows],
            self.normal[rows],
            self.count[rows],
            {name: values[rows] for name, values in self.aovs.items()},
            crypto,
        )

    def add(self, rows: np.ndarray, other: PixelSums) -> None:
        """Add ``other`` (sums for the pixels ``rows``) into these sums."""
        for name in ("rgb", "clear", "held_out", "depth", "hits", "normal", "count"):
            getattr(self, name)[rows] += getattr(other, name)
        for name, values in other.aovs.items():
            self.aovs[name][rows] += values
        for name, (pixel, ids, weight) in other.crypto.items():
            mine = self.crypto[name]
            self.crypto[name] = (
                np.concatenate([mine[0], rows[pixel]]),
                np.concatenate([mine[1], ids]),
                np.concatenate([mine[2], weight]),
            )


def accumulate(buf: SampleBuffers, n_pixels: int, spp: int, begin: int = 0) -> PixelSums:
    """Sum ``spp`` consecutive samples per pixel, samples ``begin..begin+spp-1``, in a fixed
    order (identical for any tiling). The depth is sample 0's, as in Cycles: through the
    pixel centre, and never a blend of two surfaces' depths at an edge."""
    rad = buf.radiance.reshape(n_pixels, spp, 3)
    transp = buf.transparency.reshape(n_pixels, spp)
    held = buf.holdout.reshape(n_pixels, spp)
    depth = buf.depth.reshape(n_pixels, spp)
    normal = buf.normal.reshape(n_pixels, spp, 3)
    sums = PixelSums(
        np.zeros((n_pixels, 3)),
        np.zeros(n_pixels),
        np.zeros(n_pixels),
        np.zeros(n_pixels),
        np.zeros(n_pixels),
        np.zeros((n_pixels, 3)),
        np.full(n_pixels, float(spp)),
        {},
    )
    for j in range(spp):
        sums.rgb += rad[:, j]
        sums.clear += transp[:, j]
        sums.held_out += held[:, j]
        sums.normal += normal[:, j]
    if begin == 0:
        hit = np.isfinite(depth[:, 0])
        sums.depth += np.where(hit, depth[:, 0], 0.0)
        sums.hits += hit
    for name, values in buf.aovs.items():
        per_pixel = values.reshape(n_pixels, spp, -1)
        if AOVS[name].reduce == Reduce.FIRST:  # written at sample 0 only
            total = per_pixel[:, 0].copy() if begin == 0 else np.zeros_like(per_pixel[:, 0])
        else:
            total = per_pixel[:, 0].copy()
            for j in range(1, spp):
                total += per_pixel[:, j]
        sums.aovs[name] = total if values.ndim == 2 else total[:, 0]
    for name, hits in buf.crypto.items():
        sample = np.concatenate([h[0] for h in hits]) if hits else np.zeros(0, np.int64)
        ids = np.concatenate([h[1] for h in hits]) if hits else np.zeros(0, np.float32)
        weight = np.concatenate([h[2] for h in hits]) if hits else np.zeros(0)
        sums.crypto[name] = (sample // spp, ids, weight)  # a pixel's samples are consecutive
    return sums


def displayed_range(buf: SampleBuffers, n_pixels: int, spp: int) -> np.ndarray:
    """(p,) largest spread between a pixel's samples, in display terms.

    Radiance is clipped to [0, 1] per channel (what a display can show) and the
    see-through and held-out weights count as a fourth channel, so edges against a
    transparent film or a holdout are refined too.
    """
    rgb = np.clip(buf.radiance.reshape(n_pixels, spp, 3), 0.0, 1.0)
    clear = (buf.transparency + buf.holdout).reshape(n_pixels, spp, 1)
    values = np.concatenate([rgb, clear], axis=2)
    return (values.max(axis=1) - values.min(axis=1)).max(axis=1)


def finish(
    sums: PixelSums, width: int, height: int, opaque_film: bool, crypto_levels: int = 6
) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    """Pixel means as (h, w, ...) float32 buffers: RGBA, depth, normal and the render
    passes asked for (Cryptomatte ones as ``crypto_levels`` (id, coverage) pairs)."""
    count = sums.count
    rgb = divide(sums.rgb, count)
    clear = sums.held_out if opaque_film else sums.clear + sums.held_out  # holdouts: any film
    alpha = np.clip(1.0 - clear / count, 0.0, 1.0)
    rgba = np.concatenate([rgb, alpha[:, None]], axis=1)
    z = np.where(sums.hits > 0, sums.depth / np.maximum(sums.hits, 1), BACKGROUND_DEPTH)
    shape = (height, width)
    passes = {}
    for name, total in sums.aovs.items():
        spec = AOVS[name]
        value = total
        if spec.divide_by is not None:  # a ratio of sums, as Cycles divides its light passes
            albedo = sums.aovs[spec.divide_by]
            value = np.where(albedo > 0.0, total / np.where(albedo > 0.0, albedo, 1.0), 0.0)
        elif spec.reduce == Reduce.MEAN:
            value = total / count if total.ndim == 1 else divide(total, count)
        if spec.complement:
            value = 1.0 - value
        passes[name] = value.reshape(*shape, *total.shape[1:]).astype(np.float32)
    for name, (pixel, ids, weight) in sums.crypto.items():
        pairs = ranked(pixel, ids, weight, count, crypto_levels)
        passes[name] = pairs.reshape(*shape, 2 * crypto_levels)
    return (
        rgba.reshape(*shape, 4).astype(np.float32),
        z.reshape(shape).astype(np.float32),
        divide(sums.normal, count).reshape(*shape, 3).astype(np.float32),
        passes,
    )
