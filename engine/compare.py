"""Error numbers between two renders of one scene (Whitted against a reference such as Cycles)."""

from __future__ import annotations

import numpy as np

from .tracer.color_nodes import LUMINANCE

LIT = 1e-3  # reference luminance below which a pixel counts as unlit (no relative error there)


def image_errors(image: np.ndarray, reference: np.ndarray) -> dict[str, float]:
    """RMSE, mean absolute and mean relative error of linear RGB(A) images of equal shape.

    The relative error is ``|image - reference| / reference`` in luminance, averaged over the
    pixels the reference lights (luminance above ``LIT``); ``lit_fraction`` says how many those are.
    """
    if image.shape != reference.shape:
        raise ValueError(f"image shapes differ: {image.shape} and {reference.shape}")
    rgb, ref = image[..., :3].astype(np.float64), reference[..., :3].astype(np.float64)
    difference = rgb - ref
    luma, ref_luma = rgb @ LUMINANCE, ref @ LUMINANCE
    lit = ref_luma > LIT
    relative = np.abs(luma - ref_luma)[lit] / ref_luma[lit]
    return {
        "rmse": float(np.sqrt(np.mean(difference**2))),
        "mean_abs_error": float(np.mean(np.abs(difference))),
        "mean_rel_error": float(relative.mean()) if relative.size else 0.0,
        "lit_fraction": float(lit.mean()),
    }


def difference_image(image: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Per-pixel absolute RGB difference with opaque alpha, float32, same shape as the inputs."""
    out = np.ones(image.shape[:2] + (4,), np.float32)
    out[..., :3] = np.abs(image[..., :3] - reference[..., :3])
    return out
