"""The world's ambient light by the surface's normal, from nine spherical harmonics.

A world that varies with direction (an environment map, a sky, a graph read along the
view) lights a surface facing n with the irradiance E(n) of the hemisphere around n.
Ramamoorthi and Hanrahan ("An Efficient Representation for Irradiance Environment Maps",
SIGGRAPH 2001) showed that E is nearly all in the first nine real spherical harmonics of
the radiance L (bands l <= 2, within about 1 % for natural lighting):

    E(n) = sum_lm A_l L_lm Y_lm(n),   A_0 = pi, A_1 = 2 pi / 3, A_2 = pi / 4.

The ambient term's Ia then follows the normal, E(n) / pi: the world's mean radiance under
a uniform world, more under a bright sky facing up, less facing a dark ground. It still
ignores occlusion (the classic ambient term). :func:`ambient_by_normal` gives Ia(n) over the world's mean radiance per channel (nine
coefficients and a sun), so the tracer multiplies
its ambient terms by :func:`ambient_ratio` at each hit. A map's sun (a compact source far
brighter than the rest) rings in nine harmonics: its light is taken out and lights each
normal by its clamped cosine instead. Directions are world space.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .color_nodes import LUMINANCE
from .glossy_world import (
    GRID_COLUMNS,
    GRID_ROWS,
    MAX_SPREAD,
    grid_cells,
    grid_directions,
    lobe_light,
    prefiltered,
)
from .textures import (
    ImageTexture,
    Texture,
    environment,
    image_column_blocks,
    image_row_blocks,
    is_environment_map,
    sphere_lattice,
)
from .vec import dot

# Band factors A_l / pi of the nine harmonics (l = 0, 1, 1, 1, 2, 2, 2, 2, 2)
BAND_FACTORS = np.array([1.0, 2 / 3, 2 / 3, 2 / 3, 0.25, 0.25, 0.25, 0.25, 0.25])
Y00 = 0.5 / np.sqrt(np.pi)
LATTICE_POINTS = 16384  # directions a sky or a graph is projected from
MAX_COLUMNS = 256  # an image's rows are averaged down to this many runs first (1.4 degrees)
SUN_CONTRAST = 50.0  # a map's sun: texels brighter than this times its mean luminance ...
SUN_RADIUS_RAD = np.radians(8.0)  # ... within this angle of its centre
SUN_GROUPS = 8  # groups of bright texels weighed against each other for the sun


def basis(directions: np.ndarray) -> np.ndarray:
    """(n, 9) the real spherical harmonics of bands 0 to 2 at unit ``directions`` (n, 3)."""
    x, y, z = directions[:, 0], directions[:, 1], directions[:, 2]
    return np.stack(
        [
            np.full_like(x, Y00),
            0.488602512 * y,
            0.488602512 * z,
            0.488602512 * x,
            1.092548431 * x * y,
            1.092548431 * y * z,
            0.315391565 * (3.0 * z * z - 1.0),
            1.092548431 * x * z,
            0.546274215 * (x * x - y * y),
        ],
        axis=1,
    )


@dataclass(frozen=True)
class AmbientByNormal:
    """The ambient light by the normal over the world's mean radiance, per channel: the
    nine harmonics' ``coefficients`` (9, 3) of the world without its compact bright
    sources, and those sources as directions ``suns`` (k, 3, unit, world space) each
    lighting a normal n by ``sun_shares`` (k, 3) x max(0, n . sun): an HDRI's sun, whose
    light the harmonics would ring around (black sides, a bright patch opposite)."""

    coefficients: np.ndarray
    suns: np.ndarray
    sun_shares: np.ndarray
    # (levels, rows, columns, 3) the world without its suns seen by glossy lobes over its
    # mean (engine.tracer.glossy_world.prefiltered)
    lobes: np.ndarray


def ambient_by_normal(texture: Texture) -> AmbientByNormal:
    """The world ``texture``'s ambient light by the normal (see
    :func:`engine.tracer.textures.environment`); a channel without light gets the
    constant 1. An equirectangular map's light above :func:`sun_threshold` within
    SUN_RADIUS_RAD of the centre of its bright texels holding the most light is a sun
    lighting by its clamped cosine (for a map :func:`split_sun` made a sun light of, what
    bright light it left: a second sun); a glossy lobe reads the rest prefiltered
    (engine.tracer.glossy_world)."""
    radiance, sun_light, toward, grid = _projected(texture)
    mean = radiance[0] * Y00 + sun_light / (4.0 * np.pi)
    dark = mean <= 0.0
    scale = np.where(dark, 1.0, mean)
    coefficients = BAND_FACTORS[:, None] * radiance / scale
    coefficients[:, dark] = 0.0
    coefficients[0, dark] = 1.0 / Y00
    lobes = prefiltered(grid, mean)
    if toward is None:
        return AmbientByNormal(coefficients, np.zeros((0, 3)), np.zeros((0, 3)), lobes)
    shares = np.where(dark, 0.0, sun_light / (np.pi * scale))
    return AmbientByNormal(coefficients, toward[None], shares[None], lobes)


def ambient_ratio(ambient: AmbientByNormal, normals: np.ndarray) -> np.ndarray:
    """(n, 3) Ia(n) over the world's mean radiance at unit ``normals`` (n, 3): the
    harmonics' part, never negative (the band limit rings a little below zero behind a
    bright side), plus each sun's clamped cosine. Summed term by term, so a point's value
    does not depend on the batch it is shaded in."""
    ratio = _harmonics_sum(basis(normals), ambient.coefficients)
    return np.maximum(ratio, 0.0) + ambient_sun_light(ambient, normals)


def _harmonics_sum(harmonics: np.ndarray, coefficients: np.ndarray) -> np.ndarray:
    """(n, 3) the nine ``harmonics`` (n, 9) weighed by ``coefficients`` (9, 3), summed term
    by term in a fixed order (a matrix product's order may follow the batch)."""
    ratio = harmonics[:, :1] * coefficients[0]
    for k in range(1, 9):
        ratio += harmonics[:, k : k + 1] * coefficients[k]
    return ratio


def ambient_sun_parts(ambient: AmbientByNormal, normals: np.ndarray) -> list[np.ndarray]:
    """(n, 3) per kept sun (AmbientByNormal.suns): its share of the ambient light at unit
    ``normals`` (n, 3) over the world's mean, its clamped cosine times its share."""
    return [
        np.maximum(dot(normals, sun), 0.0)[:, None] * share
        for sun, share in zip(ambient.suns, ambient.sun_shares, strict=True)
    ]


def ambient_sun_light(ambient: AmbientByNormal, normals: np.ndarray) -> np.ndarray:
    """(n, 3) the kept suns' part of :func:`ambient_ratio` at unit ``normals``."""
    total = np.zeros((normals.shape[0], 3))
    for part in ambient_sun_parts(ambient, normals):
        total += part
    return total


def radiance_ratio(ambient: AmbientByNormal, directions: np.ndarray) -> np.ndarray:
    """(n, 3) the world's radiance toward unit ``directions`` (n, 3) over its mean, from
    the nine harmonics (never negative), its compact suns left out: what weighs the
    ambient occlusion rays by the light they would bring. Summed term by term, as
    :func:`ambient_ratio`."""
    radiance = ambient.coefficients / BAND_FACTORS[:, None]
    return np.maximum(_harmonics_sum(basis(directions), radiance), 0.0)


def lobe_ratio(ambient: AmbientByNormal, directions: np.ndarray, spread: np.ndarray) -> np.ndarray:
    """(n, 3) the world's light a glossy lobe gathers over the world's mean: a lobe
    (s + 1) / (2 pi) cos^s about unit ``directions`` (n, 3) of exponent ``spread`` (n,)
    (1 is the cosine lobe of :func:`ambient_ratio`; clamped to [1, MAX_SPREAD]) read from
    the prefiltered table (engine.tracer.glossy_world); a sun adds its share times
    (s + 1) / 2 cos^s."""
    s = np.clip(np.asarray(spread, np.float64), 1.0, MAX_SPREAD)
    ratio = lobe_light(ambient.lobes, directions, s)
    s = s[:, None]
    for sun, share in zip(ambient.suns, ambient.sun_shares, strict=True):
        cosine = np.maximum(dot(directions, sun), 0.0)[:, None]
        ratio += 0.5 * (s + 1.0) * cosine**s * share
    return ratio


class _Grid:
    """The world's light summed onto the cells of glossy_world's grid, by solid angle."""

    def __init__(self) -> None:
        cells = GRID_ROWS * GRID_COLUMNS
        self.light, self.area = np.zeros((cells, 3)), np.zeros(cells)

    def add(self, directions: np.ndarray, solid_angle: np.ndarray, light: np.ndarray) -> None:
        cell = grid_cells(directions)
        size = self.area.size
        self.area += np.bincount(cell, solid_angle, size)
        for c in range(3):
            self.light[:, c] += np.bincount(cell, light[:, c] * solid_angle, size)

    def radiance(self, coefficients: np.ndarray) -> np.ndarray:
        """(cells, 3) each cell's mean radiance; cells no texel or lattice point fell in
        (the poles of a small map) take the harmonics' radiance ``coefficients`` there."""
        empty = self.area <= 0.0
        mean = self.light / np.where(empty, 1.0, self.area)[:, None]
        if empty.any():
            centres = grid_directions()[0][empty]
            harmonics = basis(centres)
            mean[empty] = np.maximum(harmonics @ coefficients, 0.0)
        return mean


def _projected(texture: Texture) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray]:
    """(L_lm (9, 3) of the world without its sun, the sun's irradiance facing it (3,), the
    unit direction toward the sun or None, the radiance (cells, 3) of the world without
    its sun on glossy_world's grid): an equirectangular map (without a translation in its
    mapping) texel by texel, other worlds from an even lattice of directions."""
    mapping = np.asarray(texture.mapping, np.float64) if is_environment_map(texture) else None
    if mapping is not None and not mapping[:3, 3].any():
        return _image_projected(texture, mapping[:3, :3])
    directions = sphere_lattice(LATTICE_POINTS)
    radiance = environment(texture, directions)
    solid_angle = np.full(LATTICE_POINTS, 4.0 * np.pi / LATTICE_POINTS)
    coefficients = basis(directions).T @ (radiance * solid_angle[:, None])
    grid = _Grid()
    grid.add(directions, solid_angle, radiance)
    return coefficients, np.zeros(3), None, grid.radiance(coefficients)


def _texels(texture: ImageTexture, linear: np.ndarray):
    """(world directions (n, 3), solid angles (n,), linear RGB (n, 3)) of the map's texels
    (rows averaged down to runs of at most MAX_COLUMNS), a block of rows at a time: each
    run's centre taken back through the mapping's ``linear`` part A^-1 to the world
    direction reading it, its solid angle times the map's Jacobian |det A| / |A s|^3."""
    h = texture.pixels.shape[0]
    inverse = np.linalg.inv(linear)
    for start, block, edges in image_column_blocks(texture, MAX_COLUMNS):  # row 0: bottom
        rows, width = block.shape[0], texture.pixels.shape[1]
        latitude = ((start + np.arange(rows) + 0.5) / h - 0.5) * np.pi
        centre = 0.5 * (edges[:-1] + edges[1:]) / width
        turn = 2.0 * np.pi * (0.5 - centre)  # atan2(y, x) of each run
        lat, phi = np.meshgrid(latitude, turn, indexing="ij")
        band = np.diff(np.sin(((start + np.arange(rows + 1)) / h - 0.5) * np.pi))
        cell = np.outer(band, 2.0 * np.pi * np.diff(edges) / width)
        world, solid_angle = _seen_in_world(lat.ravel(), phi.ravel(), cell.ravel(), inverse)
        yield world, solid_angle, block.reshape(-1, 3)


@dataclass(frozen=True)
class MapSun:
    """A map's sun made a sun light: its irradiance (3,) facing it, the unit world
    direction toward it, and the angular diameter (radians) of a disc of its solid angle."""

    irradiance: np.ndarray
    toward: np.ndarray
    diameter: float


def split_sun(texture: ImageTexture) -> tuple[ImageTexture, MapSun] | None:
    """A float map's sun (its light above :func:`sun_threshold` within SUN_RADIUS_RAD of
    the centre of the group of bright texels holding the most light, texel by texel) as a
    sun light, and the map with those texels dimmed to that threshold; None without such
    a sun (or for a map with a Location in its mapping, or an 8-bit or sRGB-encoded one)."""
    mapping = np.asarray(texture.mapping, np.float64)
    if mapping[:3, 3].any() or texture.pixels.dtype == np.uint8 or texture.srgb_encoded:
        return None
    linear = mapping[:3, :3]
    threshold = sun_threshold(texture, linear)
    if threshold is None:
        return None
    bright = _sun_texels(texture, linear, threshold)
    if bright is None:
        return None
    found, light, world, solid_angle, toward = bright
    glow = light @ LUMINANCE
    near = np.cos(SUN_RADIUS_RAD)
    excess = dot(world, toward) > near  # around the sun's centre
    found, light, world = found[excess], light[excess], world[excess]
    solid_angle, kept = solid_angle[excess], threshold / glow[excess]
    sun = light * ((1.0 - kept) * solid_angle)[:, None]
    centroid = world.T @ (sun @ LUMINANCE)
    pixels = np.array(texture.pixels, np.float32)
    flat = pixels.reshape(-1, 3)
    flat[found] *= kept[:, None].astype(np.float32)
    half = float(np.arccos(max(1.0 - float(solid_angle.sum()) / (2.0 * np.pi), -1.0)))
    sun_light = MapSun(sun.sum(axis=0), centroid / np.linalg.norm(centroid), 2.0 * half)
    return replace(texture, pixels=pixels), sun_light


def _sun_texels(texture: ImageTexture, linear: np.ndarray, threshold: float):
    """(row-major indices (k,), linear RGB (k, 3), world directions (k, 3), solid angles
    (k,) of the map's texels brighter than ``threshold``, and the unit direction toward
    the centre of the group of them holding the most light: the sun's), None without any
    such texel."""
    found, light = _brighter_than(texture, threshold)
    if found.size == 0:
        return None
    world, solid_angle = _texel_directions(texture, linear, found)
    glow = light @ LUMINANCE
    around = _strongest_group(world, (glow - threshold) * solid_angle, np.cos(SUN_RADIUS_RAD))
    centre = world[around].T @ (glow * solid_angle)[around]
    return found, light, world, solid_angle, centre / np.linalg.norm(centre)


def _strongest_group(world: np.ndarray, power: np.ndarray, near: float) -> np.ndarray:
    """(k,) bool: the bright texels (unit directions ``world``, light above the threshold
    ``power``) within the cosine ``near`` of a seed, for the seed (the texel holding the
    most light not yet grouped, SUN_GROUPS times) whose group holds the most light: a hot
    pixel brighter than the sun but holding less light is not the sun."""
    best, best_power = None, -1.0
    free = np.ones(world.shape[0], bool)
    for _ in range(SUN_GROUPS):
        if not free.any():
            break
        seed = int(np.argmax(np.where(free, power, -np.inf)))
        group = free & (dot(world, world[seed]) > near)
        group[seed] = True
        if power[group].sum() > best_power:
            best, best_power = group, float(power[group].sum())
        free &= ~group
    return best


def sun_threshold(texture: ImageTexture, linear: np.ndarray) -> float | None:
    """The luminance above which a map's texels are its sun: SUN_CONTRAST times the mean
    luminance of the map without its sun (without the texels above SUN_CONTRAST times
    the whole map's mean, which a bright sun would dominate); None for a black map."""
    total = sum(float((light @ LUMINANCE) @ omega) for _, omega, light in _texels(texture, linear))
    if total <= 0.0:
        return None
    found, light = _brighter_than(texture, SUN_CONTRAST * total / (4.0 * np.pi))
    sun = float((light @ LUMINANCE) @ _texel_directions(texture, linear, found)[1])
    return SUN_CONTRAST * max(total - sun, 0.0) / (4.0 * np.pi)


def _brighter_than(texture: ImageTexture, threshold: float) -> tuple[np.ndarray, np.ndarray]:
    """(row-major indices (k,), linear RGB (k, 3)) of the map's texels of luminance above
    ``threshold``, read a block of rows at a time."""
    width = texture.pixels.shape[1]
    found, light = [np.zeros(0, np.int64)], [np.zeros((0, 3))]
    for start, block in image_row_blocks(texture):
        flat = block.reshape(-1, 3)
        bright = np.flatnonzero(flat @ LUMINANCE > threshold)
        found.append(start * width + bright)
        light.append(flat[bright])
    return np.concatenate(found), np.concatenate(light)


def _texel_directions(texture: ImageTexture, linear: np.ndarray, flat: np.ndarray):
    """(world directions (k, 3), solid angles (k,)) of the map's texels at row-major
    indices ``flat``, through the mapping's ``linear`` part as in :func:`_texels`."""
    h, w = texture.pixels.shape[:2]
    row, column = np.divmod(flat, w)
    lat = ((row + 0.5) / h - 0.5) * np.pi
    phi = 2.0 * np.pi * (0.5 - (column + 0.5) / w)
    band = np.sin(((row + 1) / h - 0.5) * np.pi) - np.sin((row / h - 0.5) * np.pi)
    return _seen_in_world(lat, phi, band * (2.0 * np.pi / w), np.linalg.inv(linear))


def _seen_in_world(lat, turn, cell, inverse) -> tuple[np.ndarray, np.ndarray]:
    """(unit world directions (n, 3), solid angles (n,)) of map points at latitude ``lat``
    and atan2(y, x) ``turn`` (n,) whose texels cover ``cell`` (n,) steradians of the map:
    taken back through the mapping's inverse linear part A to A s / |A s|, the solid angle
    times the Jacobian |det A| / |A s|^3."""
    seen = np.stack([np.cos(lat) * np.cos(turn), np.cos(lat) * np.sin(turn), np.sin(lat)], 1)
    world = seen @ inverse.T
    size = np.linalg.norm(world, axis=1)
    return world / size[:, None], cell * abs(np.linalg.det(inverse)) / size**3


def _image_projected(texture: ImageTexture, linear: np.ndarray):
    """:func:`_projected` of an equirectangular map, its sun's excess (above
    :func:`sun_threshold`, within SUN_RADIUS_RAD of the centre of the group of bright
    texels holding the most light, as :func:`split_sun` finds it) taken out into the sun's
    irradiance and direction."""
    threshold = sun_threshold(texture, linear)
    bright = None if threshold is None else _sun_texels(texture, linear, threshold)
    toward = None if bright is None else bright[4]
    has_sun = toward is not None
    near = np.cos(SUN_RADIUS_RAD)
    coefficients, sun_light, centroid = np.zeros((9, 3)), np.zeros(3), np.zeros(3)
    grid = _Grid()
    for world, solid_angle, light in _texels(texture, linear):
        if has_sun:
            glow = light @ LUMINANCE
            excess = (dot(world, toward) > near) & (glow > threshold)
            kept = np.where(excess, threshold / np.where(excess, glow, 1.0), 1.0)
            sun = light * ((1.0 - kept) * solid_angle)[:, None]
            sun_light += sun.sum(axis=0)
            centroid += world.T @ (sun @ LUMINANCE)
            light = light * kept[:, None]
        coefficients += basis(world).T @ (light * solid_angle[:, None])
        grid.add(world, solid_angle, light)
    radiance = grid.radiance(coefficients)
    if not has_sun or not (sun_light > 0.0).any():
        return coefficients, np.zeros(3), None, radiance
    return coefficients, sun_light, centroid / np.linalg.norm(centroid), radiance
