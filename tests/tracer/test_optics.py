"""Mirror reflection against the slides' formula.

Snell refraction and Fresnel reflectance (reference values, TIR, Schlick, index
matching) are covered by tests/numerics/test_fresnel_values.py (issue 4, case 7).
"""

from __future__ import annotations

import numpy as np

from engine.tracer.optics import reflect

N = np.array([[0.0, 0.0, 1.0]])


def view_at(theta_rad: float) -> np.ndarray:
    """Unit vector toward the viewer at incidence theta in the x-z plane, (1, 3)."""
    return np.array([[np.sin(theta_rad), 0.0, np.cos(theta_rad)]])


def test_mirror_reflection_is_minus_v_plus_two_n_dot_v_n():
    v = view_at(np.radians(30.0))
    r = reflect(v, N)
    np.testing.assert_allclose(r, [[-0.5, 0.0, np.cos(np.radians(30.0))]], atol=1e-15)
