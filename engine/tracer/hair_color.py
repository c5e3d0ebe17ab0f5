"""The colour of hair fibres from the Principled Hair BSDF's parameters, as Cycles maps them.

Cycles turns every parametrization into an absorption coefficient sigma (per unit of the
fibre's diameter): Direct Coloring by sigma = (ln c / f(beta))^2, with beta the radial
(azimuthal) roughness and f(beta) = 5.969 - 0.215 beta + 2.532 beta^2 - 10.73 beta^3
+ 5.574 beta^4 + 0.245 beta^5 (Chiang et al. 2016, the fit to their multiple scattering
simulations); Melanin by the pigments' concentrations. That mapping is inverted here,
c = exp(-sqrt(sigma) f(beta)): the colour the fibres show once light has scattered
through them, which Whitted gives to the hair's diffuse part.
"""

from __future__ import annotations

import numpy as np

EUMELANIN_SIGMA = np.array([0.506, 0.841, 1.653])  # absorption per unit concentration
PHEOMELANIN_SIGMA = np.array([0.343, 0.733, 1.924])
MELANIN_CAP = 1e-4  # 1 - melanin at least, before the logarithm (as Cycles)
TINT_FLOOR = 1e-6  # a black tint absorbs everything, finitely


def _roughness_factor(radial_roughness: float) -> float:
    x = float(radial_roughness)
    return (((((0.245 * x) + 5.574) * x - 10.73) * x + 2.532) * x - 0.215) * x + 5.969


def hair_absorption(
    melanin: float, redness: float, tint: np.ndarray, radial_roughness: float
) -> np.ndarray:
    """Absorption coefficient (3,) of the Melanin parametrization: the melanin amount
    -ln(1 - melanin) split into eumelanin (1 - redness) and pheomelanin (redness), plus the
    absorption of the Tint colour as Direct Coloring takes it."""
    amount = -np.log(max(1.0 - float(melanin), MELANIN_CAP))
    pigments = amount * (1.0 - redness) * EUMELANIN_SIGMA + amount * redness * PHEOMELANIN_SIGMA
    tinted = np.log(np.maximum(np.asarray(tint, np.float64)[:3], TINT_FLOOR))
    return pigments + (tinted / _roughness_factor(radial_roughness)) ** 2


def hair_color(absorption: np.ndarray, radial_roughness: float) -> np.ndarray:
    """Linear RGB (3,) whose Direct Coloring absorption is ``absorption``."""
    sigma = np.maximum(np.asarray(absorption, np.float64)[:3], 0.0)
    return np.exp(-np.sqrt(sigma) * _roughness_factor(radial_roughness))
