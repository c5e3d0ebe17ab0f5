"""Render passes beside Combined, Depth and Normal, made only when a render asks for them.

Each pass is a buffer per camera sample, filled by the integrator where the sample's path
meets a surface, and reduced to pixels by the film as Cycles reduces it:

- ``MEAN`` passes average the pixel's samples (mist, colours, emission, environment);
- ``FIRST`` passes keep what the pixel's sample 0 saw (object and material index,
  position), since indices and positions do not average across an edge.

Light passes split the Combined image by the path's first surface and by bounces, as
Cycles does. *Direct* is light one step from that surface: what lamps and the world give
it (Lambert and the ambient term's share of Kd into Diffuse; the highlight and the ambient
term's share beyond Kd, a Principled lobe's albedo, into Glossy), and the emission or
world its mirror (Glossy) or refraction (Transmission) ray meets first. *Indirect* is the
rest of what those rays bring back: lamp light on the surfaces they reach, and whatever
lies further bounces away. Diffuse Indirect stays black: no light bounces between diffuse
surfaces in Whitted's model. Light seen straight through cut-outs counts as seen by the
camera, and passing straight through counts as no bounce. Environment holds the world the
camera sees, also on transparent film (as in Cycles, so it can be composited back). *Color* passes hold the surface's albedos, and
direct and indirect are stored divided by them (a ratio of the pixel's sums, as Cycles
divides), so the compositor's recombination

    (DiffDir + DiffInd) DiffCol + (GlossDir + GlossInd) GlossCol
        + (TransDir + TransInd) TransCol + Emission + Environment = Combined

holds per pixel. Whitted's glass has no highlight of its own, so Transmission Direct holds
only the emission and world seen through one refracting surface (a solid's far side is a
second bounce: Transmission Indirect).

Passes cast no rays: they read hits the image traces anyway.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np


class Reduce(enum.Enum):
    MEAN = "mean"  # average over the pixel's samples
    FIRST = "first"  # the pixel's sample 0
    RANKED = "ranked"  # ids ranked by coverage (engine.tracer.cryptomatte)


@dataclass(frozen=True)
class AovSpec:
    name: str
    channels: int
    reduce: Reduce
    # The film writes 1 - mean: the buffer holds what Cycles accumulates for mist, the
    # visible share of each layer not yet fogged, so a miss needs no write.
    complement: bool = False
    # The colour pass the film divides this one by (per channel, 0 where it is 0)
    divide_by: str | None = None


# What a sample's path is, for the light passes: still the camera's (camera rays and what
# passes straight through cut-outs), or after its first surface's mirror or refraction,
# with BOUNCED set once it has met a further surface that bent it.
CAMERA_PATH, GLOSSY_PATH, TRANSMISSION_PATH, BOUNCED = 0, 1, 2, 4

LIGHT_PASSES = (
    "diffuse_direct",
    "diffuse_indirect",
    "diffuse_color",
    "glossy_direct",
    "glossy_indirect",
    "glossy_color",
    "transmission_direct",
    "transmission_indirect",
    "transmission_color",
    "emission",
    "environment",
)


def _light_pass(name: str) -> AovSpec:
    lobe, _, part = name.rpartition("_")
    divisor = f"{lobe}_color" if part in ("direct", "indirect") else None
    return AovSpec(name, 3, Reduce.MEAN, divide_by=divisor)


AOVS = {
    spec.name: spec
    for spec in (
        AovSpec("mist", 1, Reduce.MEAN, complement=True),
        AovSpec("object_index", 1, Reduce.FIRST),
        AovSpec("material_index", 1, Reduce.FIRST),
        AovSpec("position", 3, Reduce.FIRST),
        # (u, v, 1) of the UV map at each sample's first hit, averaged: the third channel
        # is the share of samples that saw a surface, as in Cycles
        AovSpec("uv", 3, Reduce.MEAN),
        *(_light_pass(name) for name in LIGHT_PASSES),
        # the share of the hemisphere (cosine-weighted) nothing hides within World.ao_distance
        # at each sample's first hit, grey (0 where the sample sees the world), as Cycles
        AovSpec("ao", 3, Reduce.MEAN),
        # what shadows leave of a shadow catcher's light, per channel, averaged over the
        # samples that reach a catcher by their weight (1 where the camera sees none): the
        # buffer holds what they take, divided by the weight that reached a catcher
        AovSpec(
            "shadow_catcher", 3, Reduce.MEAN, complement=True, divide_by="shadow_catcher_weight"
        ),
        AovSpec("shadow_catcher_weight", 3, Reduce.MEAN),
        # (id, coverage) pairs, 2 x RenderSettings.crypto_levels channels
        *(AovSpec(f"crypto_{kind}", 0, Reduce.RANKED) for kind in ("object", "material", "asset")),
    )
}


def check_names(names: tuple[str, ...]) -> tuple[str, ...]:
    """``names`` with the colour passes their direct and indirect passes are divided by,
    or ValueError naming the unknown ones."""
    unknown = [name for name in names if name not in AOVS]
    if unknown:
        raise ValueError(f"unknown render passes {unknown}; known: {sorted(AOVS)}")
    divisors = [AOVS[name].divide_by for name in names if AOVS[name].divide_by is not None]
    return tuple(dict.fromkeys([*names, *divisors]))


def wants_light(names: tuple[str, ...]) -> bool:
    """Whether any of ``names`` is a light pass."""
    return any(name in LIGHT_PASSES for name in names)


def zeros(names: tuple[str, ...], samples: int) -> dict[str, np.ndarray]:
    """Per-sample buffers of the passes ``names`` but the ranked ones: (samples,) or
    (samples, channels)."""
    return {
        name: np.zeros(samples if AOVS[name].channels == 1 else (samples, AOVS[name].channels))
        for name in names
        if AOVS[name].reduce != Reduce.RANKED
    }


def ranked_names(names: tuple[str, ...]) -> tuple[str, ...]:
    """The ranked (Cryptomatte) passes among ``names``."""
    return tuple(name for name in names if AOVS[name].reduce == Reduce.RANKED)


def mist_factor(distance: np.ndarray, start: float, depth: float, falloff: float) -> np.ndarray:
    """Cycles' mist in [0, 1] at ``distance`` (m) from the camera: 0 before ``start``, 1
    beyond ``start + depth``, ``((d - start) / depth) ** falloff`` between (falloff 2:
    Blender's Quadratic, 1: Linear, 0.5: Inverse Quadratic)."""
    inv_depth = 1.0 / depth if depth > 0.0 else 0.0
    linear = np.clip((distance - start) * inv_depth, 0.0, 1.0)
    return linear if falloff == 1.0 else np.power(linear, falloff)
