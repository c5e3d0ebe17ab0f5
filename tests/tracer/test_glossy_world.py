"""The world's light prefiltered by glossy lobes (engine.tracer.glossy_world) and the
ambient term of rough highlights that reads it, against closed forms: under L = 1 + z a
normalised lobe cos^s about d gathers 1 + (s + 1) / (s + 2) d_z (only band 1 is there)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scenes

from engine.tracer.glossy_world import (
    GRID_COLUMNS,
    GRID_ROWS,
    grid_directions,
    lobe_light,
    prefiltered,
)
from engine.tracer.irradiance import lobe_ratio
from engine.tracer.lobes import lobe_width

DIRECTIONS = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0], [0.6, 0.0, 0.8], [0.0, -1.0, 0.0]])


def _rising_table() -> np.ndarray:
    directions, _ = grid_directions()
    return prefiltered(1.0 + directions[:, 2:3] * np.ones(3), np.ones(3))


def test_a_uniform_world_reads_one_for_every_lobe():
    table = prefiltered(np.full((GRID_ROWS * GRID_COLUMNS, 3), 0.3), np.full(3, 0.3))
    for spread in (1.0, 3.0, 64.0):
        read = lobe_light(table, DIRECTIONS, np.full(4, spread))
        np.testing.assert_allclose(read, 1.0, rtol=1e-6)


@pytest.mark.parametrize("spread", [1.0, 4.0, 16.0, 64.0])
def test_a_lobe_under_a_rising_world_gathers_the_closed_form(spread):
    """On the levels themselves, within the grid's quadrature (5.6 degree cells)."""
    read = lobe_light(_rising_table(), DIRECTIONS, np.full(4, spread))
    expected = 1.0 + (spread + 1.0) / (spread + 2.0) * DIRECTIONS[:, 2]
    np.testing.assert_allclose(read, expected[:, None] * np.ones(3), atol=0.01)


def test_between_levels_a_lobe_reads_the_log_interpolated_light():
    """Spread 3 lies between levels 2 and 4: (s + 1) / (s + 2) = 0.8 is read as 0.799."""
    read = lobe_light(_rising_table(), DIRECTIONS[:1], np.array([3.0]))
    assert read[0, 0] == pytest.approx(1.8, abs=0.01)


def test_the_table_wraps_around_the_seam_and_holds_at_the_poles():
    """Directions either side of atan2 = +-pi read alike; straight up and down too."""
    table = _rising_table()
    seam = np.array([[-1.0, 1e-9, 0.3], [-1.0, -1e-9, 0.3]])
    seam /= np.linalg.norm(seam, axis=1, keepdims=True)
    a, b = lobe_light(table, seam, np.full(2, 16.0))
    np.testing.assert_allclose(a, b, rtol=1e-6)
    assert np.isfinite(lobe_light(table, DIRECTIONS[:2], np.full(2, 64.0))).all()


def test_a_lobe_facing_the_ground_reads_its_light_where_harmonics_ring_below_zero():
    """A world of 1 above the horizon and 0.1 below (mean 0.55): a lobe of spread 64 facing
    straight down gathers the ground, 0.1 / 0.55, where nine harmonics read 0."""
    directions, _ = grid_directions()
    world = np.where(directions[:, 2:3] > 0.0, 1.0, 0.1) * np.ones(3)
    table = prefiltered(world, np.full(3, 0.55))
    down = lobe_light(table, DIRECTIONS[1:2], np.array([64.0]))
    assert down[0, 0] == pytest.approx(0.1 / 0.55, rel=0.02)


def test_a_rough_metal_takes_the_world_light_of_its_lobe_not_of_its_normal():
    """A floor whose ambient is all a rough lobe's (Ka = Ka_glossy = 0.5, Kd 0, exponent
    e) seen 70 degrees off its normal under the 1 + z map: its lobe is about the dominant direction D between N and the
    mirror direction R for GGX alpha a = sqrt(2 / (e + 2)), D = N + (R - N)(1 - a)
    (sqrt(1 - a) + a) normalised, of spread s = 1 + e / 4: 0.5 (1 + (s + 1) / (s + 2) D_z),
    not the normal's 0.5 (1 + 2/3)."""
    e = 30.0
    world = scenes.rising_world()
    metal = {
        "kd": scenes.BLACK,
        "ka": (0.5,) * 3,
        "ka_glossy": (0.5,) * 3,
        "ka_glossy_shininess": e,
        "shininess": 5000.0,  # a mix's highlight, led by a sharp lobe: not what is read
    }
    view = math.radians(70.0)
    eye = (0.0, -7.0 * math.sin(view), 7.0 * math.cos(view))
    camera = scenes.ortho_camera(scenes.look_at(eye, (0.0, 0.0, 0.0)), 1.0)
    sc = scenes.scene(
        camera, scenes.materials(metal), [scenes.grid_plane(-5, -5, 5, 5)], world=world
    )
    image, _ = scenes.render(sc, scenes.settings(4, 4))
    alpha = float(lobe_width(e))
    normal, mirror = np.array([0.0, 0.0, 1.0]), np.array([0.0, math.sin(view), math.cos(view)])
    d = normal + (mirror - normal) * (1.0 - alpha) * (math.sqrt(1.0 - alpha) + alpha)
    d /= np.linalg.norm(d)
    s = 1.0 + e / 4.0
    expected = 0.5 * (1.0 + (s + 1.0) / (s + 2.0) * d[2])
    np.testing.assert_allclose(image.rgba[..., :3], expected, rtol=0.01)
    lobe = lobe_ratio(world.ambient_by_normal, d[None], np.array([s]))[0, 0]
    assert lobe == pytest.approx(expected / 0.5, rel=0.01)
    assert abs(expected - 0.5 * (1.0 + 2.0 / 3.0)) > 0.03  # not the normal's
