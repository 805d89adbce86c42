"""Bezier smoothing of the route's bypasses (the paper's section 3.3, equations 4-6).

The paper fits an N-degree Bezier curve to the bypass points. One curve of
high degree through a long sequence strays far from its points (it keeps
only to their convex hull) and is costly to evaluate stably, so the
sequence is smoothed *piecewise*: every corner of the bypass polyline, and
the two corners where it leaves and rejoins the straight track, is
replaced by a quadratic Bernstein-Bezier curve (degree 2 of equation 4)
with control points ``A, V, B``: ``V`` the corner, ``A`` and ``B`` on its two
legs at the same distance ``c`` from it, never more than half a leg, so
neighbouring curves meet end to end with the same tangent (continuous
heading). Curves are evaluated by de Casteljau's algorithm.

The cut ``c`` is chosen so that the curve's tightest radius, at its apex,
``c cos^2(theta/2) / sin(theta/2)`` for a turn of ``theta``, is the turning
radius asked for (``--turn-radius``, else the vehicle's). A curve whose
points would leave the free cells of the planner's grid (closer than the
safety distance to an obstacle, for the improved planner) is tried again
with half the cut, three times, and otherwise the corner is left sharp:
the polyline corner itself is clear.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from math import comb

import numpy as np
import numpy.typing as npt

from usvplan.avoid.base import FollowGrid
from usvplan.gridline import segment_clear_cells

Points = npt.NDArray[np.float64]

#: Degrees of turn per sample of a corner curve.
DEG_PER_SAMPLE = 7.5
#: Corners turning less than this are left as they are: a curve would add
#: points and change nothing a vehicle could follow.
MIN_TURN_DEG = 3.0


def bernstein(n: int, i: int, k: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Equation (5): the Bernstein basis polynomial ``J_{n,i}(k)``."""
    k = np.asarray(k, dtype=np.float64)
    return comb(n, i) * k**i * (1.0 - k) ** (n - i)


def bezier_bernstein(control: npt.ArrayLike, k: npt.ArrayLike) -> Points:
    """Equation (4): ``B(k) = sum_i P_i J_{N,i}(k)``, evaluated literally (for checking)."""
    p = np.asarray(control, dtype=np.float64)
    n = len(p) - 1
    k = np.asarray(k, dtype=np.float64)
    out = np.zeros((k.size, 2))
    for i in range(n + 1):
        out += bernstein(n, i, k)[:, None] * p[i]
    return out


def de_casteljau(control: npt.ArrayLike, k: npt.ArrayLike) -> Points:
    """The Bezier curve of ``control`` points at parameters ``k`` in [0, 1], by de Casteljau.

    Repeated linear interpolation: numerically stable at any degree, unlike
    the power-form sum of equation (4).
    """
    p = np.asarray(control, dtype=np.float64)
    k = np.asarray(k, dtype=np.float64)[:, None, None]
    pts = np.broadcast_to(p, (k.shape[0],) + p.shape).copy()
    for r in range(1, len(p)):
        pts = (1.0 - k) * pts[:, :-1] + k * pts[:, 1:]
    return pts[:, 0]


@dataclass(frozen=True)
class SmoothStats:
    """What smoothing did.

    Attributes
    ----------
    corners
        Corners smoothed.
    relaxed
        Corners whose cut had to be reduced to stay on free cells.
    sharp
        Corners left sharp (no clear curve).
    min_radius_m
        Tightest radius of the curves, metres (0 with a sharp corner that
        turns, ``inf`` with none).
    """

    corners: int
    relaxed: int
    sharp: int
    min_radius_m: float


def apex_radius(cut_m: float, turn_rad: float) -> float:
    """Tightest radius of a symmetric quadratic corner curve, metres."""
    if turn_rad <= 1e-12:
        return math.inf
    return cut_m * math.cos(turn_rad / 2.0) ** 2 / math.sin(turn_rad / 2.0)


def cut_for_radius(radius_m: float, turn_rad: float) -> float:
    """The cut that gives a quadratic corner curve the apex radius ``radius_m``."""
    c = math.cos(turn_rad / 2.0)
    return radius_m * math.sin(turn_rad / 2.0) / max(c * c, 1e-6)


def smooth_spans(
    route: Points, spans: list[tuple[int, int]], grid: FollowGrid, radius_m: float
) -> tuple[Points, list[tuple[int, int]], SmoothStats]:
    """Smooth the corners of the route from each span's first to last point.

    Parameters
    ----------
    route
        Route points, metres.
    spans
        ``(first, last)`` indices of the bypasses in ``route``; the corners
        smoothed are at the indices ``first..last`` (the hit and leave
        points join the straight track).
    grid
        The planner's free cells: every curve stays on them.
    radius_m
        Turning radius to aim for, metres.

    Returns
    -------
    route, spans, stats
        The smoothed route, the spans' new indices, and what was done.
    """
    s = grid.spec
    res = s.resolution
    cells, rows, cols, west, north = grid.cells, s.rows, s.cols, s.west, s.north
    corner_at = np.zeros(len(route), dtype=bool)
    for a, b in spans:
        corner_at[max(a, 1) : min(b, len(route) - 2) + 1] = True
    pts_in = [(float(x), float(y)) for x, y in route]
    out: list[tuple[float, float]] = [pts_in[0]]
    # Index, in the smoothed route, of the first and last point standing for each input point.
    first_of = np.zeros(len(route), dtype=np.int64)
    last_of = np.zeros(len(route), dtype=np.int64)
    corners = relaxed = sharp = 0
    min_radius = math.inf
    min_turn = math.radians(MIN_TURN_DEG)
    for i in range(1, len(route)):
        v = pts_in[i]
        if not corner_at[i] or i == len(route) - 1:
            first_of[i] = last_of[i] = len(out)
            out.append(v)
            continue
        p, q = pts_in[i - 1], pts_in[i + 1]
        l1, l2 = math.dist(p, v), math.dist(v, q)
        if l1 < 1e-9 or l2 < 1e-9:
            first_of[i] = last_of[i] = len(out)
            out.append(v)
            continue
        u1 = ((v[0] - p[0]) / l1, (v[1] - p[1]) / l1)
        u2 = ((q[0] - v[0]) / l2, (q[1] - v[1]) / l2)
        turn = math.acos(max(-1.0, min(1.0, u1[0] * u2[0] + u1[1] * u2[1])))
        if turn < min_turn:
            first_of[i] = last_of[i] = len(out)
            out.append(v)
            continue
        corners += 1
        cut = min(0.5 * l1, 0.5 * l2, max(cut_for_radius(radius_m, turn), res))
        n = max(2, int(math.ceil(math.degrees(turn) / DEG_PER_SAMPLE)) + 1)
        curve: list[tuple[float, float]] | None = None
        for attempt in range(4):
            ax, ay = v[0] - cut * u1[0], v[1] - cut * u1[1]
            bx, by = v[0] + cut * u2[0], v[1] + cut * u2[1]
            # The quadratic Bernstein-Bezier curve (A, V, B), de Casteljau in closed form.
            pts = []
            for k in range(n):
                t = k / (n - 1)
                w0, w1, w2 = (1 - t) * (1 - t), 2 * t * (1 - t), t * t
                pts.append((w0 * ax + w1 * v[0] + w2 * bx, w0 * ay + w1 * v[1] + w2 * by))
            chain = [out[-1]] + pts + [q]
            if all(
                segment_clear_cells(cells, rows, cols, west, north, res, chain[j], chain[j + 1])
                for j in range(len(chain) - 1)
            ):
                curve = pts
                if attempt:
                    relaxed += 1
                break
            cut /= 2.0
        if curve is None:
            sharp += 1
            min_radius = 0.0
            first_of[i] = last_of[i] = len(out)
            out.append(v)
            continue
        min_radius = min(min_radius, apex_radius(cut, turn))
        first_of[i] = len(out)
        out.extend(curve)
        last_of[i] = len(out) - 1
    smoothed = np.asarray(out, dtype=np.float64)
    keep = np.concatenate([[True], np.any(np.abs(np.diff(smoothed, axis=0)) > 1e-9, axis=1)])
    remap = np.cumsum(keep) - 1
    smoothed = smoothed[keep]
    new_spans = [(int(remap[first_of[a]]), int(remap[last_of[b]])) for a, b in spans]
    return smoothed, new_spans, SmoothStats(corners=corners, relaxed=relaxed, sharp=sharp, min_radius_m=min_radius)
