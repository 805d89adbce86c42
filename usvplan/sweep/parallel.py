"""Parallel track search (IAMSAR; the paper's section 3.1).

Lanes run parallel to one direction, ``S`` apart, the first half a spacing
inside the area's first side; they are clipped to the search area and
trimmed at their ends to navigable water (water connected to the area's sea
and beyond the safety distance, on the *chart*: obstacles the chart does
not show are met by the vehicle's sensor). Whatever lies across a lane
between its ends (an island, a peninsula) stays in the plan: the vehicle
meets it and the avoider takes it round.

Frames: metres in the local CRS; bearings in degrees clockwise from grid
north unless named *true*.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString
from shapely.geometry.base import BaseGeometry

from usvplan.errors import PlanningError
from usvplan.geometry import XY
from usvplan.grid.follow import FollowGrid, MLine, first_block, follow
from usvplan.sweep.base import Lane, Leg, SweepParams, SweepPlan
from usvplan.sweep.frame import (
    Frame,
    frame_for,
    off_grid_line,
)
from usvplan.world import GridWorld


@dataclass
class _Piece:
    """A stretch of one lane line in navigable water, along the base direction."""

    line: int
    offset: float
    t0: float
    t1: float
    clipped: tuple[XY, XY]

    def point(self, t: float, ux: float, uy: float, nx: float, ny: float, s: float) -> XY:
        return (s * nx + t * ux, s * ny + t * uy)


def parallel_track(area: BaseGeometry, world: GridWorld, params: SweepParams) -> SweepPlan:
    """Lay a parallel track search over ``area`` on the grid world.

    Parameters
    ----------
    area
        Search area, metres (local CRS).
    world
        The grid world; lanes are trimmed to its navigable water.
    params
        Spacing, direction (degrees true), launch position.

    Notes
    -----
    Each lane line is clipped to the area and cut into stretches of
    navigable water. Where a charted obstacle lies across the line between
    two stretches, the follower of :mod:`usvplan.grid.follow` is run on the
    chart to price going round it: when that costs at most ``bridge_factor``
    times the crossing plus two spacings (an island, a headland) the
    stretches stay one lane, and the vehicle will meet the obstacle and go
    round it; else (a peninsula with a long coast) the lane is split there.
    The lanes are then ordered boustrophedon region by region: from each
    lane to the nearest unsailed lane on the next line that overlaps it,
    and when a region is done, to the nearest unsailed lane anywhere.
    """
    frame = frame_for(area, params)
    nav_grid = FollowGrid(world.spec, world.navigable, edge_band_m=world.safety_m)
    cut = _cut_lanes(area, world, params, frame, nav_grid)
    if not cut.pieces:
        if not cut.skipped:
            raise PlanningError("no lane of the pattern meets the search area")
        raise PlanningError(f"no lane of the pattern has navigable water (lane 1: {cut.skipped[0][4]})")
    f = frame
    order = _order(cut.pieces, params.start, f.u[0], f.u[1], f.n[0], f.n[1], f.s_min, lambda p, q: _linked(nav_grid, p, q, params))
    lanes: list[Lane] = []
    legs: list[Leg] = []
    for number, (k, forward) in enumerate(order, start=1):
        pc = cut.pieces[k]
        s = f.s_min + pc.offset
        start, end = f.point(s, pc.t0 if forward else pc.t1), f.point(s, pc.t1 if forward else pc.t0)
        ca, cb = pc.clipped if forward else pc.clipped[::-1]
        lanes.append(Lane(number=number, line=pc.line, offset_m=pc.offset, start=start, end=end, clipped_start=ca, clipped_end=cb))
        if legs:
            legs.append(Leg(kind="transit", start=legs[-1].end, end=start))
        legs.append(Leg(kind="lane", start=start, end=end, lane=number))
    for j, (line_no, off, a, b, reason) in enumerate(cut.skipped, start=len(lanes) + 1):
        lanes.append(Lane(number=j, line=line_no, offset_m=off, start=None, end=None, clipped_start=a, clipped_end=b, skipped=reason))
    csp = lanes[0].start
    if params.start is not None and csp is not None:
        legs.insert(0, Leg(kind="transit", start=params.start, end=csp))
    first_dir = f.base_bearing if order[0][1] else (f.base_bearing + 180.0) % 360.0
    return SweepPlan.laid(
        lanes,
        legs,
        first_dir,
        params,
        csp,
        bridged=cut.bridged,
        split=cut.split,
    )


@dataclass
class _Cut:
    """Lane lines cut into stretches of navigable water."""

    pieces: list[_Piece]
    skipped: list[tuple[int, float, XY, XY, str]]
    bridged: int = 0
    split: int = 0


def _cut_lanes(area: BaseGeometry, world: GridWorld, params: SweepParams, f: Frame, nav_grid: FollowGrid) -> _Cut:
    """Each lane line clipped to the area and cut into navigable stretches, small obstacles bridged."""
    cut = _Cut(pieces=[], skipped=[])
    axis_aligned = abs(((f.base_bearing + 45.0) % 90.0) - 45.0) < 1e-9
    for line_no, off in enumerate(f.offsets, start=1):
        s = f.s_min + off
        if axis_aligned:
            s = off_grid_line(s, f.n[0], f.n[1], world.spec)
            off = s - f.s_min
        line = LineString([f.point(s, f.t_lo), f.point(s, f.t_hi)])
        coords = shapely.get_coordinates(line.intersection(area))
        if len(coords) < 2:
            continue
        t = coords[:, 0] * f.u[0] + coords[:, 1] * f.u[1]
        ta, tb = float(t.min()), float(t.max())
        a, b = f.point(s, ta), f.point(s, tb)
        runs, reason = _runs(world, a, b, ta, tb)
        if not runs:
            cut.skipped.append((line_no, off, a, b, reason or "no navigable water"))
            continue
        merged = [runs[0]]
        for r in runs[1:]:
            if _worth_going_round(nav_grid, f.point(s, merged[-1][1]), f.point(s, r[0]), params):
                merged[-1] = (merged[-1][0], r[1])
                cut.bridged += 1
            else:
                merged.append(r)
                cut.split += 1
        kept = [(t0, t1) for t0, t1 in merged if t1 - t0 >= world.spec.resolution]
        if not kept:
            cut.skipped.append((line_no, off, a, b, "shorter than a cell in navigable water"))
        cut.pieces += [_Piece(line_no, off, t0, t1, (a, b)) for t0, t1 in kept]
    return cut


def _runs(world: GridWorld, a: XY, b: XY, ta: float, tb: float) -> tuple[list[tuple[float, float]], str | None]:
    """Stretches ``(t0, t1)`` of ``a -> b`` in navigable water (half-cell samples), or why none."""
    spec = world.spec
    length = math.dist(a, b)
    n = max(2, int(math.ceil(length / (spec.resolution / 2.0))) + 1)
    f = np.linspace(0.0, 1.0, n)
    x = a[0] + f * (b[0] - a[0])
    y = a[1] + f * (b[1] - a[1])
    r, c = spec.rowcol(x, y)
    on = spec.contains_rc(r, c)
    r, c = np.clip(r, 0, spec.rows - 1), np.clip(c, 0, spec.cols - 1)
    nav = world.navigable[r, c] & on
    if not nav.any():
        if not (world.free[r, c] & on).any():
            return [], "on land or obstacles"
        if not (world.sea[r, c] & on).any():
            return [], "unreachable: its water is cut off from the search area's sea"
        return [], "no water beyond the safety distance"
    tt = ta + f * (tb - ta)
    edges = np.diff(np.concatenate([[0], nav.astype(np.int8), [0]]))
    starts = np.flatnonzero(edges == 1)
    stops = np.flatnonzero(edges == -1) - 1
    return [(float(tt[i]), float(tt[j])) for i, j in zip(starts, stops)], None


def _linked(grid: FollowGrid, p: XY, q: XY, params: SweepParams) -> bool:
    """Whether ``q`` is a short way from ``p`` through navigable water (straight, or round a little land)."""
    if not grid.free_at(*p) or not grid.free_at(*q):
        return False
    return _worth_going_round(grid, p, q, params)


def _worth_going_round(grid: FollowGrid, p: XY, q: XY, params: SweepParams) -> bool:
    """Whether going round the charted obstacle between ``p`` and ``q`` costs little.

    Prices the way round with the wall follower on the chart's navigable
    water, each hand in turn, and compares the cheaper with
    ``bridge_factor`` times the crossing plus two spacings.
    """
    gap = math.dist(p, q)
    limit = params.bridge_factor * gap + 2.0 * params.spacing_m
    if not grid.free_at(*p):
        return False
    hit = first_block(grid, MLine(p, q), p, -1)
    if hit is None:
        return True
    res = grid.spec.resolution
    budget = int(2.0 * limit / res) + 16
    for hand in ("right", "left"):
        tr = follow(grid, hit, hand, budget)
        if tr.outcome == "left" and (len(tr.cells) - 1) * res <= limit:
            return True
    return False


def _order(
    pieces: list[_Piece],
    start: XY | None,
    ux: float,
    uy: float,
    nx: float,
    ny: float,
    s_min: float,
    linked: Callable[[XY, XY], bool],
) -> list[tuple[int, bool]]:
    """Sailing order of the lanes and each one's direction (True: along +u).

    Boustrophedon within a region, greedy between regions (see
    :func:`parallel_track`). Two lanes are neighbours when they are on
    adjacent lines, overlap along the lines, and ``linked`` says the way
    from one's end to the other's is short (no long coast between them).
    Between regions the next lane is the nearest one so linked, among the
    16 nearest; failing that, the nearest. Without a launch position the
    pattern begins at the left-most line's first lane, at its rear end.
    """

    def ends(k: int) -> tuple[XY, XY]:
        pc = pieces[k]
        s = s_min + pc.offset
        return pc.point(pc.t0, ux, uy, nx, ny, s), pc.point(pc.t1, ux, uy, nx, ny, s)

    by_line: dict[int, list[int]] = {}
    for k, pc in enumerate(pieces):
        by_line.setdefault(pc.line, []).append(k)
    unvisited = set(range(len(pieces)))
    if start is None:
        first = min(unvisited, key=lambda k: (pieces[k].line, pieces[k].t0))
        pos = ends(first)[0]
    else:
        first = min(unvisited, key=lambda k: (min(math.dist(start, e) for e in ends(k)), k))
        pos = start
    order: list[tuple[int, bool]] = []
    k = first
    delta = 1
    while True:
        e0, e1 = ends(k)
        forward = math.dist(pos, e0) <= math.dist(pos, e1)
        order.append((k, forward))
        unvisited.discard(k)
        pos = e1 if forward else e0
        if not unvisited:
            return order
        nxt = None
        for step in (delta, -delta):
            cand = sorted(
                (
                    j
                    for j in by_line.get(pieces[k].line + step, [])
                    if j in unvisited and pieces[j].t0 <= pieces[k].t1 and pieces[j].t1 >= pieces[k].t0
                ),
                key=lambda j: (min(math.dist(pos, e) for e in ends(j)), j),
            )
            for j in cand:
                if linked(pos, min(ends(j), key=lambda e: math.dist(pos, e))):
                    nxt = j
                    delta = step
                    break
            if nxt is not None:
                break
        if nxt is None:
            nearest = sorted(unvisited, key=lambda j: (min(math.dist(pos, e) for e in ends(j)), j))
            nxt = next(
                (j for j in nearest[:16] if linked(pos, min(ends(j), key=lambda e: math.dist(pos, e)))),
                nearest[0],
            )
            line = pieces[nxt].line
            delta = 1 if any(j in unvisited and j != nxt for j in by_line.get(line + 1, [])) else -1
        k = nxt
