"""The world's ambient light by the surface's normal, from nine spherical harmonics.

A world that varies with direction (an environment map, a sky, a graph read along the
view) lights a surface facing n with the irradiance E(n) of the hemisphere around n.
Ramamoorthi and Hanrahan ("An Efficient Representation for Irradiance Environment Maps",
SIGGRAPH 2001) showed that E is nearly all in the first nine real spherical harmonics of
the radiance L (bands l <= 2, within about 1 % for natural lighting):

    E(n) = sum_lm A_l L_lm Y_lm(n),   A_0 = pi, A_1 = 2 pi / 3, A_2 = pi / 4.

The ambient term's Ia then follows the normal, E(n) / pi: the world's mean radiance under
a uniform world, more under a bright sky facing up, less facing a dark ground. It still
ignores occlusion (the classic ambient term). :func:`ambient_coefficients` gives the nine
coefficients of Ia(n) over the world's mean radiance per channel, so the tracer multiplies
its ambient terms by :func:`ambient_ratio` at each hit. Directions are world space.
"""

from __future__ import annotations

import numpy as np

from .textures import ImageTexture, Texture, environment, image_column_blocks

# Band factors A_l / pi of the nine harmonics (l = 0, 1, 1, 1, 2, 2, 2, 2, 2)
BAND_FACTORS = np.array([1.0, 2 / 3, 2 / 3, 2 / 3, 0.25, 0.25, 0.25, 0.25, 0.25])
Y00 = 0.5 / np.sqrt(np.pi)
LATTICE_POINTS = 16384  # directions a sky or a graph is projected from
MAX_COLUMNS = 256  # an image's rows are averaged down to this many columns first (1.4 degrees)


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


def ambient_coefficients(texture: Texture) -> np.ndarray:
    """(9, 3) the coefficients whose harmonics give Ia(n) over the mean radiance of the
    world ``texture`` (see :func:`engine.tracer.textures.environment`) per channel; a
    channel without light gets the constant 1."""
    radiance = _radiance_coefficients(texture)
    mean = radiance[0] * Y00
    dark = mean <= 0.0
    coefficients = BAND_FACTORS[:, None] * radiance / np.where(dark, 1.0, mean)
    coefficients[:, dark] = 0.0
    coefficients[0, dark] = 1.0 / Y00
    return coefficients


def ambient_ratio(coefficients: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """(n, 3) Ia(n) over the world's mean radiance at unit ``normals`` (n, 3), never
    negative (the band limit rings below zero behind a small bright source). Summed term
    by term, so a point's value does not depend on the batch it is shaded in."""
    harmonics = basis(normals)
    ratio = harmonics[:, :1] * coefficients[0]
    for k in range(1, 9):
        ratio += harmonics[:, k : k + 1] * coefficients[k]
    return np.maximum(ratio, 0.0)


def _radiance_coefficients(texture: Texture) -> np.ndarray:
    """(9, 3) L_lm of the world's radiance: an equirectangular map's texels weighted by
    their solid angle, other worlds by an even lattice of directions."""
    if isinstance(texture, ImageTexture):
        return _image_coefficients(texture)
    i = np.arange(LATTICE_POINTS) + 0.5
    z = 1.0 - 2.0 * i / LATTICE_POINTS
    angle = np.pi * (3.0 - np.sqrt(5.0)) * i
    ring = np.sqrt(1.0 - z * z)
    directions = np.stack([ring * np.cos(angle), ring * np.sin(angle), z], axis=1)
    radiance = environment(texture, directions)
    return basis(directions).T @ radiance * (4.0 * np.pi / LATTICE_POINTS)


def _image_coefficients(texture: ImageTexture) -> np.ndarray:
    """(9, 3) L_lm of an equirectangular map through its mapping, a block of rows at a
    time: each row averaged down to at most MAX_COLUMNS columns (texels of a row share
    their solid angle), each texel's centre taken back to the world direction reading it."""
    h = texture.pixels.shape[0]
    linear = np.asarray(texture.mapping, np.float64)[:3, :3]
    coefficients = np.zeros((9, 3))
    for start, block in image_column_blocks(texture, MAX_COLUMNS):  # row 0 at the bottom
        rows, w = block.shape[:2]
        latitude = ((start + np.arange(rows) + 0.5) / h - 0.5) * np.pi
        turn = 2.0 * np.pi * (0.5 - (np.arange(w) + 0.5) / w)  # atan2(y, x) of each column
        lat, phi = np.meshgrid(latitude, turn, indexing="ij")
        seen = np.stack(
            [np.cos(lat) * np.cos(phi), np.cos(lat) * np.sin(phi), np.sin(lat)], axis=-1
        ).reshape(-1, 3)
        world = _unit(np.linalg.solve(linear, seen.T).T)
        edges = ((start + np.arange(rows + 1)) / h - 0.5) * np.pi  # the rows' bands, exactly
        band = (2.0 * np.pi / w) * np.diff(np.sin(edges))
        solid_angle = np.repeat(band, w)
        coefficients += basis(world).T @ (block.reshape(-1, 3) * solid_angle[:, None])
    return coefficients


def _unit(v: np.ndarray) -> np.ndarray:
    size = np.linalg.norm(v, axis=1, keepdims=True)
    return v / np.where(size > 0.0, size, 1.0)
