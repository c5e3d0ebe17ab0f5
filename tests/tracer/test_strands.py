"""Hair strands as tubes of triangles (engine.tracer.strands) and the colour of hair fibres
(engine.tracer.hair_color), against closed forms."""

from __future__ import annotations

import numpy as np
import pytest

from engine.tracer.hair_color import hair_absorption, hair_color
from engine.tracer.strands import Strands, _facet_spread, tube_mesh


def _straight(radius: float = 0.1, points: int = 4, length: float = 3.0) -> Strands:
    z = np.linspace(0.0, length, points)
    return Strands(
        points=np.stack([np.zeros(points), np.zeros(points), z], axis=1),
        radii=np.full(points, radius),
        offsets=np.array([0, points]),
    )


def _bent(quarter_turns: float = 1.0, points: int = 9) -> Strands:
    """A strand along an arc of radius 1 in the xz plane."""
    angle = np.linspace(0.0, quarter_turns * np.pi / 2, points)
    centres = np.stack([1.0 - np.cos(angle), np.zeros(points), np.sin(angle)], axis=1)
    return Strands(points=centres, radii=np.full(points, 0.05), offsets=np.array([0, points]))


@pytest.mark.parametrize("sides", [3, 4, 5, 8])
def test_a_tube_has_the_round_strands_perimeter_so_its_mean_width_is_the_diameter(sides):
    """Cauchy: a convex outline's width averaged over all directions is perimeter / pi."""
    tubes = tube_mesh(_straight(radius=0.1), sides=sides, subdivisions=1)
    ring = tubes.vertices[:sides, :2]
    perimeter = np.linalg.norm(ring - np.roll(ring, 1, axis=0), axis=1).sum()
    assert perimeter == pytest.approx(2.0 * np.pi * 0.1, rel=1e-12)
    views = np.linspace(0.0, np.pi, 2000, endpoint=False)
    across = np.stack([np.cos(views), np.sin(views)], axis=1) @ ring.T
    widths = across.max(axis=1) - across.min(axis=1)
    assert widths.mean() == pytest.approx(0.2, rel=1e-3)


def test_odd_sides_look_nearly_as_wide_from_every_side():
    """A polygon of k sides is 1 / cos(pi / 2k) as wide at most as at least for odd k,
    1 / cos(pi / k) for even k: 5 sides vary by 5 %, 4 by 41 %."""

    def spread(sides: int) -> float:
        ring = tube_mesh(_straight(), sides=sides, subdivisions=1).vertices[:sides, :2]
        views = np.linspace(0.0, np.pi, 4000, endpoint=False)
        across = np.stack([np.cos(views), np.sin(views)], axis=1) @ ring.T
        widths = across.max(axis=1) - across.min(axis=1)
        return widths.max() / widths.min()

    assert spread(5) == pytest.approx(1.0 / np.cos(np.pi / 10), rel=1e-4)
    assert spread(4) == pytest.approx(1.0 / np.cos(np.pi / 4), rel=1e-4)


@pytest.mark.parametrize("sides", [3, 5, 8])
def test_a_sides_normals_average_to_the_round_strands_over_its_arc(sides):
    """Across one side, seen straight on, the interpolated normals' mean along the side's
    middle equals the round strand's over the same arc, weighted by its seen width:
    (h + sin h cos h) / (2 sin h) with h = pi / sides."""
    half = np.pi / sides
    spread = _facet_spread(half)
    x = (np.arange(200000) + 0.5) / 200000 * 2.0 - 1.0
    along = np.cos(spread) / np.sqrt(np.cos(spread) ** 2 + (x * np.sin(spread)) ** 2)
    assert along.mean() == pytest.approx(
        (half + np.sin(half) * np.cos(half)) / (2.0 * np.sin(half)), rel=1e-6
    )


def test_corner_normals_point_away_from_the_axis_and_the_winding_faces_out():
    tubes = tube_mesh(_straight(), sides=5, subdivisions=1)
    corners = tubes.vertices[tubes.triangles]
    outward = corners.copy()
    outward[..., 2] = 0.0  # the axis is z
    assert (np.einsum("mcj,mcj->mc", tubes.corner_normals, outward) > 0.0).all()
    np.testing.assert_allclose(np.linalg.norm(tubes.corner_normals, axis=2), 1.0, atol=1e-12)
    face = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    assert (np.einsum("mj,mj->m", face, outward.mean(axis=1)) > 0.0).all()


def test_a_smooth_strand_passes_through_its_points():
    strands = _bent(points=5)
    tubes = tube_mesh(strands, sides=4, subdivisions=3)
    centres = tubes.vertices.reshape(-1, 4, 3).mean(axis=1)
    gaps = np.linalg.norm(strands.points[:, None] - centres[None], axis=2).min(axis=1)
    np.testing.assert_allclose(gaps, 0.0, atol=1e-12)


def test_a_smooth_strand_follows_its_arc_between_the_points():
    """Catmull-Rom through 9 points of a quarter circle stays within 1e-4 of the circle
    between its inner points, 3e-3 in the end intervals (beyond the ends the end points
    repeat, as in Cycles)."""
    tubes = tube_mesh(_bent(points=9), sides=4, subdivisions=4)
    centres = tubes.vertices.reshape(-1, 4, 3).mean(axis=1)
    off_circle = np.abs(np.hypot(centres[:, 0] - 1.0, centres[:, 2]) - 1.0)
    assert off_circle[4:-4].max() < 1e-4
    assert off_circle.max() < 3e-3


@pytest.mark.parametrize(
    ("points", "most", "rings"), [(5, 8, 11), (3, 8, 7), (3, 2, 5), (9, 8, 15)]
)
def test_intervals_are_cut_into_pieces_that_bend_at_most_ten_degrees(points, most, rings):
    """A quarter circle through ``points`` points: an inner interval turns 90 / (points - 1)
    degrees between its ends' tangents, an end interval half that (its end point, repeated
    beyond the end, makes its outer tangent the chord); each is cut into ceil(turn / 10) pieces, at most
    ``most``. 5 points: 2 + 3 + 3 + 2 pieces and the end ring; a straight strand is not
    cut at all."""
    tubes = tube_mesh(_bent(points=points), sides=3, subdivisions=most)
    assert len(tubes.vertices) == rings * 3
    straight = tube_mesh(_straight(points=6), sides=3, subdivisions=most)
    assert len(straight.vertices) == 6 * 3


def test_a_poly_strand_stays_straight_between_its_points():
    points = np.array([[0.0, 0, 0], [0, 0, 1], [1, 0, 1]])
    strands = Strands(points=points, radii=np.full(3, 0.01), offsets=np.array([0, 3]), smooth=False)
    tubes = tube_mesh(strands, sides=3, subdivisions=4)
    centres = tubes.vertices.reshape(-1, 3, 3).mean(axis=1)
    np.testing.assert_allclose(centres, points, atol=1e-12)  # no cuts between the points


def test_a_bent_strands_rings_do_not_twist():
    """Parallel transport along a strand in the xz plane: a ring's spokes keep their share
    of the plane's normal (y), turning only about it, as the tangent does."""
    sides = 5
    tubes = tube_mesh(_bent(quarter_turns=2.0, points=9), sides=sides, subdivisions=3)
    rings = tubes.vertices.reshape(-1, sides, 3)
    spokes = rings - rings.mean(axis=1, keepdims=True)
    spokes /= np.linalg.norm(spokes, axis=2, keepdims=True)
    np.testing.assert_allclose(spokes[..., 1], spokes[:1, :, 1].repeat(len(rings), 0), atol=1e-9)
    assert np.abs(spokes[0, :, 1]).max() > 0.5  # the spokes do reach out of the plane


def test_a_closed_tip_makes_no_degenerate_triangles():
    strands = _straight()
    strands = Strands(strands.points, np.array([0.1, 0.07, 0.03, 0.0]), strands.offsets)
    tubes = tube_mesh(strands, sides=5, subdivisions=2)
    corners = tubes.vertices[tubes.triangles]
    area = np.linalg.norm(
        np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]), axis=1
    )
    assert area.min() > 1e-6
    assert len(tubes.triangles) == 5 * 2 * 3 - 5  # 4 rings (straight: no cuts), tip a point


def test_intercept_runs_from_root_to_tip_and_length_is_the_strands():
    tubes = tube_mesh(_straight(length=3.0), sides=3, subdivisions=2)
    assert tubes.intercept.min() == 0.0 and tubes.intercept.max() == pytest.approx(1.0)
    heights = tubes.vertices[tubes.triangles][..., 2]
    np.testing.assert_allclose(tubes.intercept, heights / 3.0, atol=1e-6)
    assert tubes.lengths.tolist() == pytest.approx([3.0])
    np.testing.assert_allclose(tubes.thickness, 0.2, rtol=1e-6)


def test_curves_of_one_point_are_dropped_and_keep_their_neighbours_numbers():
    points = np.array([[0.0, 0, 0], [5, 0, 0], [5, 0, 1], [9, 0, 0]])
    strands = Strands(points=points, radii=np.full(4, 0.1), offsets=np.array([0, 1, 3, 4]))
    tubes = tube_mesh(strands, sides=3, subdivisions=1)
    assert set(tubes.strand.tolist()) == {1}
    assert tubes.lengths.tolist() == pytest.approx([0.0, 1.0, 0.0])
    empty = tube_mesh(Strands(np.zeros((0, 3)), np.zeros(0), np.array([0])), 3, 2)
    assert empty.triangles.shape == (0, 3)


def test_direct_coloring_absorption_gives_its_colour_back():
    """Cycles' Direct Coloring: sigma = (ln c / f(beta))^2; hair_color inverts it."""
    color = np.array([0.6, 0.3, 0.05])
    for radial in (0.1, 0.3, 0.9):
        x = radial
        f = 5.969 - 0.215 * x + 2.532 * x**2 - 10.73 * x**3 + 5.574 * x**4 + 0.245 * x**5
        sigma = (np.log(color) / f) ** 2
        np.testing.assert_allclose(hair_color(sigma, radial), color, rtol=1e-12)


def test_melanin_darkens_hair_and_redness_makes_it_red():
    white = np.ones(3)
    np.testing.assert_allclose(hair_color(hair_absorption(0.0, 0.0, white, 0.3), 0.3), 1.0)
    light, dark = (hair_color(hair_absorption(m, 0.0, white, 0.3), 0.3) for m in (0.2, 0.8))
    assert (dark < light).all()
    red = hair_color(hair_absorption(0.5, 1.0, white, 0.3), 0.3)
    assert red[0] > red[1] > red[2]
    eumelanin = 0.5 * -np.log(1.0 - 0.5) * 2.0 * np.array([0.506, 0.841, 1.653])
    np.testing.assert_allclose(hair_absorption(0.5, 0.0, white, 0.3), eumelanin, rtol=1e-12)


def test_strands_with_a_broken_point_or_no_length_are_left_out():
    points = np.array(
        [
            [0.0, 0, 0],
            [0, 0, 1],
            [1, 0, 0],
            [1, 0, np.nan],
            [2, 0, 0],
            [2, 0, 0],
            [3, 0, 0],
            [3, 0, 1],
        ]
    )
    strands = Strands(points=points, radii=np.full(8, 0.1), offsets=np.array([0, 2, 4, 6, 8]))
    tubes = tube_mesh(strands, sides=3, subdivisions=2)
    assert set(tubes.strand.tolist()) == {0, 3}
    assert np.isfinite(tubes.vertices).all()
    assert tubes.lengths.tolist() == pytest.approx([1.0, 0.0, 0.0, 1.0])


def test_intercept_is_measured_along_the_lines_between_the_points():
    """As Cycles' Hair Info: a strand of a 3 m and a 1 m leg is at 3/4 of its length at the
    bend, whatever the spline does between."""
    points = np.array([[0.0, 0, 0], [0, 0, 3], [1, 0, 3]])
    strands = Strands(points=points, radii=np.full(3, 0.05), offsets=np.array([0, 3]))
    tubes = tube_mesh(strands, sides=3, subdivisions=8)
    rings = tubes.vertices.reshape(-1, 3, 3).mean(axis=1)
    bend = np.flatnonzero(np.linalg.norm(rings - points[1], axis=1) < 1e-12)[0]
    at_bend = tubes.intercept[tubes.triangles // 3 == bend]
    np.testing.assert_allclose(at_bend, 0.75, rtol=1e-6)
    assert tubes.lengths.tolist() == pytest.approx([4.0])
