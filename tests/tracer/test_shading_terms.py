"""Shading arithmetic that must hold to the last bits: the half-vector cosine near L = -V and
sums over light samples that do not depend on how many points share a batch."""

from __future__ import annotations

import numpy as np
import pytest

from engine.tracer.shading import _half_vector_cosine, _sum_samples
from engine.tracer.vec import components, normalize

# N.H within this of the long-double value for float64 unit inputs (the old dot-product-only
# form was off by 5e-4 at |L + V| = 1e-6 and by 1 at 1e-8).
N_DOT_H_TOLERANCE = 1e-14


def _oracle(light: np.ndarray, normal: np.ndarray, view: np.ndarray) -> np.ndarray:
    """N.unit(L + V) in long double from the same float64 vectors, clamped like the code."""
    half = light.astype(np.longdouble) + view.astype(np.longdouble)
    length = np.sqrt((half * half).sum(axis=1))
    return np.clip((half * normal.astype(np.longdouble)).sum(axis=1) / length, 0.0, 1.0)


def _n_dot_h(light: np.ndarray, normal: np.ndarray, view: np.ndarray) -> np.ndarray:
    """``_half_vector_cosine`` of component-major (3, 1, n) light and (3, n) normal and
    view, given their N.L and N.V; its L.V checked on the way."""
    n_dot_l = (light * normal[:, None]).sum(axis=0)
    n_dot_h, l_dot_v = _half_vector_cosine(light, normal, view, n_dot_l, (normal * view).sum(0))
    np.testing.assert_allclose(l_dot_v, (light * view[:, None]).sum(axis=0), atol=1e-15)
    return n_dot_h


@pytest.mark.parametrize("separation", [1.0, 1e-2, 1e-4, 1e-6, 1e-8])
def test_half_vector_cosine_stays_accurate_as_light_and_view_become_opposed(separation):
    rng = np.random.default_rng(5)
    n = 2000
    view = normalize(rng.normal(size=(n, 3)))
    normal = normalize(view + rng.normal(size=(n, 3)))  # facing the viewer, any tilt
    light = normalize(-view + separation * normalize(rng.normal(size=(n, 3))))
    got = _n_dot_h(components(light)[:, None], components(normal), components(view))
    assert got.shape == (1, n) and np.isfinite(got).all()
    error = np.abs(got[0] - _oracle(light, normal, view).astype(np.float64))
    assert error.max() <= N_DOT_H_TOLERANCE, f"max error {error.max():.3g}"


def test_half_vector_cosine_is_zero_when_light_and_view_are_exactly_opposed():
    view = normalize(np.array([[0.3, -0.2, 0.9]]))
    got = _n_dot_h(components(-view)[:, None], components(view), components(view))
    assert got[0, 0] == 0.0


@pytest.mark.parametrize("samples", [4, 16, 64])
def test_a_points_sample_sum_has_the_same_bits_alone_and_in_a_batch(samples):
    values = np.random.default_rng(samples).uniform(0.0, 1.0, (samples, 7)) ** 4
    batch = _sum_samples(values)
    for point in range(values.shape[1]):
        assert _sum_samples(values[:, point : point + 1])[0] == batch[point]
