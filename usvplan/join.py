"""Tiles' routes joined into one: their order, their direction, the transits between them. No I/O.

An area too large for one grid is planned tile by tile (each a plan of
its own, in parallel); the vehicle then sails the tiles one after the
other. A tile's route may be sailed either way (a search route searches
the same water backwards, and keeps the same clearance), so the order and
directions are a generalised TSP path over the tiles' ends from the launch
position (straight-line costs). Each transit is the shortest way through
the safe water of a grid the caller provides (:func:`transit_in`; the
planner loads one at the asked resolution round the two ends), and its
clearance is measured on the chart's own geometry.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from usvplan.geometry import XY, Points, as_points
from usvplan.grid.follow import FollowGrid
from usvplan.grid.paths import PathFinder
from usvplan.metrics import clearance
from usvplan.order.tour import TourProblem, solve
from usvplan.world import GridWorld


@dataclass(frozen=True, eq=False)
class JoinedRoute:
    """The tiles' routes sailed one after the other.

    Attributes
    ----------
    points
        The whole route, ``(n, 2)`` metres.
    order
        The tiles in the order sailed.
    backwards
        For each tile (in ``order``), whether its route is sailed backwards.
    joins
        The transits between consecutive tiles, metres.
    join_length_m
        Their total length, metres.
    join_clearance_m
        The least distance from a transit to the chart's obstacles, metres (infinite without transits).
    straight_joins
        Transits for which the coarse grid had no way through the water: sailed straight (and warned of).
    """

    points: Points
    order: tuple[int, ...]
    backwards: tuple[bool, ...]
    joins: tuple[Points, ...]
    join_length_m: float
    join_clearance_m: float
    straight_joins: int

    @property
    def length_m(self) -> float:
        """Length of the whole route, metres."""
        return _length(self.points)


def _length(p: Points) -> float:
    return float(np.hypot(*np.diff(p, axis=0).T).sum()) if len(p) > 1 else 0.0


def tour_of_tiles(routes: Sequence[Points], start: XY | None) -> list[tuple[int, bool]]:
    """The tiles' order and directions: the shortest straight transits, by the planner's own tour solver (:mod:`usvplan.order.tour`).

    Endpoints ``2k`` and ``2k + 1`` are tile ``k``'s first and last points; a
    tile is sailed forwards (``2k`` to ``2k + 1``) or backwards; the launch
    position, when given, is one more endpoint the tour leaves from.
    """
    tiles = [k for k, r in enumerate(routes) if len(r)]
    if not tiles:
        return []
    ends = [p for k in tiles for p in (routes[k][0], routes[k][-1])]
    if start is not None:
        ends.append(np.asarray(start, dtype=np.float64))
    e = np.asarray(ends, dtype=np.float64)
    cost = np.hypot(e[:, None, 0] - e[None, :, 0], e[:, None, 1] - e[None, :, 1])
    variants = tuple(((2 * i, 2 * i + 1), (2 * i + 1, 2 * i)) for i in range(len(tiles)))
    tour = solve(TourProblem(cost=cost, variants=variants, start=len(e) - 1 if start is not None else None))
    return [(tiles[c], v == 1) for c, v in tour.order]


def transit_in(world: GridWorld, a: XY, b: XY) -> tuple[Points | None, float]:
    """The shortest way from ``a`` to ``b`` through the safe water of ``world``, and its clearance to the chart's obstacles.

    An end in a cell that is not safe on this grid (a coarser one than its
    route's) is joined straight to the nearest safe cell. ``None`` (and the
    straight line's clearance) when the grid has no way.
    """
    grid = FollowGrid(world.spec, world.safe, edge_band_m=world.safety_m)
    a2, b2 = nearest_free(grid, a), nearest_free(grid, b)
    way = PathFinder(grid).path(a2, b2) if a2 is not None and b2 is not None else None
    if way is None or len(way) < 2:
        straight = np.array([a, b], dtype=np.float64)
        return None, clearance(straight, world.obstacles, None, world.spec).min_m
    line = as_points(np.vstack([[a], np.asarray(way, dtype=np.float64), [b]]))
    return line, clearance(line, world.obstacles, None, world.spec).min_m


#: Farthest an end is moved to the nearest safe cell, in cells.
SNAP_CELLS = 8


def nearest_free(grid: FollowGrid, p: XY) -> XY | None:
    """``p`` when its cell is free, else the centre of the nearest free cell within :data:`SNAP_CELLS`; ``None`` if none."""
    if grid.free_at(*p):
        return p
    spec = grid.spec
    rr, cc = spec.rowcol(np.array([p[0]]), np.array([p[1]]))
    r, c = int(rr[0]), int(cc[0])
    lo_r, lo_c = max(r - SNAP_CELLS, 0), max(c - SNAP_CELLS, 0)
    window = grid.mask[lo_r : max(r + SNAP_CELLS + 1, 0), lo_c : max(c + SNAP_CELLS + 1, 0)]
    rows, cols = np.nonzero(window)
    if not len(rows):
        return None
    x, y = spec.xy(rows + lo_r, cols + lo_c)
    k = int(np.argmin((x - p[0]) ** 2 + (y - p[1]) ** 2))
    return float(x[k]), float(y[k])


#: How a transit between two points is found: its way (``None`` for none) and that way's clearance, metres.
Transit = Callable[[XY, XY], tuple[Points | None, float]]


def join_routes(routes: Sequence[Points], transit: Transit, start: XY | None = None) -> JoinedRoute:
    """Join the tiles' routes (metres, one local CRS), each transit found by ``transit`` (for instance :func:`transit_in`)."""
    tour = tour_of_tiles(routes, start)
    pieces: list[Points] = []
    joins: list[Points] = []
    gaps: list[float] = []
    straight = 0
    for k, back in tour:
        r = np.asarray(routes[k], dtype=np.float64)
        r = r[::-1] if back else r
        if pieces:
            a, b = pieces[-1][-1], r[0]
            way, gap = transit((float(a[0]), float(a[1])), (float(b[0]), float(b[1])))
            if way is None:
                way = np.vstack([a, b])
                straight += 1
            joins.append(way)
            gaps.append(gap)
            pieces.append(way[1:-1])
        pieces.append(r)
    points = np.concatenate(pieces) if pieces else np.zeros((0, 2))
    return JoinedRoute(
        points=points,
        order=tuple(k for k, _ in tour),
        backwards=tuple(b for _, b in tour),
        joins=tuple(joins),
        join_length_m=sum(_length(j) for j in joins),
        join_clearance_m=min(gaps, default=math.inf),
        straight_joins=straight,
    )
