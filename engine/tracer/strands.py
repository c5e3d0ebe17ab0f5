"""Hair curves as thin tubes of triangles (object space, metres).

A strand is a chain of control points, each with a radius. Cycles renders it as a round
curve through its points (Catmull-Rom; straight segments for poly curves). Here each
interval between two points is cut into pieces along that spline, as many as it takes for
none to bend more than 10 degrees, at most ``subdivisions``; a ring of ``sides`` vertices
is put around the curve at every cut. Consecutive rings are
joined by quads (two triangles each), and the corner normals point away from the curve's
axis, so the tube shades as a round strand. The rings' frames are carried along each strand
by parallel transport, so the tube does not twist. The rings' circumradius is stretched so
that the polygon's perimeter equals the circle's. A convex shape's mean width over all
views is its perimeter / pi, so the tube covers as much of the image as the round strand,
on average over views and lights.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import vec

TANGENT_FLOOR = 1e-12  # a spline tangent shorter than this (metres) has no direction
# an interval of a smooth strand is cut into pieces that each bend at most this much
PIECE_BEND_RAD = np.radians(10.0)


@dataclass(frozen=True)
class Strands:
    """Hair curves in object space (metres)."""

    points: np.ndarray  # (n, 3) float64 control points, curve after curve
    radii: np.ndarray  # (n,) float64 radius at each point (metres)
    offsets: np.ndarray  # (c + 1,) int64 first point of each curve, then n
    smooth: bool = True  # Catmull-Rom through the points; False: straight segments
    root_uvs: np.ndarray | None = None  # (c, 2) float32 UV of each strand's root on its surface


@dataclass(frozen=True)
class Tubes:
    """The triangles of a set of strands."""

    vertices: np.ndarray  # (v, 3) float64 object space
    triangles: np.ndarray  # (m, 3) int32
    corner_normals: np.ndarray  # (m, 3, 3) float64 unit normals away from the axis
    strand: np.ndarray  # (m,) int32 the curve (index into Strands.offsets) of each triangle
    intercept: np.ndarray  # (m, 3) float32 fraction of the strand's length at each corner
    thickness: np.ndarray  # (m, 3) float32 the round strand's diameter at each corner
    lengths: np.ndarray  # (c,) float64 each strand's length, point to point (0: dropped)


def _cuts(strands: Strands, subdivisions: int, p0, p1, p2, p3) -> np.ndarray:
    """Pieces per interval (k,): enough that none bends more than PIECE_BEND_RAD between its
    ends' spline tangents, at most ``subdivisions``; one for straight segments."""
    if not strands.smooth:
        return np.ones(len(p1), np.int64)
    start, end = 0.5 * (p2 - p0), 0.5 * (p3 - p1)  # Catmull-Rom's tangents at t = 0, 1
    cosine = vec.dot(vec.normalize(start), vec.normalize(end))
    bend = np.arccos(np.clip(cosine, -1.0, 1.0))
    return np.clip(np.ceil(bend / PIECE_BEND_RAD), 1, subdivisions).astype(np.int64)


def _kept_curves(strands: Strands) -> np.ndarray:
    """Indices of the curves that make tubes: two or more points, all finite, not all at
    one place."""
    counts = np.diff(strands.offsets)
    curve_of_point = np.repeat(np.arange(len(counts)), counts)
    finite = np.isfinite(strands.points).all(axis=1) & np.isfinite(strands.radii)
    broken = np.bincount(curve_of_point[~finite], minlength=len(counts)) > 0
    steps = np.zeros(len(strands.points))
    with np.errstate(invalid="ignore"):
        steps[1:] = vec.length(np.diff(strands.points, axis=0))
    steps[strands.offsets[:-1][counts > 0]] = 0.0  # no step into a curve's first point
    moving = np.bincount(curve_of_point, weights=np.nan_to_num(steps), minlength=len(counts)) > 0
    return np.flatnonzero((counts >= 2) & ~broken & moving)


def _spline(strands: Strands, subdivisions: int):
    """Samples along every kept curve (_kept_curves): (positions (s, 3), tangents (s, 3),
    radii (s,), fraction of the curve's length (s,), first sample of each kept curve
    (k + 1,), kept curves' indices (k,), kept curves' lengths (k,)). Lengths are measured,
    as Cycles' Hair Info measures them, along the straight lines between the points."""
    counts = np.diff(strands.offsets)
    kept = _kept_curves(strands)
    first, count = strands.offsets[:-1][kept], counts[kept]
    pts, radii = strands.points, strands.radii
    # the intervals between consecutive points of the kept curves, and their neighbours
    interval_curve = np.repeat(np.arange(len(kept)), count - 1)
    interval_offsets = np.concatenate(([0], np.cumsum(count - 1)))
    start = (
        first[interval_curve]
        + np.arange(interval_offsets[-1])
        - interval_offsets[:-1][interval_curve]
    )
    last = (first + count - 1)[interval_curve]
    p1, p2 = pts[start], pts[start + 1]
    # beyond a curve's ends its end point repeats (as in Cycles' curve segments)
    p0 = np.where((start > first[interval_curve])[:, None], pts[np.maximum(start - 1, 0)], p1)
    p3 = np.where((start + 2 <= last)[:, None], pts[np.minimum(start + 2, len(pts) - 1)], p2)
    chord = vec.length(p2 - p1)
    chord_before = np.cumsum(chord) - chord  # along all intervals, then per curve below
    chord_before -= chord_before[interval_offsets[:-1]][interval_curve]
    lengths = np.bincount(interval_curve, weights=chord, minlength=len(kept))
    cuts = _cuts(strands, subdivisions, p0, p1, p2, p3)
    # samples: each interval's cuts at t = j / cuts, then each curve's end (t = 1)
    per_curve = np.bincount(interval_curve, weights=cuts, minlength=len(kept)).astype(np.int64) + 1
    sample_offsets = np.concatenate(([0], np.cumsum(per_curve)))
    cut_interval = np.repeat(np.arange(len(cuts)), cuts)
    cut_offsets = np.concatenate(([0], np.cumsum(cuts)))
    at = np.arange(cut_offsets[-1]) + interval_curve[cut_interval]  # past earlier curves' ends
    interval = np.empty(sample_offsets[-1], np.int64)
    t = np.empty(sample_offsets[-1])
    interval[at] = cut_interval
    t[at] = (np.arange(cut_offsets[-1]) - cut_offsets[:-1][cut_interval]) / cuts[cut_interval]
    interval[sample_offsets[1:] - 1] = interval_offsets[1:] - 1
    t[sample_offsets[1:] - 1] = 1.0
    t = t[:, None]
    p0, p1, p2, p3 = p0[interval], p1[interval], p2[interval], p3[interval]
    if strands.smooth:
        # uniform Catmull-Rom: q(t) = 1/2 [2 p1 + (p2 - p0) t + (2 p0 - 5 p1 + 4 p2 - p3) t^2
        #                                  + (3 p1 - p0 - 3 p2 + p3) t^3]
        b, c, d = p2 - p0, 2 * p0 - 5 * p1 + 4 * p2 - p3, 3 * p1 - p0 - 3 * p2 + p3
        positions = p1 + 0.5 * t * (b + t * (c + t * d))
        tangents = 0.5 * (b + t * (2 * c + 3 * t * d))
    else:
        positions = p1 + t * (p2 - p1)
        tangents = np.where(t > 0.5, p3 - p1, p2 - p0)  # at a joint: across both segments
    short = vec.length(tangents) < TANGENT_FLOOR
    tangents[short] = (p2 - p1)[short]
    point = start[interval]
    radius = radii[point] + t[:, 0] * (radii[point + 1] - radii[point])
    curve = np.repeat(np.arange(len(kept)), per_curve)
    fraction = (chord_before[interval] + t[:, 0] * chord[interval]) / lengths[curve]
    return positions, vec.normalize(tangents), radius, fraction, sample_offsets, kept, lengths


def _transported_frames(tangents: np.ndarray, sample_offsets: np.ndarray) -> np.ndarray:
    """Unit normals ``u`` perpendicular to the tangents, carried from sample to sample along
    each curve by parallel transport (projection onto the next sample's normal plane).

    The loop runs over a curve's sample index, each step vectorized over every curve."""
    normals = vec.orthonormal_basis(tangents)[0]
    starts, counts = sample_offsets[:-1], np.diff(sample_offsets)
    for step in range(1, int(counts.max(initial=0))):
        here = starts[counts > step] + step
        carried = (
            normals[here - 1] - tangents[here] * vec.dot(normals[here - 1], tangents[here])[:, None]
        )
        length = vec.length(carried)
        kept = length > 1e-6
        normals[here[kept]] = carried[kept] / length[kept, None]
    return normals


def _facet_spread(half: float) -> float:
    """The angle from a side's middle to the normals at its two edges, so that the normals
    interpolated across the flat side average to what the round strand shows over the same
    arc (+-``half`` about the side's middle).

    Across the side, at x in [-1, 1], the normal is normalize(cos s f + x sin s t); its
    mean along f is asinh(tan s) / tan s. Over the arc, the round strand's normals seen
    through the side's width average to (half + sin half cos half) / (2 sin half) along f.
    Equal means give equal diffuse light wherever the side is lit whole. With s = half the
    interpolation would spend too much of the side's width on steep normals: 3 sides
    would shade 19 % darker than the round strand."""
    target = (half + np.sin(half) * np.cos(half)) / (2.0 * np.sin(half))
    low, high = 0.0, half
    for _ in range(60):  # asinh(tan s) / tan s falls from 1 as s grows
        middle = 0.5 * (low + high)
        slope = np.tan(middle)
        low, high = (middle, high) if np.arcsinh(slope) / slope > target else (low, middle)
    return 0.5 * (low + high)


def tube_mesh(strands: Strands, sides: int = 5, subdivisions: int = 4) -> Tubes:
    """Triangles around every strand of two or more points; ``sides`` >= 3 vertices per ring,
    at most ``subdivisions`` >= 1 pieces per interval of a smooth curve."""
    positions, tangents, radius, fraction, sample_offsets, kept, kept_lengths = _spline(
        strands, subdivisions
    )
    u = _transported_frames(tangents, sample_offsets)
    w = vec.cross(tangents, u)

    def about_axis(angle: np.ndarray) -> np.ndarray:  # (s, len(angle), 3) unit, anticlockwise
        return (
            np.cos(angle)[None, :, None] * u[:, None, :]
            + np.sin(angle)[None, :, None] * w[:, None, :]
        )

    half = np.pi / sides  # half the angle a side spans about the axis
    corner = 2.0 * half * np.arange(sides)
    stretch = half / np.sin(half)  # polygon perimeter = circle's
    vertices = positions[:, None, :] + (stretch * radius)[:, None, None] * about_axis(corner)
    spread = _facet_spread(half)
    before, after = about_axis(corner + half - spread), about_axis(corner + half + spread)
    joined = np.ones(len(positions), bool)  # sample s joins s + 1 (same curve)
    joined[sample_offsets[1:] - 1] = False
    ring = np.flatnonzero(joined[:-1]) if len(positions) else np.zeros(0, np.int64)
    k = np.arange(sides)
    a = ring[:, None] * sides + k[None, :]
    b = ring[:, None] * sides + (k[None, :] + 1) % sides
    c, d = b + sides, a + sides
    lower = np.broadcast_to((radius[ring] > 0.0)[:, None], a.shape)  # (a, b, c) spans ring s
    upper = np.broadcast_to((radius[ring + 1] > 0.0)[:, None], a.shape)  # (a, c, d) ring s + 1
    triangles = np.concatenate(
        (np.stack((a, b, c), axis=-1)[lower], np.stack((a, c, d), axis=-1)[upper])
    ).astype(np.int32)
    sample_of_vertex = np.repeat(np.arange(len(positions)), sides)
    lengths = np.zeros(len(strands.offsets) - 1)
    lengths[kept] = kept_lengths
    strand_of_sample = np.repeat(kept, np.diff(sample_offsets))
    low, high = before.reshape(-1, 3), after.reshape(-1, 3)  # side k of ring s is row a
    normals = np.concatenate(
        (
            np.stack((low[a], high[a], high[d]), axis=-2)[lower],
            np.stack((low[a], high[d], low[d]), axis=-2)[upper],
        )
    )
    return Tubes(
        vertices=vertices.reshape(-1, 3),
        triangles=triangles,
        corner_normals=normals,
        strand=strand_of_sample[sample_of_vertex[triangles[:, 0]]].astype(np.int32),
        intercept=fraction[sample_of_vertex[triangles]].astype(np.float32),
        thickness=(2.0 * radius[sample_of_vertex[triangles]]).astype(np.float32),
        lengths=lengths,
    )
