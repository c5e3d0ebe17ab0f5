"""Reflection, Snell refraction and Fresnel reflectance against reference values.

References: Mitsuba 3 ``test_fresnel.py`` / ``test_dielectric.py::test05_spot_check``
(80 degrees, eta 1.5: F = 0.387704354691473, refraction angle 41.03641052520335
degrees) and the transmittance form of the Fresnel equations (R + T = 1).
"""

from __future__ import annotations

import numpy as np
import pytest

from engine.tracer.optics import (
    fresnel_exact,
    fresnel_schlick,
    reflect,
    refract,
    refraction_cosine,
)

N = np.array([[0.0, 0.0, 1.0]])


def view_at(theta_rad: float) -> np.ndarray:
    """Unit vector toward the viewer at incidence theta in the x-z plane, (1, 3)."""
    return np.array([[np.sin(theta_rad), 0.0, np.cos(theta_rad)]])


def split(theta, n_v, n_t, dtype=np.float64):
    cos_i = np.asarray(np.cos(theta), dtype)
    cos_t, tir = refraction_cosine(cos_i, np.asarray(n_v / n_t, dtype))
    return cos_i, cos_t, tir


def transmittance(cos_i, cos_t, n_v, n_t):
    """T = (n_t cos_t)/(n_v cos_i) (t_s^2 + t_p^2)/2, from the Fresnel transmission amplitudes."""
    t_s = 2 * n_v * cos_i / (n_v * cos_i + n_t * cos_t)
    t_p = 2 * n_v * cos_i / (n_t * cos_i + n_v * cos_t)
    return (n_t * cos_t) / (n_v * cos_i) * 0.5 * (t_s**2 + t_p**2)


def test_mirror_reflection_is_minus_v_plus_two_n_dot_v_n():
    v = view_at(np.radians(30.0))
    r = reflect(v, N)
    np.testing.assert_allclose(r, [[-0.5, 0.0, np.cos(np.radians(30.0))]], atol=1e-15)


def test_normal_incidence_reflectance_is_four_percent_for_glass():
    cos_i, cos_t, tir = split(0.0, 1.0, 1.5)
    assert fresnel_exact(cos_i, cos_t, 1.0, 1.5, tir) == pytest.approx(0.04, rel=1e-12)
    assert fresnel_schlick(cos_i, cos_t, 1.0, 1.5, tir) == pytest.approx(0.04, rel=1e-12)
    cos_i, cos_t, tir = split(0.0, 1.5, 1.0)  # from inside: same at normal incidence
    assert fresnel_exact(cos_i, cos_t, 1.5, 1.0, tir) == pytest.approx(0.04, rel=1e-12)


def test_reflectance_at_80_degrees_matches_mitsuba_reference():
    cos_i, cos_t, tir = split(np.radians(80.0), 1.0, 1.5)
    assert not tir
    assert fresnel_exact(cos_i, cos_t, 1.0, 1.5, tir) == pytest.approx(0.387704354691473, rel=1e-12)
    assert np.degrees(np.arccos(cos_t)) == pytest.approx(41.03641052520335, rel=1e-12)


def test_refracted_direction_obeys_snell_and_reverses():
    theta = np.radians(80.0)
    v = view_at(theta)
    _, cos_t, _ = split(theta, 1.0, 1.5)
    t = refract(v, N, np.array([1.0 / 1.5]), np.array([cos_t]))
    assert np.linalg.norm(t) == pytest.approx(1.0, abs=1e-15)
    angle = np.degrees(np.arccos(-t[0, 2]))
    assert angle == pytest.approx(41.03641052520335, rel=1e-12)
    assert np.sin(theta) == pytest.approx(1.5 * np.sin(np.radians(angle)), rel=1e-12)
    # Reversed, the ray travels along -t inside the glass (its viewer is at +t, the normal on
    # that side is -N) and leaves toward the original viewer.
    back_cos_t, back_tir = refraction_cosine(np.array([-t[0, 2]]), np.array([1.5]))
    assert not back_tir[0]
    back = refract(t, -N, np.array([1.5]), back_cos_t)
    np.testing.assert_allclose(back, v, atol=1e-14)


@pytest.mark.parametrize("n_v,n_t", [(1.0, 1.5), (1.5, 1.0), (1.0, 1.33), (1.33, 1.0)])
def test_reflectance_plus_transmittance_is_one(n_v, n_t):
    theta = np.linspace(0.0, np.radians(89.9), 2000)
    cos_i, cos_t, tir = split(theta, n_v, n_t)
    ok = ~tir
    f = fresnel_exact(cos_i, cos_t, n_v, n_t, tir)
    np.testing.assert_allclose(f[ok] + transmittance(cos_i, cos_t, n_v, n_t)[ok], 1.0, atol=1e-12)


def test_reflectance_is_one_under_total_internal_reflection():
    cos_i, cos_t, tir = split(np.radians(45.0), 1.5, 1.0)  # beyond 41.8 degrees inside glass
    assert tir
    assert fresnel_exact(cos_i, cos_t, 1.5, 1.0, tir) == 1.0
    assert fresnel_schlick(cos_i, cos_t, 1.5, 1.0, tir) == 1.0


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize("n_v,n_t", [(1.5, 1.0), (1.33, 1.0), (1.0, 0.75)])
def test_total_internal_reflection_begins_at_the_critical_angle(n_v, n_t, dtype):
    critical = np.arcsin(n_t / n_v)
    step = 1e-6 if dtype == np.float32 else 1e-9
    below = critical - step * np.arange(1, 50)
    above = critical + step * np.arange(1, 50)
    for theta, want in ((below, False), (above, True)):
        cos_i, cos_t, tir = split(theta, n_v, n_t, dtype)
        assert (tir == want).all()
        assert np.isfinite(cos_t).all()
        f = fresnel_exact(cos_i, cos_t, dtype(n_v), dtype(n_t), tir)
        assert np.isfinite(f).all() and (f <= 1.0).all()
        if want:
            assert (f == 1.0).all()
        else:  # the transmitted ray exists and is a unit vector
            t = refract(
                np.stack([np.sin(theta), 0 * theta, np.cos(theta)], 1).astype(dtype),
                np.broadcast_to(N, (theta.size, 3)).astype(dtype),
                np.full(theta.size, n_v / n_t, dtype),
                cos_t,
            )
            np.testing.assert_allclose(np.linalg.norm(t, axis=1), 1.0, atol=1e-6)
            assert (t[:, 2] < 0).all()


def test_index_matched_interface_reflects_nothing():
    theta = np.linspace(0.0, np.radians(89.9), 1000)
    cos_i, cos_t, tir = split(theta, 1.5, 1.5)
    assert not tir.any()
    assert (fresnel_exact(cos_i, cos_t, 1.5, 1.5, tir) == 0.0).all()
    assert (fresnel_schlick(cos_i, cos_t, 1.5, 1.5, tir) == 0.0).all()
    cos_i, cos_t, tir = split(theta, 1.0, 1.0)
    assert (fresnel_exact(cos_i, cos_t, 1.0, 1.0, tir) == 0.0).all()
    np.testing.assert_allclose(cos_t, cos_i, atol=1e-13)  # and the ray goes straight on


def schlick_reference(cos_i, cos_t, n_v, n_t, tir):
    """Schlick with the cosine on the less dense side; 1 under TIR."""
    f0 = ((n_v - n_t) / (n_v + n_t)) ** 2
    c = cos_t if n_v > n_t else cos_i
    return np.where(tir, 1.0, f0 + (1 - f0) * (1 - c) ** 5)


@pytest.mark.parametrize(
    "n_v,n_t,bound",
    # The bound is Schlick's own error, not the code's: max |Schlick - exact| over 0-90 degrees
    # is 0.0357 for glass (at 85 deg outside / 41.6 deg inside) and 0.0599 for water (83.8 / 48.4).
    [(1.0, 1.5, 0.036), (1.5, 1.0, 0.036), (1.0, 1.33, 0.060), (1.33, 1.0, 0.060)],
)
def test_schlick_stays_close_to_exact_fresnel_in_both_directions(n_v, n_t, bound):
    theta = np.linspace(0.0, np.radians(89.99), 20001)
    cos_i, cos_t, tir = split(theta, n_v, n_t)
    exact = fresnel_exact(cos_i, cos_t, n_v, n_t, tir)
    schlick = fresnel_schlick(cos_i, cos_t, n_v, n_t, tir)
    np.testing.assert_allclose(schlick, schlick_reference(cos_i, cos_t, n_v, n_t, tir), atol=1e-12)
    assert np.abs(schlick - exact).max() <= bound
    if n_v > n_t:  # the incident-cosine form would be off by > 0.9 just below the critical angle
        assert (schlick[tir] == 1.0).all() and tir.any()
