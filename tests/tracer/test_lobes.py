"""The highlight lobe's albedo (engine.tracer.lobes) against a quadrature written here,
over light directions rather than the module's half vectors, of the lobe written from its
definition (scenes.highlight_lobe)."""

from __future__ import annotations

import numpy as np
import pytest
from scenes import highlight_lobe

from engine.tracer.lobes import blinn_phong_albedo, view_albedo_ratio


def lobe_albedo(n: float, view_deg: float, steps: int = 700) -> float:
    """Directional albedo of the highlight lobe over the hemisphere of light directions L,
    seen from ``view_deg`` off the normal (midpoint rule in the light's polar angle and
    azimuth)."""
    theta = (np.arange(steps) + 0.5) * (0.5 * np.pi / steps)
    phi = (np.arange(2 * steps) + 0.5) * (np.pi / (2 * steps))  # half a turn, doubled
    t, p = np.meshgrid(theta, phi, indexing="ij")
    light = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)])
    a = np.radians(view_deg)
    view = np.array([np.sin(a), 0.0, np.cos(a)])[:, None, None]
    half = light + view
    n_dot_h = np.clip(half[2] / np.sqrt((half**2).sum(axis=0)), 0.0, 1.0)
    lobe = highlight_lobe(n, n_dot_h, np.cos(t), np.cos(a))
    cell = (0.5 * np.pi / steps) * (np.pi / (2 * steps))
    return float(2.0 * (lobe * np.cos(t) * np.sin(t)).sum() * cell)


@pytest.mark.parametrize("n", [1.0, 3.0, 10.0, 50.0, 300.0])
def test_the_normal_view_albedo_is_the_lobes_integral(n):
    assert float(blinn_phong_albedo(n)) == pytest.approx(lobe_albedo(n, 0.0), rel=5e-3)


@pytest.mark.parametrize("view_deg", [30.0, 60.0, 75.0])
@pytest.mark.parametrize("n", [1.0, 3.0, 10.0, 50.0])
def test_the_view_ratio_gives_the_normal_view_albedo_from_every_view(n, view_deg):
    """Shadowing and masking change what the lobe reflects as the view turns; the ratio
    scales Ks so that what the highlight reflects is the same from every view."""
    ratio = float(view_albedo_ratio(np.array(n), np.array(np.cos(np.radians(view_deg)))))
    assert ratio * lobe_albedo(n, view_deg) == pytest.approx(float(blinn_phong_albedo(n)), rel=0.02)


def test_the_view_ratio_is_one_along_the_normal_and_bounded_toward_grazing():
    n = np.array([1.0, 10.0, 1e3, 1e4])
    np.testing.assert_allclose(view_albedo_ratio(n, np.ones(4)), 1.0, rtol=1e-12)
    grazing = view_albedo_ratio(n, np.zeros(4))
    assert np.isfinite(grazing).all() and (grazing > 0.0).all() and (grazing <= 4.0).all()


@pytest.mark.parametrize("n", [0.0, 1.0, 1e4, 1e9, 1e300])
def test_the_lobe_is_finite_at_its_peak_seen_and_lit_at_grazing_angles(n):
    from engine.tracer.lobes import lobe

    cosines = np.array([1.0, 0.06, 1e-3, 1e-6, 0.0])
    values = lobe(n, 1.0, cosines[:, None], cosines[None, :])
    assert np.isfinite(values).all() and (values >= 0.0).all()
    assert (values[-1] == 0.0).all() and (values[:, -1] == 0.0).all()  # at the horizon: none


def test_per_material_rows_give_the_same_view_ratios_as_the_full_lookup():
    from engine.tracer.lobes import view_ratio_of_rows, view_ratio_rows

    rng = np.random.default_rng(3)
    exponents = np.array([1.0, 20.0, 800.0, 1e4])
    cosines = np.concatenate([rng.uniform(0.0, 1.0, 500), [0.0, 1.0]])
    which = rng.integers(0, exponents.size, cosines.size)
    rows = view_ratio_rows(exponents)
    np.testing.assert_allclose(
        view_ratio_of_rows(rows, which, cosines),
        view_albedo_ratio(exponents[which], cosines),
        rtol=1e-12,
    )
