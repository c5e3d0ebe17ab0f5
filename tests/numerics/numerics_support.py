"""Shared checks of the numerical-robustness suite (tests/numerics).

Every case renders through :class:`engine.tracer.renderer.Renderer` (the same
pipeline the Blender engine drives) and checks that no output value is NaN or
Inf before it checks anything else.
"""

from __future__ import annotations

import numpy as np

from engine.tracer.renderer import Image, Renderer
from engine.tracer.scene import Scene
from engine.tracer.settings import RenderSettings

ONE_8BIT_STEP = 1.0 / 255.0


def assert_finite(*arrays: np.ndarray) -> None:
    """Fail when any value of any array is NaN or +-Inf (counts them in the message)."""
    for a in arrays:
        bad = int(np.count_nonzero(~np.isfinite(np.asarray(a))))
        assert bad == 0, f"{bad} NaN/Inf values in an array of shape {np.shape(a)}"


def assert_finite_image(image: Image) -> None:
    """Colour, depth and normal buffers hold no NaN or Inf."""
    assert_finite(image.rgba, image.depth, image.normal)


def render_checked(scene: Scene, settings: RenderSettings) -> tuple[Image, Renderer]:
    """Render the whole image through the normal pipeline and check it is finite."""
    renderer = Renderer(scene, settings)
    image = renderer.render_image()
    assert_finite_image(image)
    return image, renderer


def fraction_within(a: np.ndarray, b: np.ndarray, tolerance: float = ONE_8BIT_STEP) -> float:
    """Fraction of pixels whose every channel differs by at most ``tolerance``."""
    close = np.abs(np.asarray(a, np.float64) - np.asarray(b, np.float64)) <= tolerance
    return float(np.mean(close.reshape(close.shape[0] * close.shape[1], -1).all(axis=1)))
