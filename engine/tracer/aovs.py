"""Render passes beside Combined, Depth and Normal, made only when a render asks for them.

Each pass is a buffer per camera sample, filled by the integrator where the sample's path
meets a surface, and reduced to pixels by the film as Cycles reduces it:

- ``MEAN`` passes average the pixel's samples (mist);
- ``FIRST`` passes keep what the pixel's sample 0 saw (object and material index,
  position), since indices and positions do not average across an edge.

Passes cast no rays: they read hits the image traces anyway.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np


class Reduce(enum.Enum):
    MEAN = "mean"  # average over the pixel's samples
    FIRST = "first"  # the pixel's sample 0


@dataclass(frozen=True)
class AovSpec:
    name: str
    channels: int
    reduce: Reduce
    # The film writes 1 - mean: the buffer holds what Cycles accumulates for mist, the
    # visible share of each layer not yet fogged, so a miss needs no write.
    complement: bool = False


AOVS = {
    spec.name: spec
    for spec in (
        AovSpec("mist", 1, Reduce.MEAN, complement=True),
        AovSpec("object_index", 1, Reduce.FIRST),
        AovSpec("material_index", 1, Reduce.FIRST),
        AovSpec("position", 3, Reduce.FIRST),
    )
}


def check_names(names: tuple[str, ...]) -> tuple[str, ...]:
    """``names`` if each is a known pass, else ValueError naming the unknown ones."""
    unknown = [name for name in names if name not in AOVS]
    if unknown:
        raise ValueError(f"unknown render passes {unknown}; known: {sorted(AOVS)}")
    return names


def zeros(names: tuple[str, ...], samples: int) -> dict[str, np.ndarray]:
    """Per-sample buffers of the passes ``names``: (samples,) or (samples, channels)."""
    return {
        name: np.zeros(samples if AOVS[name].channels == 1 else (samples, AOVS[name].channels))
        for name in names
    }


def mist_factor(distance: np.ndarray, start: float, depth: float, falloff: float) -> np.ndarray:
    """Cycles' mist in [0, 1] at ``distance`` (m) from the camera: 0 before ``start``, 1
    beyond ``start + depth``, ``((d - start) / depth) ** falloff`` between (falloff 2:
    Blender's Quadratic, 1: Linear, 0.5: Inverse Quadratic)."""
    inv_depth = 1.0 / depth if depth > 0.0 else 0.0
    linear = np.clip((distance - start) * inv_depth, 0.0, 1.0)
    return linear if falloff == 1.0 else np.power(linear, falloff)
