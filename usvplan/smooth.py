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
from dataclasses import dataclass, field
from math import comb

import numpy as np
import numpy.typing as npt

from usvplan.geometry import XY, Points
from usvplan.grid.follow import FollowGrid

#: Degrees of turn per sample of a corner curve.
DEG_PER_SAMPLE = 7.5
#: Corners turning less than this are left as they are: a curve would add
#: points and change nothing a vehicle could follow.
MIN_TURN_DEG = 3.0
#: Corners turning more than this get an arc of the turning radius where it fits (a quadratic would be too tight)...
FILLET_DEG = 60.0
#: ...and those turning this much or more, a U-turn where it does not.
REVERSAL_DEG = 150.0
#: How far short of where the route turns back its U-turn may be, in turning radii: at the point, then past
#: it (negative: where the point lies just inside wider water, as far as the vehicle goes on), then short of it.
REVERSAL_BACK_RADII = (0.0, -0.5, -1.0, -2.0, 0.5, 1.0, 2.0, 3.0)
#: A U-turn comes back onto its way out this many turning radii past the turn (at most half the way).
REJOIN_RADII = 5.0
#: Two corners on a leg shorter than the shortest leg (see :func:`merge_short_legs`) are joined only by
#: turning an outer leg no longer than this many shortest legs.
LEG_TURNS = 4.0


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
    tight
        Corners turned tighter than the radius aimed for (sharp ones included).
    turned_back
        Of those, the corners turning :data:`REVERSAL_DEG` or more that no
        U-turn could turn: the route turns back on the spot there (a vehicle
        without astern cannot follow it).
    turned_back_at
        Where those corners are, metres.
    """

    corners: int
    relaxed: int
    sharp: int
    min_radius_m: float
    tight: int = 0
    turned_back: int = 0
    turned_back_at: tuple[XY, ...] = ()

    def merged(self, more: SmoothStats) -> SmoothStats:
        """What this and ``more`` did together."""
        return SmoothStats(
            corners=self.corners + more.corners,
            relaxed=self.relaxed + more.relaxed,
            sharp=self.sharp + more.sharp,
            min_radius_m=min(self.min_radius_m, more.min_radius_m),
            tight=self.tight + more.tight,
            turned_back=self.turned_back + more.turned_back,
            turned_back_at=self.turned_back_at + more.turned_back_at,
        )


def apex_radius(cut_m: float, turn_rad: float) -> float:
    """Tightest radius of a symmetric quadratic corner curve, metres."""
    if turn_rad <= 1e-12:
        return math.inf
    return cut_m * math.cos(turn_rad / 2.0) ** 2 / math.sin(turn_rad / 2.0)


def cut_for_radius(radius_m: float, turn_rad: float) -> float:
    """The cut that gives a quadratic corner curve the apex radius ``radius_m``."""
    c = math.cos(turn_rad / 2.0)
    return radius_m * math.sin(turn_rad / 2.0) / max(c * c, 1e-6)


def quadratic_bezier(a: XY, v: XY, b: XY, n: int) -> list[XY]:
    """``n`` points of the quadratic Bernstein-Bezier curve with control points ``a, v, b``.

    Equation (4) with N = 2, evaluated by de Casteljau's two interpolations
    written out: ``(1-k)^2 a + 2k(1-k) v + k^2 b`` at ``k = 0, 1/(n-1), ..., 1``.
    """
    out = []
    for j in range(n):
        k = j / (n - 1)
        w0, w1, w2 = (1 - k) * (1 - k), 2 * k * (1 - k), k * k
        out.append((w0 * a[0] + w1 * v[0] + w2 * b[0], w0 * a[1] + w1 * v[1] + w2 * b[1]))
    return out


@dataclass
class _Tally:
    """Running counts of what smoothing did (see :class:`SmoothStats`)."""

    corners: int = 0
    relaxed: int = 0
    sharp: int = 0
    min_radius_m: float = math.inf
    tight: int = 0
    turned_back: int = 0
    turned_back_at: list[XY] = field(default_factory=list)

    def stats(self) -> SmoothStats:
        return SmoothStats(
            corners=self.corners,
            relaxed=self.relaxed,
            sharp=self.sharp,
            min_radius_m=self.min_radius_m,
            tight=self.tight,
            turned_back=self.turned_back,
            turned_back_at=tuple(self.turned_back_at),
        )

    def turn_back(self, at: XY) -> None:
        """Count a corner turned back on the spot at ``at``."""
        self.turned_back += 1
        self.turned_back_at.append(at)


def _corner_curve(
    prev: XY, p: XY, v: XY, q: XY, grid: FollowGrid, radius_m: float, tally: _Tally, arcs: bool = False
) -> list[XY] | None:
    """The curve replacing corner ``v`` (between ``p`` and ``q``), or ``None`` to leave it as it is.

    ``prev`` is the last point already in the smoothed route: the curve must
    join it, and the next point, over free cells. With ``arcs`` (a corner of
    the planned pattern, not of a bypass), a wide corner is turned on an arc
    of the radius, or a U-turn, where one is clear; else, and for bypasses
    always, on the paper's quadratic Bezier curve.
    """
    l1, l2 = math.dist(p, v), math.dist(v, q)
    if l1 < 1e-9 or l2 < 1e-9:
        return None
    u1 = ((v[0] - p[0]) / l1, (v[1] - p[1]) / l1)
    u2 = ((q[0] - v[0]) / l2, (q[1] - v[1]) / l2)
    turn = math.acos(max(-1.0, min(1.0, u1[0] * u2[0] + u1[1] * u2[1])))
    if turn < math.radians(MIN_TURN_DEG):
        return None
    tally.corners += 1
    if arcs and turn > math.radians(FILLET_DEG):
        # A quadratic turns a wide corner far tighter than its cut: an arc of the radius does it.
        arc = _fillet(prev, v, q, u1, u2, turn, l1, l2, grid, radius_m)
        if arc is None and turn >= math.radians(REVERSAL_DEG):
            arc = _reversal(prev, v, q, u1, grid, radius_m)
        if arc is not None:
            tally.min_radius_m = min(tally.min_radius_m, radius_m)
            return arc
    cut = min(0.5 * l1, 0.5 * l2, max(cut_for_radius(radius_m, turn), grid.spec.resolution))
    back = turn >= math.radians(REVERSAL_DEG)
    if arcs and back:
        # No room to turn back within the radius: turn tight where the pattern turns (a gap
        # point, a lane end), rather than cut the corner by half a leg and miss what it was for.
        cut = min(cut, max(radius_m, grid.spec.resolution))
    n = max(2, int(math.ceil(math.degrees(turn) / DEG_PER_SAMPLE)) + 1)
    for attempt in range(4):
        curve = quadratic_bezier((v[0] - cut * u1[0], v[1] - cut * u1[1]), v, (v[0] + cut * u2[0], v[1] + cut * u2[1]), n)
        chain = [prev] + curve + [q]
        if all(grid.clear(chain[j], chain[j + 1]) for j in range(len(chain) - 1)):
            tally.relaxed += attempt > 0
            apex = apex_radius(cut, turn)
            tight = apex < radius_m - 1e-6
            tally.tight += tight
            # A tight quadratic at a turn back turns the vehicle on the spot.
            if tight and back:
                tally.turn_back(v)
            tally.min_radius_m = min(tally.min_radius_m, apex)
            return curve
        cut /= 2.0
    tally.sharp += 1
    tally.tight += 1
    if back:
        tally.turn_back(v)
    tally.min_radius_m = 0.0
    return None


def _clear_chain(grid: FollowGrid, chain: list[XY]) -> bool:
    return all(grid.clear(chain[j], chain[j + 1]) for j in range(len(chain) - 1))


def _fillet(
    prev: XY, v: XY, q: XY, u1: XY, u2: XY, turn: float, l1: float, l2: float, grid: FollowGrid, radius_m: float
) -> list[XY] | None:
    """The arc of the turning radius tangent to both legs of corner ``v``, when it fits on them and is clear.

    Of the vehicle's own radius, not the cell's where the cells are coarser:
    the arc is checked clear on the cells like any curve, and a wider one
    needs longer legs than the vehicle does (on 20 m cells at a radius of
    17.7 m, 9 to 19 % of the tight corners on the test worlds were turned tight only for that).
    """
    r = radius_m
    t = r * math.tan(turn / 2.0)
    # The incoming leg may be partly used by the curve before: the arc begins on what is left of it.
    if t > min(0.5 * l1, math.dist(prev, v)) or t > 0.5 * l2:
        return None
    side = 1.0 if u1[0] * u2[1] - u1[1] * u2[0] > 0 else -1.0  # +1: the corner turns to port
    ax, ay = v[0] - t * u1[0], v[1] - t * u1[1]
    cx, cy = ax - side * r * u1[1], ay + side * r * u1[0]
    a0 = math.atan2(ay - cy, ax - cx)
    n = max(2, int(math.ceil(math.degrees(turn) / DEG_PER_SAMPLE)) + 1)
    arc = [(cx + r * math.cos(a0 + side * turn * k / (n - 1)), cy + r * math.sin(a0 + side * turn * k / (n - 1))) for k in range(n)]
    return arc if _clear_chain(grid, [prev] + arc + [q]) else None


def _reversal(prev: XY, v: XY, q: XY, u: XY, grid: FollowGrid, radius_m: float) -> list[XY] | None:
    """A U-turn of the turning radius as far along ``u`` as ``v``, coming in along ``u``; ``None`` when none is clear.

    A quadratic curve cannot turn a vehicle back on itself within a radius
    (it turns on the spot: no turn for a vehicle without astern). The half
    circle reaches as far as ``v`` (a gap-filling point, a lane's end: what
    the corner is for), and the route comes back onto the line to ``q``
    :data:`REJOIN_RADII` radii on, by a curve: a leg turned off its line by
    the turn would sweep a wedge beside it less, all its length. Where no
    such turn is clear (the point is at the edge of the water, with the
    coast beside it), it is tried again past ``v`` (a point just inside
    wider water, a narrow way in behind it: the vehicle sails on into the
    wider water and turns there, searching more, not less), then short of
    it, as :data:`REVERSAL_BACK_RADII` gives: the vehicle turns where the
    water lets it. Of the vehicle's own radius, as :func:`_fillet`.
    """
    r = radius_m
    l2 = math.dist(v, q)
    w = ((q[0] - v[0]) / l2, (q[1] - v[1]) / l2)
    # The side the way out leaves on: +1 port, -1 starboard.
    side = 1.0 if u[0] * w[1] - u[1] * w[0] >= 0.0 else -1.0
    for back in REVERSAL_BACK_RADII:
        d = back * r
        if math.dist(prev, v) <= r + d:
            continue
        apex = (v[0] - d * u[0], v[1] - d * u[1])
        t = min(0.5 * l2, d + REJOIN_RADII * r)
        for arc in _half_circles(prev, apex, u, r, side):
            # Back onto the way out (its own line), by a curve tangent to the turn and to the line.
            rejoin = _rejoin(arc[-1], (-u[0], -u[1]), (v[0] + t * w[0], v[1] + t * w[1]), w) if t > d + 2.0 * r else []
            if _clear_chain(grid, [prev] + arc + rejoin + [q]):
                return arc + rejoin
    return None


def _rejoin(a: XY, heading_a: XY, b: XY, heading_b: XY) -> list[XY]:
    """A cubic Bezier curve from ``a`` (leaving along ``heading_a``) to ``b`` (arriving along ``heading_b``), without ``a``."""
    reach = math.dist(a, b) / 3.0
    control = [a, (a[0] + reach * heading_a[0], a[1] + reach * heading_a[1]), (b[0] - reach * heading_b[0], b[1] - reach * heading_b[1]), b]
    curve = de_casteljau(control, np.linspace(0.0, 1.0, 9)[1:])
    return [(float(x), float(y)) for x, y in curve]


def _half_circles(prev: XY, apex: XY, u: XY, r: float, first: float = 1.0) -> list[list[XY]]:
    """The half circles of radius ``r`` as far along ``u`` as ``apex``, in the order to try them.

    First those begun on the way in itself, turned wholly to one side:
    the way in keeps its line to the turn, and needs room to that side
    only; then those centred on the way in (which need two radii of way
    in), the way in leaving its line two radii short of the apex. Each
    first to ``first`` (+1 port, -1 starboard: the side the way out leaves
    on, so that rejoining it does not cross the way in).
    """
    out = []
    for shift in (1.0, 0.0):
        if math.dist(prev, apex) <= (2.0 - shift) * r + 1e-9:
            continue
        for side in (first, -first):
            nx, ny = -u[1] * side, u[0] * side  # the turn to port for side +1, to starboard for -1
            # The circle's centre: a radius short of the apex's line, a radius beside the way in or on it.
            cx, cy = apex[0] - r * u[0] + shift * r * nx, apex[1] - r * u[1] + shift * r * ny
            # From the centre's near side round through its far side along u to its other side.
            arc = [(cx - r * nx * math.cos(math.pi * k / 12.0) + r * u[0] * math.sin(math.pi * k / 12.0),
                    cy - r * ny * math.cos(math.pi * k / 12.0) + r * u[1] * math.sin(math.pi * k / 12.0)) for k in range(13)]
            out.append(arc if shift else [(apex[0] - 2.0 * r * u[0], apex[1] - 2.0 * r * u[1])] + arc)
    return out


def merge_short_legs(
    points: list[XY], in_span: npt.NDArray[np.bool_], grid: FollowGrid, min_leg_m: float
) -> tuple[list[XY], npt.NDArray[np.bool_], npt.NDArray[np.int64]]:
    """Join the two corners of each leg shorter than ``min_leg_m`` into one, where the new legs are clear.

    Grid paths and lane ends leave hooks and jogs of a cell or two (a lane
    reached a few metres past where the transit arrives, a gap point touched
    and left): no curve of the turning radius fits on such a leg, so each
    corner would be turned on the spot. One corner in their place, where
    the outer legs meet (or at one end of the short leg, when they meet
    far off), moves the route by no more than ``min_leg_m`` and leaves room for
    a fillet or a U-turn. Lanes keep their lines (see :func:`_joined_corners`). The first and last points and the bypasses' corners (``in_span``)
    stay as they are.

    Returns
    -------
    points, in_span, index
        The new corners, which of them are in a bypass, and for each old
        point the index of the one standing for it.
    """
    pts = list(points)
    span = list(bool(v) for v in in_span)
    members: list[list[int]] = [[k] for k in range(len(pts))]
    i = 1
    while i < len(pts) - 2:
        if span[i] or span[i + 1] or math.dist(pts[i], pts[i + 1]) >= min_leg_m:
            i += 1
            continue
        x = next((c for c in _joined_corners(pts[i - 1], pts[i], pts[i + 1], pts[i + 2], min_leg_m)
                  if grid.clear(pts[i - 1], c) and grid.clear(c, pts[i + 2])), None)
        if x is None:
            i += 1
            continue
        pts[i : i + 2] = [x]
        span[i : i + 2] = [False]
        members[i : i + 2] = [members[i] + members[i + 1]]
        i = max(1, i - 1)  # the joined corner may now sit on a short leg behind it
    index = np.zeros(len(points), dtype=np.int64)
    for new, olds in enumerate(members):
        index[olds] = new
    return pts, np.asarray(span, dtype=bool), index


def _joined_corners(a: XY, v: XY, w: XY, b: XY, reach_m: float) -> list[XY]:
    """Where one corner could stand for ``v`` and ``w`` (the short leg between ``a -> v`` and ``w -> b``), best first.

    Where the outer legs' lines meet, when that is within ``reach_m`` of the
    leg (the route keeps both courses); else ``v`` or ``w``, where the outer
    leg that must turn to meet it is short (no longer than ``LEG_TURNS``
    times ``reach_m``). Never the leg's middle: moving a lane's end sideways
    turns the whole lane and opens a wedge between it and the next.
    """
    mid = ((v[0] + w[0]) / 2.0, (v[1] + w[1]) / 2.0)
    out: list[XY] = []
    d1 = (v[0] - a[0], v[1] - a[1])
    d2 = (b[0] - w[0], b[1] - w[1])
    den = d1[0] * d2[1] - d1[1] * d2[0]
    if abs(den) > 1e-9 * math.hypot(*d1) * math.hypot(*d2):
        t = ((w[0] - v[0]) * d2[1] - (w[1] - v[1]) * d2[0]) / den
        x = (v[0] + t * d1[0], v[1] + t * d1[1])
        if t > -1e-9 and math.dist(x, mid) <= reach_m:
            out.append(x)
    # Keeping v turns the leg w -> b about b, keeping w turns a -> v about a: only a
    # short leg may turn (a lane turned about its far end leaves a wedge unsearched).
    if math.dist(w, b) <= LEG_TURNS * reach_m:
        out.append(v)
    if math.dist(a, v) <= LEG_TURNS * reach_m:
        out.append(w)
    return out


def smooth_spans(
    route: Points, spans: list[tuple[int, int]], grid: FollowGrid, radius_m: float, every_corner: bool = False
) -> tuple[Points, list[tuple[int, int]], SmoothStats]:
    """Smooth the corners of the route from each span's first to last point (or, with ``every_corner``, all of them).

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
    every_corner
        Smooth every corner of the route, not only the spans' (the chart-aware
        layout's turns and transits are the vehicle's too); the spans' indices
        are still followed.

    Returns
    -------
    route, spans, stats
        The smoothed route, the spans' new indices, and what was done.
    """
    in_span = np.zeros(len(route), dtype=bool)
    for a, b in spans:
        in_span[max(a, 1) : min(b, len(route) - 2) + 1] = True
    pts_in = [(float(x), float(y)) for x, y in route]
    if every_corner:
        pts_in, in_span, index = merge_short_legs(pts_in, in_span, grid, max(2.0 * radius_m, 2.0 * grid.spec.resolution))
        spans = [(int(index[a]), int(index[b])) for a, b in spans]
        route = np.asarray(pts_in, dtype=np.float64)
    corner_at = in_span.copy()
    if every_corner:
        corner_at[1:-1] = True
    out: list[XY] = [pts_in[0]]
    # Index, in the smoothed route, of the first and last point standing for each input point.
    first_of = np.zeros(len(route), dtype=np.int64)
    last_of = np.zeros(len(route), dtype=np.int64)
    tally = _Tally()
    for i in range(1, len(route)):
        v = pts_in[i]
        curve = None
        if corner_at[i] and i < len(route) - 1:
            curve = _corner_curve(out[-1], pts_in[i - 1], v, pts_in[i + 1], grid, radius_m, tally, arcs=not in_span[i])
        first_of[i] = len(out)
        out.extend(curve if curve is not None else [v])
        last_of[i] = len(out) - 1
    smoothed = np.asarray(out, dtype=np.float64)
    # Curves of neighbouring corners can meet within a hair: such points only add rounding to the course.
    keep = np.concatenate([[True], np.hypot(*np.diff(smoothed, axis=0).T) > grid.spec.resolution / 100.0])
    keep[-1] = True
    remap = np.cumsum(keep) - 1
    smoothed = smoothed[keep]
    new_spans = [(int(remap[first_of[a]]), int(remap[last_of[b]])) for a, b in spans]
    return smoothed, new_spans, tally.stats()
