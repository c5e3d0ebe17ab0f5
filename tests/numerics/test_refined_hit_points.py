"""Hit points on triangles do not depend on how the CPU's Embree kernel rounds: the
barycentrics are made again in float64 (engine.tracer.surface.refined_barycentrics)."""

from __future__ import annotations

import numpy as np

from engine.tracer.surface import OUTSIDE, refined_barycentrics


def _rays_at(verts: np.ndarray, u: np.ndarray, v: np.ndarray, rng) -> tuple[np.ndarray, ...]:
    """Rays from random origins through the points (u, v) of the triangles ``verts``."""
    target = (
        verts[:, 0] * (1 - u - v)[:, None] + verts[:, 1] * u[:, None] + verts[:, 2] * v[:, None]
    )
    origin = target + rng.normal(size=target.shape) * 10.0
    direction = target - origin
    return origin, direction / np.linalg.norm(direction, axis=1, keepdims=True)


def test_float32_rounding_of_embrees_barycentrics_is_undone_in_float64():
    """Barycentrics a float32 step or two off (as AVX2 kernels give them) come back to
    the ray's own to about 1e-12, at vertices, on edges and inside."""
    rng = np.random.default_rng(7)
    n = 3000
    verts = rng.normal(size=(n, 3, 3)) * 3.0
    u = rng.choice([0.0, 0.5, 1.0], n) * rng.uniform(0.0, 1.0, n) ** (rng.uniform(size=n) < 0.5)
    v = np.minimum(rng.uniform(0.0, 1.0, n), 1.0 - u) * (rng.uniform(size=n) < 0.7)
    origin, direction = _rays_at(verts, u, v, rng)
    rounded_u = u + rng.choice([-2, -1, 1, 2], n) * 6e-8
    rounded_v = v + rng.choice([-2, -1, 1, 2], n) * 6e-8
    fine_u, fine_v = refined_barycentrics(verts, origin, direction, rounded_u, rounded_v)
    np.testing.assert_allclose(fine_u, u, atol=1e-12)
    np.testing.assert_allclose(fine_v, v, atol=1e-12)
    assert (fine_u >= 0.0).all() and (fine_v >= 0.0).all() and (fine_u + fine_v <= 1.0).all()


def test_rays_in_the_triangles_plane_keep_embrees_barycentrics():
    """A ray gliding in the triangle's plane (cosine 0), or one whose float64 point falls
    outside the triangle by more than OUTSIDE, leaves Embree's values as they were."""
    verts = np.array([[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]] * 2)
    origin = np.array([[-1.0, 0.25, 0.0], [-10 * OUTSIDE, 0.25, 1.0]])
    direction = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
    u = np.array([0.3, 0.0])
    v = np.array([0.25, 0.25])
    fine_u, fine_v = refined_barycentrics(verts, origin, direction, u, v)
    np.testing.assert_array_equal(fine_u, u)
    np.testing.assert_array_equal(fine_v, v)


def test_long_and_grazing_rays_are_refined_to_float64():
    """A ray 1e4 times the triangle's size away, and one at 1e-4 rad to its plane: Embree's
    float32 values a thousandth off come back to the ray's own."""
    verts = np.array([[[0.0, 0.0, 0.0], [0.03, 0.0, 0.0], [0.0, 0.03, 0.0]]] * 2)
    target = np.array([[0.01, 0.01, 0.0], [0.01, 0.01, 0.0]])
    far = np.array([0.0, 0.0, 300.0])
    grazing = np.array([np.cos(1e-4), 0.0, -np.sin(1e-4)])
    direction = np.stack([-far / np.linalg.norm(far), grazing])
    origin = target - direction * np.array([[300.0], [1.0]])
    exact = np.full(2, 1.0 / 3.0)
    fine_u, fine_v = refined_barycentrics(verts, origin, direction, exact + 1e-3, exact - 1e-3)
    np.testing.assert_allclose(fine_u, exact, atol=1e-9)
    np.testing.assert_allclose(fine_v, exact, atol=1e-9)
