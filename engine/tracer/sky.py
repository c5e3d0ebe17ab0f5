"""Blender's Sky Texture: the sky's radiance along world directions, and its sun's disc.

Two physical models, as Blender 5 names them, both seen from ``altitude`` metres above a
spherical Earth, with the sun at ``sun_elevation`` (radians) over the horizon:

- **Multiple Scattering** (Blender 5's default): García Liñán's spectral model ("A
  spectral sky with four wavelengths", 2024, the model Blender 5 ships): molecules,
  aerosols and ozone sampled at 630, 560, 490 and 430 nm, single scattering marched
  along each view ray (64 steps, energy-conserving steps after Hillaire 2016), with
  the model's fit of higher orders and a grey ground of albedo 0.3 added at every step.
  The sun's transmittance comes from a 256 x 64 table over (cos zenith, altitude).
  Distances are kilometres.
- **Single Scattering** (Nishita, 1993; Blender 2.90 to 4.x's default): Rayleigh and
  Mie scattering in exponential layers and a tent of ozone, 21 wavelengths from 380 to
  780 nm, 32 steps along the view ray and an 8-node Gauss-Laguerre quadrature of the
  optical depth toward the sun. Its spectral data are physical: the sun a 5778 K black
  body at 1 AU, Rayleigh's lambda^-4 law, ozone's Chappuis band as a Gaussian, the CIE
  1931 functions in Wyman et al.'s fit. The sky below the horizon fades to black, as
  Cycles fades it.
  Distances are metres.

Both give CIE XYZ, turned into linear Rec.709 (Blender's scene linear) with negative
channels clamped. The sky is symmetric about the sun's azimuth, so it is tabulated once
over (azimuth from the sun in [0, pi], signed square root of the elevation) and read
bilinearly. The sun's disc is not in the table: :func:`sun_disc_radiance` gives its
radiance at its lowest and highest points (Cycles interpolates between them and darkens
the limb by 0.6), and :func:`sun_disc_light` the light of the part above the horizon,
which engine.sync turns into a sun light.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import astuple, dataclass

import numpy as np

from .blackbody import SECOND_RADIATION_M_K, XYZ_TO_REC709, matching_functions
from .color_nodes import LUMINANCE

# The table's columns over [0, pi] (grid points at both ends), and its rows over s: 0..1
# (Single Scattering, grid points at both ends) or -1..1 at cell centres, as Cycles' own
# 256-row table (Multiple Scattering: the sky changes steeply just below the horizon, so
# reading it between the same rows as Cycles keeps the same values there)
AZIMUTHS, ELEVATIONS, MS_ROWS = 129, 129, 256
LIMB_DARKENING = 0.6  # Cycles' disc: 1 - 0.6 (1 - sqrt(1 - (angle / radius)^2))
DISC_RINGS, DISC_SPOKES = 16, 32  # the polar grid the disc's light is summed over
MIN_SUN_DIAMETER = 0.0005  # radians: smaller discs are read at this size, as Cycles does

# Multiple Scattering (García Liñán's model), per wavelength 630, 560, 490, 430 nm
MS_EARTH_KM, MS_ATMOSPHERE_KM = 6371.0, 100.0
MS_GROUND_ALBEDO = 0.3
MS_AEROSOL_G = 0.8
MS_SUN_IRRADIANCE = np.array([1.679, 1.828, 1.986, 1.307])
MS_MOLECULAR_SCATTERING = np.array([6.605e-3, 1.067e-2, 1.842e-2, 3.156e-2])  # 1/km at 0 km
MS_OZONE_CROSS_SECTION = np.array([3.472e-25, 3.914e-25, 1.349e-25, 11.03e-27])
MS_OZONE_DOBSON = 334.5
MS_AEROSOL_ABSORPTION = np.array([2.8722e-24, 4.6168e-24, 7.9706e-24, 1.3578e-23])
MS_AEROSOL_SCATTERING = np.array([1.5908e-22, 1.7711e-22, 2.0942e-22, 2.4033e-22])
MS_AEROSOL_DENSITY, MS_AEROSOL_BACKGROUND, MS_AEROSOL_HEIGHT_KM = 1.3681e20, 2e6, 0.73
MS_HIGHER_ORDERS = 0.02 * np.array([0.217, 0.347, 0.594, 1.0])
MS_SPECTRUM_TO_XYZ = np.array(
    [
        [53.386917738564668, 22.981337506691025, 0.0],
        [43.904844466369358, 71.347795700053394, 0.102506867965741],
        [1.6137278251608962, 18.422960591455485, 31.742921188390806],
        [20.762668673810577, 2.3614213523314369, 110.48009643252140],
    ]
)
MS_STEPS = 64
# (3, 4) extinction per unit of each density (molecules, aerosols, ozone), per wavelength
_MS_EXTINCTION = np.stack(
    [
        MS_MOLECULAR_SCATTERING,
        MS_AEROSOL_SCATTERING + MS_AEROSOL_ABSORPTION,
        MS_OZONE_CROSS_SECTION * MS_OZONE_DOBSON,
    ]
)
MS_TABLE_COSINES, MS_TABLE_ALTITUDES = 256, 64
MS_MAX_ALTITUDE_M = 99999.0

# Single Scattering (Nishita's model)
SS_EARTH_M, SS_ATMOSPHERE_M = 6360e3, 6420e3
SS_RAYLEIGH_SCALE_M, SS_MIE_SCALE_M = 8e3, 1.2e3
SS_MIE_COEFF, SS_MIE_EXTINCTION, SS_MIE_G = 2e-5, 1.11, 0.76
SS_RAYLEIGH_550 = 1.235e-5  # 1/m at sea level and 550 nm, scaled by (550 / lambda)^4
SS_OZONE_PEAK, SS_OZONE_NM, SS_OZONE_WIDTH_NM = 2.74e-6, 600.0, 55.0  # 1/m at the tent's top
SS_OZONE_TOP_M, SS_OZONE_HALF_M = 25e3, 15e3
SS_SUN_K, SS_SUN_SOLID_ANGLE = 5778.0, 6.8e-5  # the sun as a black body, sr seen from 1 AU
SS_WAVELENGTHS_NM = np.linspace(380.0, 780.0, 21)
SS_STEPS, SS_DEPTH_NODES = 32, 8
SS_MAX_ALTITUDE_M = 59999.0
# Below the horizon Cycles 5.3 fades the horizon's colour (its table read at 0.508) by
# (1 + 2.5 z)^3, black from z = -0.4. The power 3.1 fits Cycles' renders within 0.2 % from
# z = -0.01 to -0.3 (measured), where 3 is up to 16 % off: it makes up for the horizon's
# colour, which Whitted reads from its own table's lowest rows
SS_FADE_POWER = 3.1


@dataclass(frozen=True)
class Atmosphere:
    """What a sky is seen through: the viewer's Altitude (metres) and Blender's Air,
    Aerosol and Ozone density factors."""

    altitude_m: float
    air: float
    aerosol: float
    ozone: float


@dataclass(frozen=True, eq=False)
class SkyTable:
    """A sky's linear Rec.709 radiance (W/(m^2 sr) per channel), ``rgb`` (rows, azimuths, 3)
    over the azimuth from the sun, 0..pi, and s = sign(e) sqrt(|e| / (pi/2)) of the
    elevation e: -1..1 (Multiple Scattering) or 0..1 (Single Scattering, ``single``), both
    evenly (see AZIMUTHS). ``sun_elevation`` and ``sun_azimuth`` (radians, atan2(y, x) in
    world space) place the sun; ``atmosphere`` is what the sky is seen through."""

    rgb: np.ndarray
    single: bool
    sun_elevation: float
    sun_azimuth: float
    atmosphere: Atmosphere

    @property
    def sun_direction(self) -> np.ndarray:
        """Unit world direction (3,) toward the sun's centre."""
        e, a = self.sun_elevation, self.sun_azimuth
        return np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])


@dataclass(frozen=True)
class SunDisc:
    """A Sky Texture's sun disc: angular diameter (radians, at least MIN_SUN_DIAMETER) and
    Sun Intensity."""

    diameter: float
    intensity: float


def placed_sun(elevation: float, rotation: float) -> tuple[float, float]:
    """(elevation in [-pi/2, pi/2], azimuth atan2(y, x)) of Blender's Sun Elevation and Sun
    Rotation (radians): an elevation past the zenith wraps over it and turns the sun half
    a turn, as Cycles does; Rotation 0 puts the sun toward +Y, and it turns toward +X."""
    e = math.fmod(elevation, 2.0 * math.pi)
    if abs(e) >= math.pi:
        e -= math.copysign(2.0 * math.pi, e)
    if e >= 0.5 * math.pi or e <= -0.5 * math.pi:
        e = math.copysign(math.pi, e) - e
        rotation += math.pi
    return e, math.remainder(0.5 * math.pi - rotation, 2.0 * math.pi)


def sky_table(
    single: bool,
    elevation: float,
    rotation: float,
    altitude_m: float,
    air: float,
    aerosol: float,
    ozone: float,
) -> SkyTable:
    """The table of a Sky Texture's settings (angles in radians, densities as Blender's
    Air, Aerosol and Ozone factors); computed once per distinct setting."""
    e, azimuth = placed_sun(elevation, rotation)
    rgb = _sky_rgb(single, e, altitude_m, air, aerosol, ozone)
    return SkyTable(rgb, single, e, azimuth, Atmosphere(altitude_m, air, aerosol, ozone))


def sky_radiance(table: SkyTable, directions: np.ndarray) -> np.ndarray:
    """Linear RGB (n, 3) of the sky along world ``directions`` (n, 3), the sun's disc left
    out. As in Cycles the elevation is read from z as it is (clamped to [-1, 1]), so a
    vector that is not unit (an object's generated coordinates) reads other elevations."""
    d = np.asarray(directions, np.float64)
    z = np.clip(d[:, 2], -1.0, 1.0)
    away = np.abs(np.angle(np.exp(1j * (np.arctan2(d[:, 1], d[:, 0]) - table.sun_azimuth))))
    column = away / np.pi * (AZIMUTHS - 1)
    elevation = np.arcsin(z)
    s = np.sign(elevation) * np.sqrt(np.abs(elevation) / (0.5 * np.pi))
    if not table.single:
        return _bilinear(table.rgb, (s + 1.0) * 0.5 * MS_ROWS - 0.5, column)
    horizon = 0.016  # Cycles reads the sky below the horizon at its lowest row's height
    rows = np.where(z >= 0.0, s, horizon) * (ELEVATIONS - 1)
    fade = np.where(z >= 0.0, 1.0, np.maximum(1.0 + 2.5 * z, 0.0) ** SS_FADE_POWER)
    return _bilinear(table.rgb, rows, column) * fade[:, None]


def sun_disc_radiance(
    single: bool,
    elevation: float,
    diameter: float,
    altitude_m: float,
    air: float,
    aerosol: float,
    ozone: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Linear RGB (3,) of the sun's disc at its lowest and highest points (W/(m^2 sr)), for
    a sun of angular ``diameter`` whose centre is at ``elevation`` (placed as
    :func:`placed_sun`); black below the horizon for Single Scattering."""
    half = 0.5 * diameter
    # in float32, as Cycles: a small disc's 1 - cos rounds to float32 steps (at 0.0005 rad
    # up to 1.9 times its value), and Cycles' renders show the disc that much dimmer
    solid_angle = 2.0 * math.pi * float(np.float32(1.0) - np.cos(np.float32(half)))
    edges = np.array([elevation - half, elevation + half])
    if single:
        altitude = min(max(altitude_m, 1.0), SS_MAX_ALTITUDE_M)
        if edges[1] <= 0.0:
            return np.zeros(3), np.zeros(3)
        up = np.maximum(edges, 0.0)
        directions = np.stack([np.cos(up), np.zeros(2), np.sin(up)], axis=1)
        origin = np.array([[0.0, 0.0, SS_EARTH_M + altitude]]).repeat(2, axis=0)
        depth = _ss_optical_depth(origin, directions)
        tau = (
            np.outer(depth[:, 0] * air, _ss_rayleigh())
            + (SS_MIE_EXTINCTION * SS_MIE_COEFF * depth[:, 1] * aerosol)[:, None]
        )
        spectrum = _ss_irradiance() * np.exp(-tau) / solid_angle
        xyz = _ss_to_xyz(spectrum)
    else:
        altitude = min(max(altitude_m, 1.0), MS_MAX_ALTITUDE_M) / 1000.0
        coefficients = _MsAtmosphere(air, aerosol, ozone)
        transmittance = coefficients.transmittance(
            np.sin(edges), np.full(2, altitude / MS_ATMOSPHERE_KM)
        )
        xyz = (MS_SUN_IRRADIANCE * transmittance / solid_angle) @ MS_SPECTRUM_TO_XYZ
    rgb = np.maximum(xyz @ XYZ_TO_REC709.T, 0.0)
    return rgb[0], rgb[1]


def sun_disc_light(
    table: SkyTable,
    diameter: float,
    through: Callable[[np.ndarray], np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray] | None:
    """(irradiance (3,) W/m^2 facing its centre, unit world direction (3,) toward its light) of the
    sun's disc of angular ``diameter`` in the sky of ``table``, as Cycles draws it: at each
    direction the radiance
    between the disc's lowest and highest points by elevation, darkened toward the limb,
    only above the Earth's edge (for Single Scattering too, whose disc is black once its
    top is below the horizon: :func:`sun_disc_radiance`), each sample
    first ``through`` a function when given (colour nodes after the sky). Summed over a
    polar grid of the disc; the direction is the light's luminance-weighted centroid. None
    when no part of the disc is above."""
    single, elevation, seen_through = table.single, table.sun_elevation, table.atmosphere
    half = 0.5 * diameter
    lowest = -earth_angle(seen_through.altitude_m)
    if elevation + half <= lowest:
        return None
    bottom, top = sun_disc_radiance(single, elevation, diameter, *astuple(seen_through))
    inner = np.arange(DISC_RINGS) / DISC_RINGS * half
    outer = (np.arange(DISC_RINGS) + 1.0) / DISC_RINGS * half
    angle = np.repeat(0.5 * (inner + outer), DISC_SPOKES)
    cell = np.repeat(2.0 * np.pi * (np.cos(inner) - np.cos(outer)) / DISC_SPOKES, DISC_SPOKES)
    spoke = np.tile(2.0 * np.pi * (np.arange(DISC_SPOKES) + 0.5) / DISC_SPOKES, DISC_RINGS)
    e, a = elevation, table.sun_azimuth
    centre = table.sun_direction
    up = np.array([-math.sin(e) * math.cos(a), -math.sin(e) * math.sin(a), math.cos(e)])
    side = np.array([-math.sin(a), math.cos(a), 0.0])
    around = np.cos(spoke)[:, None] * up + np.sin(spoke)[:, None] * side
    directions = np.cos(angle)[:, None] * centre + np.sin(angle)[:, None] * around
    height = np.arcsin(np.clip(directions[:, 2], -1.0, 1.0))
    share = ((height - elevation) / diameter + 0.5)[:, None]
    limb = 1.0 - LIMB_DARKENING * (1.0 - np.sqrt(np.maximum(1.0 - (angle / half) ** 2, 0.0)))
    radiance = (bottom + (top - bottom) * share) * limb[:, None]
    if through is not None:
        radiance = through(radiance)
    weight = np.where(height > lowest, cell, 0.0)
    # facing the sun: a sun light of irradiance S is a disc of radiance S / (pi sin^2 h)
    irradiance = (radiance * (weight * np.cos(angle))[:, None]).sum(axis=0)
    glow = np.maximum(radiance @ LUMINANCE, 0.0) * weight
    if not (irradiance > 0.0).any() or glow.sum() <= 0.0:
        return None
    toward = (directions * glow[:, None]).sum(axis=0)
    return irradiance, toward / np.linalg.norm(toward)


def earth_angle(altitude_m: float) -> float:
    """How far below the horizon (radians) the Earth's edge is, seen from ``altitude_m``
    (Cycles draws no sun disc below it; it takes the altitude unclamped)."""
    altitude = max(altitude_m, 0.0) / 1000.0
    return 0.5 * math.pi - math.asin(MS_EARTH_KM / (MS_EARTH_KM + altitude))


def _bilinear(grid: np.ndarray, row: np.ndarray, column: np.ndarray) -> np.ndarray:
    """(n, 3) of ``grid`` (rows, columns, 3) at fractional indices, clamped to its edges."""
    rows, columns = grid.shape[:2]
    row = np.clip(row, 0.0, rows - 1.0)
    column = np.clip(column, 0.0, columns - 1.0)
    i = np.minimum(row.astype(np.int64), rows - 2)
    j = np.minimum(column.astype(np.int64), columns - 2)
    ti, tj = (row - i)[:, None], (column - j)[:, None]
    flat = grid.reshape(rows * columns, -1)
    at = i * columns + j

    def corner(offset: int) -> np.ndarray:
        return np.take(flat, at + offset, axis=0)

    top = corner(0) * (1.0 - tj) + corner(1) * tj
    bottom = corner(columns) * (1.0 - tj) + corner(columns + 1) * tj
    return top * (1.0 - ti) + bottom * ti


def _sphere_hit(points: np.ndarray, directions: np.ndarray, radius: float) -> np.ndarray:
    """Distance (n,) along unit ``directions`` from ``points`` (n, 3) to the nearest
    crossing of the centred sphere of ``radius`` ahead, -1 where there is none."""
    b = np.einsum("ij,ij->i", points, directions)
    c = np.einsum("ij,ij->i", points, points) - radius * radius
    disc = b * b - c
    root = np.sqrt(np.maximum(disc, 0.0))
    near, far = -b - root, -b + root
    t = np.where(near > 0.0, near, far)
    return np.where((disc < 0.0) | ((c > 0.0) & (b > 0.0)) | (t <= 0.0), -1.0, t)


def table_directions(single: bool) -> tuple[np.ndarray, int]:
    """(rows x columns, 3) unit directions of the table's cells (row-major) with the sun
    toward +X, and the number of rows."""
    if single:
        s = np.linspace(0.0, 1.0, ELEVATIONS)
    else:
        s = 2.0 * (np.arange(MS_ROWS) + 0.5) / MS_ROWS - 1.0
    elevation = np.sign(s) * s * s * 0.5 * np.pi
    azimuth = np.linspace(0.0, np.pi, AZIMUTHS)
    e, a = np.meshgrid(elevation, azimuth, indexing="ij")
    directions = np.stack([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)], axis=-1)
    return directions.reshape(-1, 3), s.size


@functools.lru_cache(maxsize=8)
def _sky_rgb(
    single: bool, elevation: float, altitude_m: float, air: float, aerosol: float, ozone: float
) -> np.ndarray:
    directions, rows = table_directions(single)
    sun = np.array([math.cos(elevation), 0.0, math.sin(elevation)])
    if single:
        xyz = _ss_sky(directions, sun, altitude_m, air, aerosol, ozone)
    else:
        xyz = _ms_sky(directions, sun, altitude_m, air, aerosol, ozone)
    rgb = np.maximum(xyz @ XYZ_TO_REC709.T, 0.0)
    rgb.setflags(write=False)
    return rgb.reshape(rows, -1, 3)


class _MsAtmosphere:
    """García Liñán's atmosphere scaled by Blender's Air, Aerosol and Ozone factors:
    collision coefficients (1/km, per wavelength) by altitude, and the sun's
    transmittance table."""

    def __init__(self, air: float, aerosol: float, ozone: float) -> None:
        self.air, self.aerosol, self.ozone = air, aerosol, ozone

    def coefficients(self, altitude_km: np.ndarray) -> tuple[np.ndarray, ...]:
        """(molecular scattering, aerosol scattering, extinction), each (n, 4)."""
        h = np.maximum(altitude_km, 0.0)
        log_h = np.log(np.maximum(h, 1e-4))
        densities = np.stack(  # molecules, aerosols, ozone: one factor per point each
            [
                self.air * np.exp(-0.07771971 * h**1.16364243),
                self.aerosol
                * (MS_AEROSOL_DENSITY * np.exp(-h / MS_AEROSOL_HEIGHT_KM) + MS_AEROSOL_BACKGROUND),
                self.ozone * 3.78547397e20 * np.exp(-((log_h - 3.22261) ** 2) * 5.55555555 - log_h),
            ],
            axis=1,
        )
        molecular = densities[:, :1] * MS_MOLECULAR_SCATTERING
        aerosol_scattering = densities[:, 1:2] * MS_AEROSOL_SCATTERING
        return molecular, aerosol_scattering, densities @ _MS_EXTINCTION

    def transmittance(self, cos_zenith: np.ndarray, normalized_altitude: np.ndarray):
        """(n, 4) transmittance toward directions at ``cos_zenith`` from altitudes (as a
        share of the atmosphere's thickness) to the top of the atmosphere; the ground is
        not tested (paths below the horizon cross it, nearly opaque)."""
        c = np.clip(np.asarray(cos_zenith, np.float64), -1.0, 1.0)
        directions = np.stack([np.sqrt(1.0 - c * c), np.zeros_like(c), c], axis=1)
        radius = MS_EARTH_KM + np.asarray(normalized_altitude, np.float64) * MS_ATMOSPHERE_KM
        origins = np.stack([np.zeros_like(c), np.zeros_like(c), radius], axis=1)
        step = _sphere_hit(origins, directions, MS_EARTH_KM + MS_ATMOSPHERE_KM) / MS_STEPS
        depth = np.zeros((c.size, 4))
        for k in range(MS_STEPS):
            points = origins + directions * ((k + 0.5) * step)[:, None]
            altitude = np.linalg.norm(points, axis=1) - MS_EARTH_KM
            depth += self.coefficients(altitude)[2] * step[:, None]
        return np.exp(-depth)

    @functools.cached_property
    def table(self) -> np.ndarray:
        """(altitudes, cosines, 4) the transmittance at evenly spaced altitudes (0 to the
        top) and zenith cosines (-1 to 1), grid points included."""
        cosine = np.linspace(-1.0, 1.0, MS_TABLE_COSINES)
        altitude = np.linspace(0.0, 1.0, MS_TABLE_ALTITUDES)
        a, c = np.meshgrid(altitude, cosine, indexing="ij")
        return self.transmittance(c.ravel(), a.ravel()).reshape(a.shape + (4,))

    def at_ground(self, cos_zenith: np.ndarray) -> np.ndarray:
        """(n, 4) :attr:`table`'s ground row read linearly."""
        cosines = np.linspace(-1.0, 1.0, MS_TABLE_COSINES)
        row = self.table[0]
        return np.stack([np.interp(cos_zenith, cosines, row[:, k]) for k in range(4)], axis=1)

    def overhead(self, normalized_altitude: np.ndarray) -> np.ndarray:
        """(n, 4) :attr:`table` toward the zenith read linearly."""
        altitudes = np.linspace(0.0, 1.0, MS_TABLE_ALTITUDES)
        column = self.table[:, -1]
        return np.stack(
            [np.interp(normalized_altitude, altitudes, column[:, k]) for k in range(4)], axis=1
        )

    def looked_up(self, cos_zenith: np.ndarray, normalized_altitude: np.ndarray) -> np.ndarray:
        """(n, 4) :attr:`table` read bilinearly."""
        column = np.clip(cos_zenith * 0.5 + 0.5, 0.0, 1.0) * (MS_TABLE_COSINES - 1)
        row = np.clip(normalized_altitude, 0.0, 1.0) * (MS_TABLE_ALTITUDES - 1)
        return _bilinear(self.table, row, column)


def _ms_sky(directions, sun, altitude_m, air, aerosol, ozone) -> np.ndarray:
    """(n, 3) XYZ in-scattered along ``directions`` (n, 3) by the Multiple Scattering model."""
    atmosphere = _MsAtmosphere(air, aerosol, ozone)
    n = directions.shape[0]
    altitude = min(max(altitude_m, 1.0), MS_MAX_ALTITUDE_M) / 1000.0
    origins = np.tile([0.0, 0.0, MS_EARTH_KM + altitude], (n, 1))
    top = _sphere_hit(origins, directions, MS_EARTH_KM + MS_ATMOSPHERE_KM)
    ground = _sphere_hit(origins, directions, MS_EARTH_KM)
    step = np.where(ground < 0.0, top, ground) / MS_STEPS
    cos_sun = -(directions @ sun)  # the scattering angle's cosine: toward the viewer
    molecular_phase = (3.0 / (16.0 * np.pi)) * (1.0 + cos_sun * cos_sun)
    g = MS_AEROSOL_G
    den = 1.0 + g * g + 2.0 * g * cos_sun
    aerosol_phase = (1.0 - g * g) / (4.0 * np.pi * den * np.sqrt(den))
    to_sun_at_ground = atmosphere.overhead(np.zeros(1))
    radiance = np.zeros((n, 4))
    transmittance = np.ones((n, 4))
    for k in range(MS_STEPS):
        points = origins + directions * ((k + 0.5) * step)[:, None]
        radius = np.linalg.norm(points, axis=1)
        height = np.maximum(radius - MS_EARTH_KM, 0.0)
        share = height / MS_ATMOSPHERE_KM
        cos_zenith = (points @ sun) / radius
        molecular, aerosol_scattering, extinction = atmosphere.coefficients(height)
        to_sun = atmosphere.looked_up(cos_zenith, share)
        planet = 2.0 * np.pi * (1.0 - np.sqrt(1.0 - (MS_EARTH_KM / radius) ** 2))
        ground_light = (
            (planet / (4.0 * np.pi) * (MS_GROUND_ALBEDO / np.pi) * cos_zenith)[:, None]
            * atmosphere.at_ground(cos_zenith)
            * to_sun_at_ground
            / atmosphere.overhead(share)
        )
        higher = MS_HIGHER_ORDERS / (1.0 + 5.0 * np.exp(-17.92 * cos_zenith))[:, None]
        scattered = ground_light + higher
        source = MS_SUN_IRRADIANCE * (
            molecular * (molecular_phase[:, None] * to_sun + scattered)
            + aerosol_scattering * (aerosol_phase[:, None] * to_sun + scattered)
        )
        through = np.exp(-step[:, None] * extinction)
        radiance += transmittance * source * (1.0 - through) / np.maximum(extinction, 1e-7)
        transmittance *= through
    return radiance @ MS_SPECTRUM_TO_XYZ


@functools.cache
def _ss_rayleigh() -> np.ndarray:
    """(21,) Rayleigh scattering coefficients (1/m) at sea level."""
    return SS_RAYLEIGH_550 * (550.0 / SS_WAVELENGTHS_NM) ** 4


@functools.cache
def _ss_ozone() -> np.ndarray:
    """(21,) ozone absorption (1/m) at the ozone layer's densest: the Chappuis band."""
    w = SS_WAVELENGTHS_NM
    return SS_OZONE_PEAK * np.exp(-0.5 * ((w - SS_OZONE_NM) / SS_OZONE_WIDTH_NM) ** 2)


@functools.cache
def _ss_irradiance() -> np.ndarray:
    """(21,) the sun's spectral irradiance above the atmosphere (W/(m^2 nm)): a 5778 K
    black body's radiance times the solid angle it fills from 1 AU."""
    metres = SS_WAVELENGTHS_NM * 1e-9
    planck = 1.191042972e-16 / (metres**5 * np.expm1(SECOND_RADIATION_M_K / (metres * SS_SUN_K)))
    return planck * SS_SUN_SOLID_ANGLE * 1e-9


@functools.cache
def _ss_cmf() -> np.ndarray:
    """(21, 3) the CIE 1931 functions at the model's wavelengths times their 20 nm step."""
    return matching_functions(SS_WAVELENGTHS_NM) * (SS_WAVELENGTHS_NM[1] - SS_WAVELENGTHS_NM[0])


def _ss_to_xyz(spectrum: np.ndarray) -> np.ndarray:
    return spectrum @ _ss_cmf()


def _ss_densities(points: np.ndarray) -> np.ndarray:
    """(n, 3) Rayleigh, Mie and ozone densities (0..1) at ``points`` (n, 3, metres)."""
    h = np.maximum(np.linalg.norm(points, axis=1) - SS_EARTH_M, 0.0)  # no overflow inside
    rayleigh = np.exp(-h / SS_RAYLEIGH_SCALE_M)
    mie = np.exp(-h / SS_MIE_SCALE_M)
    ozone = np.maximum(0.0, 1.0 - np.abs(h - SS_OZONE_TOP_M) / SS_OZONE_HALF_M)
    return np.stack([rayleigh, mie, ozone], axis=1)


@functools.cache
def _laguerre() -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Laguerre nodes and weights (times e^x) for SS_DEPTH_NODES points, rescaled so
    the last node stays inside the path: the optical depth falls about exponentially."""
    x, w = np.polynomial.laguerre.laggauss(SS_DEPTH_NODES)
    scale = 25.0
    return x / scale, w * np.exp(x) / scale


def _ss_optical_depth(points: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """(n, 3) Rayleigh, Mie and ozone optical depths (density x metres) from ``points`` to
    the top of the atmosphere along ``direction`` (3,) or (n, 3)."""
    direction = np.broadcast_to(direction, points.shape)
    length = _sphere_hit(points, direction, SS_ATMOSPHERE_M)
    nodes, weights = _laguerre()
    depth = np.zeros((points.shape[0], 3))
    for node, weight in zip(nodes, weights, strict=True):
        depth += _ss_densities(points + direction * (node * length)[:, None]) * weight
    return depth * length[:, None]


def _ss_sky(directions, sun, altitude_m, air, aerosol, ozone) -> np.ndarray:
    """(n, 3) XYZ singly scattered along ``directions`` (n, 3) by Nishita's model."""
    n = directions.shape[0]
    altitude = min(max(altitude_m, 1.0), SS_MAX_ALTITUDE_M)
    origins = np.tile([0.0, 0.0, SS_EARTH_M + altitude], (n, 1))
    step = _sphere_hit(origins, directions, SS_ATMOSPHERE_M) / SS_STEPS
    cos_sun = directions @ sun
    g2 = SS_MIE_G * SS_MIE_G
    rayleigh_phase = 3.0 / (16.0 * np.pi) * (1.0 + cos_sun**2)
    mie_phase = (3.0 * (1.0 - g2) * (1.0 + cos_sun**2)) / (
        8.0 * np.pi * (2.0 + g2) * (1.0 + g2 - 2.0 * SS_MIE_G * cos_sun) ** 1.5
    )
    scale = np.array([air, aerosol, ozone])
    extinction = np.stack(
        [_ss_rayleigh(), np.full(21, SS_MIE_EXTINCTION * SS_MIE_COEFF), _ss_ozone()], axis=0
    )  # (3, 21): per density, per wavelength
    spectrum = np.zeros((n, 21))
    depth = np.zeros((n, 3))
    for k in range(SS_STEPS):
        points = origins + directions * ((k + 0.5) * step)[:, None]
        density = _ss_densities(points) * scale
        depth += density * step[:, None]
        r2 = np.einsum("ij,ij->i", points, points)
        b = points @ sun
        lit = ~((sun[2] < 0.0) & (b * b - (r2 - SS_EARTH_M**2) >= 0.0))
        toward_sun = _ss_optical_depth(points, sun) * scale
        attenuation = np.exp(-((depth + toward_sun) @ extinction))
        scattering = (
            np.outer(density[:, 0] * rayleigh_phase, _ss_rayleigh())
            + (density[:, 1] * mie_phase * SS_MIE_COEFF)[:, None]
        )
        spectrum += np.where(lit[:, None], attenuation * scattering, 0.0) * step[:, None]
    return _ss_to_xyz(spectrum * _ss_irradiance())
