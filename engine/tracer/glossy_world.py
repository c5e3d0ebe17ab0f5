"""The world's light prefiltered by glossy lobes, for the ambient term of rough highlights.

The world's radiance is averaged onto an equal-angle grid of GRID_ROWS x GRID_COLUMNS
cells (5.6 degrees) and convolved, cell by cell, with normalised lobes
(s + 1) / (2 pi) cos^s of spreads s = 1, 2, 4, ..., 2^(LOBE_LEVELS - 1) (the last about 7
degrees wide). A lobe about a direction then reads the table bilinearly over the grid and
linearly in log2 s between levels. Nine spherical harmonics cannot hold such a lobe: over a
step between a bright sky and a dark ground they ring, and a lobe facing the ground reads
none of its light (engine.tracer.irradiance keeps them for the cosine lobe of the diffuse
part). Directions are in world space, +Z up; the grid's columns run with atan2(y, x).
"""

from __future__ import annotations

import numpy as np

GRID_ROWS, GRID_COLUMNS = 32, 64
LOBE_LEVELS = 7  # spreads 1 .. 64
MAX_SPREAD = 2.0 ** (LOBE_LEVELS - 1)


def grid_directions() -> tuple[np.ndarray, np.ndarray]:
    """(unit directions (rows * columns, 3) of the cells' centres, their solid angles),
    row-major from the lowest row (latitude -90 degrees) up."""
    edges = (np.arange(GRID_ROWS + 1) / GRID_ROWS - 0.5) * np.pi
    latitude = 0.5 * (edges[:-1] + edges[1:])
    turn = (np.arange(GRID_COLUMNS) + 0.5) / GRID_COLUMNS * 2.0 * np.pi - np.pi
    lat, lon = np.meshgrid(latitude, turn, indexing="ij")
    directions = np.stack(
        [np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)], axis=-1
    ).reshape(-1, 3)
    band = np.diff(np.sin(edges)) * (2.0 * np.pi / GRID_COLUMNS)
    return directions, np.repeat(band, GRID_COLUMNS)


def grid_cells(directions: np.ndarray) -> np.ndarray:
    """(n,) the row-major cell of the grid each unit direction (n, 3) falls in."""
    z = np.clip(directions[:, 2], -1.0, 1.0)
    row = np.clip(((np.arcsin(z) / np.pi + 0.5) * GRID_ROWS).astype(np.int64), 0, GRID_ROWS - 1)
    turn = np.arctan2(directions[:, 1], directions[:, 0])
    column = ((turn + np.pi) / (2.0 * np.pi) * GRID_COLUMNS).astype(np.int64) % GRID_COLUMNS
    return row * GRID_COLUMNS + column


def prefiltered(radiance: np.ndarray, mean: np.ndarray) -> np.ndarray:
    """(LOBE_LEVELS, rows, columns, 3) the light of lobes cos^s about each cell's centre
    over the world's ``mean`` (3,), from the cells' mean ``radiance`` (rows * columns, 3).
    Each lobe's weights are summed over the grid and divided out, so a uniform world reads
    exactly 1; a channel of mean 0 reads 1 (it has no light to shape)."""
    directions, solid_angle = grid_directions()
    cosine = np.maximum(directions @ directions.T, 0.0).astype(np.float32)
    weighted = (radiance * solid_angle[:, None]).astype(np.float32)
    dark = mean <= 0.0
    scale = np.where(dark, 1.0, mean)
    levels = np.empty((LOBE_LEVELS, GRID_ROWS * GRID_COLUMNS, 3))
    lobe = cosine
    area = solid_angle.astype(np.float32)
    for level in range(LOBE_LEVELS):  # cos^1, cos^2, cos^4, ... by squaring
        if level:
            lobe = lobe * lobe
        total = lobe @ area
        levels[level] = (lobe @ weighted) / total[:, None] / scale
    levels[..., dark] = 1.0
    return levels.reshape(LOBE_LEVELS, GRID_ROWS, GRID_COLUMNS, 3)


def lobe_light(table: np.ndarray, directions: np.ndarray, spread: np.ndarray) -> np.ndarray:
    """(n, 3) what lobes of ``spread`` s (n,) about unit ``directions`` (n, 3) read of a
    :func:`prefiltered` table: bilinear between cell centres (columns wrap around, rows
    clamp at the poles), linear in log2 s between levels (s clamped to [1, MAX_SPREAD])."""
    z = np.clip(directions[:, 2], -1.0, 1.0)
    y = (np.arcsin(z) / np.pi + 0.5) * GRID_ROWS - 0.5
    turn = np.arctan2(directions[:, 1], directions[:, 0])
    x = (turn + np.pi) / (2.0 * np.pi) * GRID_COLUMNS - 0.5
    level = np.log2(np.clip(np.asarray(spread, np.float64), 1.0, MAX_SPREAD))
    y = np.clip(y, 0.0, GRID_ROWS - 1.0)
    row0 = np.minimum(np.floor(y).astype(np.int64), GRID_ROWS - 2)
    column0 = np.floor(x).astype(np.int64)
    level0 = np.minimum(np.floor(level).astype(np.int64), LOBE_LEVELS - 2)
    fy, fx, fl = y - row0, x - column0, level - level0
    out = np.zeros((directions.shape[0], 3))
    for dl, wl in ((0, 1.0 - fl), (1, fl)):
        for dy, wy in ((0, 1.0 - fy), (1, fy)):
            for dx, wx in ((0, 1.0 - fx), (1, fx)):
                weight = (wl * wy * wx)[:, None]
                out += weight * table[level0 + dl, row0 + dy, (column0 + dx) % GRID_COLUMNS]
    return out
