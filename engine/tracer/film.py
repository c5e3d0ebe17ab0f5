"""Samples to pixels: every sample has weight one (the filter was importance
sampled when the camera rays were made), so a pixel is the mean of its own
samples and tiles never share pixels."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .integrator import SampleBuffers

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

    @property
    def width(self) -> int:
        return self.x1 - self.x0

    @property
    def height(self) -> int:
        return self.y1 - self.y0


def resolve(
    buf: SampleBuffers, width: int, height: int, spp: int, opaque_film: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Average ``spp`` consecutive samples per pixel into (h, w, ...) float32 buffers."""
    n_pix = width * height
    rad = buf.radiance.reshape(n_pix, spp, 3)
    transp = buf.transparency.reshape(n_pix, spp)
    depth = buf.depth.reshape(n_pix, spp)
    normal = buf.normal.reshape(n_pix, spp, 3)
    rgb = np.zeros((n_pix, 3))
    clear = np.zeros(n_pix)
    depth_sum = np.zeros(n_pix)
    depth_count = np.zeros(n_pix)
    normal_sum = np.zeros((n_pix, 3))
    for j in range(spp):  # a fixed summation order per pixel: identical for any tiling
        rgb += rad[:, j]
        clear += transp[:, j]
        hit = np.isfinite(depth[:, j])
        depth_sum += np.where(hit, depth[:, j], 0.0)
        depth_count += hit
        normal_sum += normal[:, j]
    rgb /= spp
    alpha = np.ones(n_pix) if opaque_film else np.clip(1.0 - clear / spp, 0.0, 1.0)
    rgba = np.concatenate([rgb, alpha[:, None]], axis=1)
    z = np.where(depth_count > 0, depth_sum / np.maximum(depth_count, 1), BACKGROUND_DEPTH)
    shape = (height, width)
    return (
        rgba.reshape(*shape, 4).astype(np.float32),
        z.reshape(shape).astype(np.float32),
        (normal_sum / spp).reshape(*shape, 3).astype(np.float32),
    )
