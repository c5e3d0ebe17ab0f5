"""Issue 4, case 7: Fresnel and refraction values, also across the critical angle.

Everything goes through :mod:`engine.tracer.optics` as the integrator calls it
(``refraction_cosine`` once, then ``refract``, ``fresnel_exact``, ``fresnel_schlick`` with
its ``cos_t`` and TIR flag), in float32 and float64. Expected values are written out here:
Mitsuba 3's reference values (``test_fresnel.py``, ``test_dielectric.py::test05_spot_check``),
the transmittance form of the Fresnel equations (R + T = 1), and long-double Snell on the
same rounded inputs.
"""

from __future__ import annotations

import numpy as np
import pytest
from numerics_support import assert_finite
from oracles import dielectric_reflectance

from engine.tracer.optics import fresnel_exact, fresnel_schlick, refract, refraction_cosine

DTYPES = [pytest.param(np.float32, id="float32"), pytest.param(np.float64, id="float64")]
# Reference values: Mitsuba's allclose (rtol 1e-5, atol 1e-8) in float32; float64 to 1e-12.
REFERENCE_RTOL = {np.float32: 1e-5, np.float64: 1e-12}
REFERENCE_ATOL = {np.float32: 1e-8, np.float64: 1e-14}
UNIT_TOLERANCE = 1e-6  # |t| = 1 +- this wherever a ray is transmitted (issue 4)
SCHLICK_TOLERANCE = 0.04  # |Schlick - exact| over 0-90 degrees (issue 4)
INDEX_MATCHED_TOLERANCE = 1e-7  # reflectance of an interface between equal indices (issue 4)
# A TIR decision may go either way only where the exact sin^2(theta_t) on the rounded inputs
# is within this many rounding steps of 1 (refraction_cosine's own error: <= 1.5 measured).
TIR_BAND_STEPS = 4
SWEEP_HALF_WIDTH = 1e-6  # radians either side of the critical angle (issue 4) ...
SWEEP_STEP = 1e-9  # ... in steps this fine
ULP_SWEEP = 2000  # and every representable cos(theta_i) this many steps either side
DENSE_TO_LESS_DENSE = [
    pytest.param(1.5, 1.0, id="glass-air"),
    pytest.param(1.33, 1.0, id="water-air"),
    pytest.param(1.5, 1.33, id="glass-water"),
]
BOTH_WAYS = [
    pytest.param(1.0, 1.5, id="air-glass"),
    pytest.param(1.5, 1.0, id="glass-air"),
    pytest.param(1.0, 1.33, id="air-water"),
    pytest.param(1.33, 1.0, id="water-air"),
]


def close(dtype: type) -> dict:
    """Reference-value tolerances for ``np.testing.assert_allclose`` in ``dtype``."""
    return {"rtol": REFERENCE_RTOL[dtype], "atol": REFERENCE_ATOL[dtype]}


def frames(theta: np.ndarray, seed: int = 7) -> tuple[np.ndarray, np.ndarray]:
    """Random unit normals n and view vectors v at angle theta to them, float64 (n, 3) each."""
    rng = np.random.default_rng(seed)
    n = rng.normal(size=(theta.size, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    a = rng.normal(size=(theta.size, 3))
    a -= np.sum(a * n, axis=1, keepdims=True) * n
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    return n, np.cos(theta)[:, None] * n + np.sin(theta)[:, None] * a


def interface(v: np.ndarray, n: np.ndarray, n_v: float, n_t: float, dtype: type) -> dict:
    """What the integrator computes at one interface for views v and normals n, in ``dtype``."""
    v, n = v.astype(dtype), n.astype(dtype)
    k = v.shape[0]
    nv, nt = np.full(k, n_v, dtype), np.full(k, n_t, dtype)
    eta = nv / nt
    cos_i = np.clip(n[:, 0] * v[:, 0] + n[:, 1] * v[:, 1] + n[:, 2] * v[:, 2], 0.0, 1.0)
    cos_t, tir = refraction_cosine(cos_i, eta)
    out = {
        "v": v,
        "n": n,
        "eta": eta,
        "cos_i": cos_i,
        "cos_t": cos_t,
        "tir": tir,
        "exact": fresnel_exact(cos_i, cos_t, nv, nt, tir),
        "schlick": fresnel_schlick(cos_i, cos_t, nv, nt, tir),
        "t": refract(v, n, eta, cos_t),
    }
    assert_finite(*(a for a in out.values() if a.dtype != bool))
    for name in ("cos_t", "exact", "schlick", "t"):
        assert out[name].dtype == dtype, f"{name} is {out[name].dtype}, not {np.dtype(dtype)}"
    return out


def in_plane(cos_i: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Views with the given cosines in the x-z plane and the normal +Z, float64."""
    c = cos_i.astype(np.float64)
    v = np.stack([np.sqrt(1.0 - c * c), np.zeros_like(c), c], axis=1)
    return v, np.broadcast_to([0.0, 0.0, 1.0], v.shape).copy()


def transmittance(cos_i: np.ndarray, cos_t: np.ndarray, n_v: float, n_t: float) -> np.ndarray:
    """T = (n_t cos_t)/(n_v cos_i) (t_s^2 + t_p^2)/2 from the Fresnel transmission amplitudes."""
    t_s = 2 * n_v * cos_i / (n_v * cos_i + n_t * cos_t)
    t_p = 2 * n_v * cos_i / (n_t * cos_i + n_v * cos_t)
    return (n_t * cos_t) / (n_v * cos_i) * 0.5 * (t_s**2 + t_p**2)


# --- reference values --------------------------------------------------------------------------


@pytest.mark.parametrize("dtype", DTYPES)
def test_reflectance_matches_mitsuba_reference_values(dtype):
    """Normal incidence 0.04 both ways; grazing 1; 45 deg inside glass is TIR; 80 deg into glass
    reflects 0.387704354691473 and refracts to 41.03641052520335 deg (Mitsuba's spot check)."""
    tol = close(dtype)
    theta = np.radians([0.0, 0.0, 90.0, 90.0, 45.0, 80.0])
    sides = [(1.0, 1.5), (1.5, 1.0), (1.0, 1.5), (1.5, 1.0), (1.5, 1.0), (1.0, 1.5)]
    got = [interface(*in_plane(np.cos(theta[i : i + 1])), *s, dtype) for i, s in enumerate(sides)]
    for i in (0, 1):
        np.testing.assert_allclose(got[i]["exact"], 0.04, **tol)
        np.testing.assert_allclose(got[i]["schlick"], 0.04, **tol)
        assert not got[i]["tir"].any()
    for g in got[2:5]:  # grazing from either side and TIR: everything is reflected
        np.testing.assert_allclose(g["exact"], 1.0, **tol)
        np.testing.assert_allclose(g["schlick"], 1.0, **tol)
    assert got[4]["tir"].all() and (got[4]["cos_t"] == 0.0).all()
    spot = got[5]
    assert not spot["tir"].any()
    np.testing.assert_allclose(spot["exact"], 0.387704354691473, **tol)
    angle = np.degrees(np.arccos(-spot["t"][:, 2].astype(np.float64)))
    np.testing.assert_allclose(angle, 41.03641052520335, **tol)
    np.testing.assert_allclose(np.degrees(np.arccos(spot["cos_t"])), 41.03641052520335, **tol)


@pytest.mark.parametrize("dtype", DTYPES)
@pytest.mark.parametrize("n_v,n_t", BOTH_WAYS)
def test_refracted_direction_obeys_snell_and_refracting_back_returns_the_view(n_v, n_t, dtype):
    """Over 0-89.9 deg (below the critical angle): |t| = 1 +- 1e-6, t on the far side and
    n_v sin_i = n_t sin_t (1e-12 / 2e-6); refracting back through the same interface gives v
    again (1e-12 / 1e-5) wherever both cosines are >= 0.1 (closer to grazing or to the critical
    angle the cosine sqrt(1 - sin^2) amplifies rounding by 1 / cos)."""
    theta_max = min(np.radians(89.9), np.arcsin(min(1.0, n_t / n_v)) - 1e-3)
    theta = np.linspace(0.0, theta_max, 2001)
    n, v = frames(theta)
    fwd = interface(v, n, n_v, n_t, dtype)
    assert not fwd["tir"].any()
    t = fwd["t"].astype(np.float64)
    n64 = fwd["n"].astype(np.float64)
    assert np.abs(np.linalg.norm(t, axis=1) - 1.0).max() <= UNIT_TOLERANCE
    assert (np.sum(t * n64, axis=1) < 0.0).all()
    sin_i = np.linalg.norm(np.cross(fwd["v"].astype(np.float64), n64), axis=1)
    sin_t = np.linalg.norm(np.cross(t, n64), axis=1)
    snell_tol = 1e-12 if dtype == np.float64 else 2e-6
    np.testing.assert_allclose(n_t * sin_t, n_v * sin_i, atol=snell_tol * max(n_v, n_t))
    # Back: light arriving along -t comes from +t, on the far side (normal -n); indices swap.
    back = interface(t, -n64, n_t, n_v, dtype)
    well = (fwd["cos_i"] >= 0.1) & (fwd["cos_t"] >= 0.1)
    assert well.sum() > theta.size // 2
    assert not back["tir"][well].any()
    tol = 1e-12 if dtype == np.float64 else 1e-5
    np.testing.assert_allclose(back["t"][well], fwd["v"][well], atol=tol)


@pytest.mark.parametrize("dtype", DTYPES)
@pytest.mark.parametrize("n_v,n_t", BOTH_WAYS)
def test_reflectance_plus_transmittance_is_one(n_v, n_t, dtype):
    """R + T = 1 within 1e-12 (float64) / 1e-6 (float32) wherever a ray is transmitted, T from the
    Fresnel transmission amplitudes; R = 1 (and no transmission) wherever it is not."""
    theta = np.linspace(0.0, np.radians(89.9), 4001)
    g = interface(*in_plane(np.cos(theta)), n_v, n_t, dtype)
    ok = ~g["tir"]
    c_i, c_t = g["cos_i"][ok].astype(np.float64), g["cos_t"][ok].astype(np.float64)
    total = g["exact"][ok].astype(np.float64) + transmittance(c_i, c_t, n_v, n_t)
    np.testing.assert_allclose(total, 1.0, atol=1e-12 if dtype == np.float64 else 1e-6)
    assert (g["exact"][~ok] == 1.0).all()
    assert ok.all() == (n_v < n_t)


# --- across the critical angle -----------------------------------------------------------------


def critical_sweep(n_v: float, n_t: float, dtype: type) -> tuple[dict, dict]:
    """Interfaces from theta_c - 1e-6 to theta_c + 1e-6 rad in 1e-9 steps (random frames), and at
    every representable cos(theta_i) within ULP_SWEEP steps of cos(theta_c) (in-plane)."""
    critical = np.arcsin(n_t / n_v)
    k = np.arange(-round(SWEEP_HALF_WIDTH / SWEEP_STEP), round(SWEEP_HALF_WIDTH / SWEEP_STEP) + 1)
    theta = critical + SWEEP_STEP * k
    n, v = frames(theta)
    swept = interface(v, n, n_v, n_t, dtype)
    c = dtype(np.cos(critical))
    below = [c]
    above = [c]
    for _ in range(ULP_SWEEP):
        below.append(np.nextafter(below[-1], dtype(0)))
        above.append(np.nextafter(above[-1], dtype(1)))
    cosines = np.array(below[::-1] + above[1:], dtype)  # increasing cos: decreasing theta
    stepped = interface(*in_plane(cosines), n_v, n_t, dtype)
    return swept, stepped


@pytest.mark.parametrize("dtype", DTYPES)
@pytest.mark.parametrize("n_v,n_t", DENSE_TO_LESS_DENSE)
def test_total_internal_reflection_is_decided_once_across_the_critical_angle(n_v, n_t, dtype):
    """Per ray the TIR flag, a transmitted direction (cos_t > 0, t on the far side) and a
    reflectance below 1 (exact and Schlick) agree; the flag matches long-double Snell on the
    same rounded inputs outside 4 rounding steps of sin^2 = 1; it switches once along the
    ulp-by-ulp sweep; |t| = 1 +- 1e-6 wherever transmitted; no NaN (checked in ``interface``)."""
    eps = np.finfo(dtype).eps
    swept, stepped = critical_sweep(n_v, n_t, dtype)
    for g in (swept, stepped):
        tir = g["tir"]
        assert tir.any() and (~tir).any(), "the sweep does not straddle the critical angle"
        t = g["t"].astype(np.float64)
        n = g["n"].astype(np.float64)
        transmitted = (g["cos_t"] > 0.0) & (np.sum(t * n, axis=1) < 0.0)
        assert (transmitted == ~tir).all(), f"{np.count_nonzero(transmitted == tir)} disagree"
        assert ((g["exact"] < 1.0) == ~tir).all()
        assert ((g["schlick"] < 1.0) == ~tir).all()
        assert (g["exact"][tir] == 1.0).all() and (g["schlick"][tir] == 1.0).all()
        length = np.linalg.norm(t[~tir], axis=1)
        assert np.abs(length - 1.0).max() <= UNIT_TOLERANCE
        c = g["cos_i"].astype(np.longdouble)
        sin2_t = (1 - c * c) * g["eta"].astype(np.longdouble) ** 2
        clear = np.abs(sin2_t - 1) > TIR_BAND_STEPS * eps
        assert (clear & tir).any() and (clear & ~tir).any()
        assert (tir[clear] == (sin2_t[clear] >= 1)).all()
    flips = np.count_nonzero(np.diff(stepped["tir"].astype(np.int8)))
    assert flips == 1, f"TIR switches {flips} times along increasing cos(theta_i)"


# --- Schlick -----------------------------------------------------------------------------------


LESS_TO_MORE_DENSE = [
    pytest.param(1.0, 1.5, id="air-glass"),
    pytest.param(1.0, 1.33, id="air-water"),
    pytest.param(1.33, 1.5, id="water-glass"),
]


@pytest.mark.parametrize("dtype", DTYPES)
@pytest.mark.parametrize("n_v,n_t", LESS_TO_MORE_DENSE)
def test_schlick_is_reciprocal_and_one_under_tir(n_v, n_t, dtype):
    """Schlick takes its cosine on the less dense side: the reflectance at theta from the less
    dense medium equals the one at theta_t from the denser side (within 1e-12 / 1e-4 up to
    89 deg, where a float32 cosine carries 5 eps / cos of error into (1 - cos)^5); it is F0
    at normal incidence and 1 beyond the critical angle (the incident-cosine form would
    differ by up to 0.96 just below it)."""
    theta = np.linspace(0.0, np.radians(89.0), 8001)
    n, v = frames(theta)
    fwd = interface(v, n, n_v, n_t, dtype)
    back = interface(fwd["t"].astype(np.float64), -fwd["n"].astype(np.float64), n_t, n_v, dtype)
    assert not fwd["tir"].any() and not back["tir"].any()
    tol = 1e-12 if dtype == np.float64 else 1e-4
    np.testing.assert_allclose(back["schlick"], fwd["schlick"], rtol=0, atol=tol)
    f0 = ((n_v - n_t) / (n_v + n_t)) ** 2
    np.testing.assert_allclose(fwd["schlick"][0], f0, **close(dtype))
    beyond = np.linspace(np.arcsin(n_v / n_t) + 1e-4, np.radians(90.0), 2001)
    inside = interface(*in_plane(np.cos(beyond)), n_t, n_v, dtype)
    assert inside["tir"].all() and (inside["schlick"] == 1.0).all()


@pytest.mark.parametrize("n_v,n_t", BOTH_WAYS)
def test_schlick_stays_within_0_04_of_exact_fresnel(n_v, n_t):
    """max |Schlick - exact| <= 0.04 over 0-90 deg, exact written out in long double."""
    theta = np.linspace(0.0, np.radians(90.0), 20001)
    g = interface(*in_plane(np.cos(theta)), n_v, n_t, np.float64)
    exact = dielectric_reflectance(g["cos_i"], n_v, n_t)
    np.testing.assert_allclose(g["exact"], exact, atol=1e-12)
    err = np.abs(g["schlick"] - exact)
    worst = np.degrees(theta[err.argmax()])
    assert err.max() <= SCHLICK_TOLERANCE, f"Schlick off by {err.max():.4f} at {worst:.2f} deg"


# --- index matched -----------------------------------------------------------------------------


@pytest.mark.parametrize("dtype", DTYPES)
@pytest.mark.parametrize("ior", [1.0, 1.33, 1.5])
def test_index_matched_interface_reflects_nothing_and_bends_nothing(ior, dtype):
    """n_v = n_t: exact and Schlick reflectance <= 1e-7 at 0-89.9 deg, no TIR, and the ray goes
    straight on: t = -v within 1e-12 in float64; in float32 within 2 eps / cos_i, since
    cos_t = sqrt(1 - sin^2) near grazing amplifies rounding by 1 / cos_i."""
    theta = np.linspace(0.0, np.radians(89.9), 4001)
    n, v = frames(theta)
    g = interface(v, n, ior, ior, dtype)
    assert not g["tir"].any()
    assert g["exact"].max() <= INDEX_MATCHED_TOLERANCE
    assert g["schlick"].max() <= INDEX_MATCHED_TOLERANCE
    err = np.abs(g["t"].astype(np.float64) + g["v"].astype(np.float64)).max(axis=1)
    if dtype == np.float64:
        assert err.max() <= 1e-12
    else:
        assert (err * g["cos_i"] <= 2 * np.finfo(np.float32).eps).all()
