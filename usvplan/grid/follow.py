"""The wall follower on a grid of free cells, and how a straight run meets a blocked cell.

Wall following is *crack following* on a grid of free cells: the vehicle
moves between 4-neighbouring free cells keeping an obstacle cell always on
the same side (its right hand or its left hand on the wall). Each iteration
either moves one cell or turns on the spot, so the path is the exact border
of the free region, stair steps and dead ends included: the behaviour of the
traditional Bug on a grid (the paper's figure 8a). Moves between
4-neighbours never cut a corner, and a wall of obstacle cells touching only
at their corners still stops the vehicle, as it stops the water
(4-connected, :mod:`usvplan.grid.components`).

Every stage that moves on the grid shares this: the sweep prices going round
charted land with it, the simulation finds hits with :func:`first_block`, the
avoiders follow borders with :func:`follow`, and smoothing and route
simplification check chords with :meth:`FollowGrid.clear`.

The follow grid is a ``bytearray`` with a frame of blocked cells, read by
flat index: the follower is a tight Python loop, and a byte lookup is the
cheapest one Python has.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from usvplan.errors import SimulationFault
from usvplan.geometry import XY, Mask, bearing_deg
from usvplan.grid.line import segment_cells, segment_clear_cells
from usvplan.grid.spec import GridSpec

#: Directions: 0 east, 1 north, 2 west, 3 south (row 0 is the north edge).
EAST, NORTH, WEST, SOUTH = 0, 1, 2, 3

Hand = Literal["right", "left"]

#: How a follower run or a bypass ended.
Outcome = Literal["left", "unreachable", "budget", "trapped", "edge"]


class FollowGrid:
    """Free cells for one planner's vehicle, with the grid's frame blocked.

    Parameters
    ----------
    spec
        The grid.
    free
        Cells the vehicle's centre may occupy: true free water for a point
        vehicle, the true safe water for one keeping a safety distance.
    """

    def __init__(self, spec: GridSpec, free: Mask, edge_band_m: float = 0.0) -> None:
        self.spec = spec
        f = free.copy()
        f[0, :] = f[-1, :] = False
        f[:, 0] = f[:, -1] = False
        self.mask = f
        self.cells = bytearray(f.astype(np.uint8).ravel().tobytes())
        self.cols = spec.cols
        self.offsets = (1, -spec.cols, -1, spec.cols)
        self.edge = bytearray(_edge_cells(f, spec, edge_band_m).astype(np.uint8).ravel().tobytes())

    def index(self, row: int, col: int) -> int:
        """Flat index of a cell."""
        return row * self.cols + col

    def rc(self, i: int) -> tuple[int, int]:
        """Row and column of a flat index."""
        return divmod(i, self.cols)

    def centre(self, i: int) -> XY:
        """Centre of a cell, metres."""
        r, c = divmod(i, self.cols)
        s = self.spec
        return (s.west + (c + 0.5) * s.resolution, s.north - (r + 0.5) * s.resolution)

    def free_at(self, x: float, y: float) -> bool:
        """Whether the cell containing a point is free (off the grid is not)."""
        s = self.spec
        c = math.floor((x - s.west) / s.resolution)
        r = math.floor((s.north - y) / s.resolution)
        if not (0 <= r < s.rows and 0 <= c < s.cols):
            return False
        return bool(self.cells[r * self.cols + c])

    def clear(self, a: XY, b: XY) -> bool:
        """Whether every cell the segment ``a -> b`` touches (corner cells included) is free."""
        s = self.spec
        return segment_clear_cells(self.cells, s.rows, s.cols, s.west, s.north, s.resolution, a, b)

    def cell_of(self, x: float, y: float) -> int:
        """Flat index of the cell containing a point (which must be on the grid)."""
        s = self.spec
        c = math.floor((x - s.west) / s.resolution)
        r = math.floor((s.north - y) / s.resolution)
        return r * self.cols + c


def _edge_cells(free: Mask, spec: GridSpec, band_m: float) -> Mask:
    """Free cells beside a blocked cell near the grid's edge: where a follower meets the edge.

    "Near" is within the safety band and two more cells of the border, so
    the coast running into the edge counts as the edge once it gets there.
    """
    k = int(math.ceil(band_m / spec.resolution)) + 3
    near_border = np.zeros(free.shape, dtype=bool)
    near_border[:k, :] = near_border[-k:, :] = True
    near_border[:, :k] = near_border[:, -k:] = True
    blocked = ~free & near_border
    touch = np.zeros_like(blocked)
    touch[1:, :] |= blocked[:-1, :]
    touch[:-1, :] |= blocked[1:, :]
    touch[:, 1:] |= blocked[:, :-1]
    touch[:, :-1] |= blocked[:, 1:]
    return free & touch


@dataclass(frozen=True)
class MLine:
    """The line the vehicle is sailing: from ``a`` to the goal ``b``, metres."""

    a: XY
    b: XY

    @property
    def length(self) -> float:
        """Length, metres."""
        return math.dist(self.a, self.b)

    def t(self, p: XY) -> float:
        """Parameter of the projection of ``p``: 0 at ``a``, 1 at ``b``."""
        ax, ay = self.a
        dx, dy = self.b[0] - ax, self.b[1] - ay
        den = dx * dx + dy * dy
        return ((p[0] - ax) * dx + (p[1] - ay) * dy) / den if den > 0 else 1.0

    def side(self, p: XY) -> float:
        """Signed distance of ``p`` from the line, metres (positive to the left)."""
        ax, ay = self.a
        dx, dy = self.b[0] - ax, self.b[1] - ay
        n = math.hypot(dx, dy)
        return ((p[1] - ay) * dx - (p[0] - ax) * dy) / n if n > 0 else 0.0

    def point(self, t: float) -> XY:
        """The point at parameter ``t``."""
        return (self.a[0] + t * (self.b[0] - self.a[0]), self.a[1] + t * (self.b[1] - self.a[1]))

    @property
    def bearing_deg(self) -> float:
        """Grid bearing from ``a`` to ``b``, degrees."""
        return bearing_deg(self.a, self.b)


@dataclass(frozen=True)
class Hit:
    """The vehicle meets an obstacle on its M-line.

    Attributes
    ----------
    mline
        The line being sailed.
    point
        Hit point on the M-line (inside the last free cell), metres.
    t
        Its parameter on the M-line.
    cell
        Flat index of the last free cell on the M-line.
    blocked
        Flat index of the first blocked cell, a 4-neighbour of ``cell``.
    direction
        Direction (0 E, 1 N, 2 W, 3 S) from ``cell`` to ``blocked``.
    leg
        Index of the leg being sailed.
    t_from
        Parameter on the M-line where this straight run began.
    t_exit
        Parameter of the first point beyond the obstacle where the M-line
        is in water the vehicle can reach (1 when it never is, short of the
        goal).
    next_bearing_deg
        Grid bearing of the leg that follows this M-line, if any: where the
        vehicle heads once it reaches the goal.
    heading_deg
        The vehicle's course arriving at the hit point (the M-line's bearing
        unless the hit comes at once after a turn onto it), or ``None``.
    """

    mline: MLine
    point: XY
    t: float
    cell: int
    blocked: int
    direction: int
    leg: int
    t_from: float = 0.0
    t_exit: float = 1.0
    next_bearing_deg: float | None = None
    heading_deg: float | None = None


@dataclass(frozen=True)
class Trace:
    """A wall-following run.

    Attributes
    ----------
    cells
        Flat indices visited, the start cell first (consecutive ones are
        4-neighbours).
    leave_at
        Index in ``cells`` after whose arrival the vehicle could leave, or
        ``None``.
    leave_point
        The leave point on the M-line.
    closed
        The follower came back to its starting state: a full loop.
    crossings
        ``(index, t, point)`` of every M-line crossing beyond the hit where
        the way to the goal was open (mode 3 picks among them).
    outcome
        As :attr:`Bypass.outcome`.
    steps
        Iterations used.
    """

    cells: list[int]
    leave_at: int | None
    leave_point: XY | None
    closed: bool
    crossings: list[tuple[int, float, XY]]
    outcome: Outcome
    steps: int


def follow_turning_back(
    grid: FollowGrid, hit: Hit, hand: Hand, budget: int, patience: int | None = None, first_exit: bool = False
) -> tuple[list[int], Trace, Hand]:
    """Following with turning back: from the grid's edge always, from a long border with ``patience``.

    The grid's edge is a wall, not an obstacle to go round: a follower that
    meets it goes back to the hit point and round the other way. With
    ``patience`` (follower steps), a follower that has gone that far without
    rejoining the M-line also goes back and tries the other way, and the
    allowance doubles each time both ways have been tried, so the vehicle
    wastes at most a few allowances before it goes the short way. When both
    ways meet the edge, the first way is followed along the edge itself.

    Returns the cells sailed (every way out and back, then the final run),
    that final run's trace, and the hand it used.
    """
    hands: list[Hand] = [hand, "left" if hand == "right" else "right"]
    dead: set[str] = set()
    cells = [hit.cell]
    limit = budget if patience is None else max(patience, 1)
    spent = 0
    tries = 0
    while True:
        live = [h for h in hands if h not in dead]
        remaining = max(budget - spent, 1)
        if not live:
            tr = follow(grid, hit, hand, remaining, stop_at_edge=False, first_exit=first_exit)
            return cells + tr.cells[1:], tr, hand
        h = live[tries % len(live)]
        allow = min(limit, remaining)
        tr = follow(grid, hit, h, allow, first_exit=first_exit)
        if tr.outcome == "edge":
            dead.add(h)
        elif not (tr.outcome == "budget" and allow < remaining):
            return cells + tr.cells[1:], tr, h
        # Out along the border and back to the hit point.
        cells += tr.cells[1:] + tr.cells[::-1][1:]
        spent += 2 * tr.steps
        tries += 1
        if tries % max(len(live), 1) == 0:
            limit *= 2


def into_cell(grid: FollowGrid, p: XY, cell: int) -> XY:
    """``p`` moved a hair towards the centre of ``cell``, so that it lies strictly inside it.

    A point computed on a line that runs along a cell boundary can fall, by
    rounding, in the neighbour across it.
    """
    cx, cy = grid.centre(cell)
    return (p[0] + 1e-6 * (cx - p[0]), p[1] + 1e-6 * (cy - p[1]))


#: (row step, column step) of each direction.
_DIRECTIONS = {(0, 1): EAST, (-1, 0): NORTH, (0, -1): WEST, (1, 0): SOUTH}


def first_block(grid: FollowGrid, mline: MLine, start: XY, leg: int) -> Hit | None:
    """Where sailing from ``start`` to the M-line's goal meets a blocked cell.

    Returns ``None`` when the whole way is free. The hit's cell is the last
    free cell the vehicle is in; its blocked cell is a 4-neighbour of it.
    The caller makes sure ``start`` is in a free cell (:meth:`FollowGrid.free_at`);

    Raises
    ------
    SimulationFault
        When it is not: a bug in the caller, not a user's mistake.
    """
    spec = grid.spec
    sc = segment_cells(spec, start, mline.b)
    rows, cols = sc.rows, sc.cols
    inside = spec.contains_rc(rows, cols)
    rr = np.clip(rows, 0, spec.rows - 1)
    cc = np.clip(cols, 0, spec.cols - 1)
    ok = inside & grid.mask[rr, cc]
    bad_corner = np.zeros_like(ok)
    corners = np.flatnonzero(sc.corner)
    for i in corners:
        (r1, c1), (r2, c2) = sc.side_cells(int(i))
        f1 = 0 <= r1 < spec.rows and 0 <= c1 < spec.cols and bool(grid.mask[r1, c1])
        f2 = 0 <= r2 < spec.rows and 0 <= c2 < spec.cols and bool(grid.mask[r2, c2])
        if not (f1 and f2):
            bad_corner[i] = True
    blocked = ~ok | bad_corner
    if not blocked.any():
        return None
    j = int(np.argmax(blocked))
    seg = MLine(start, mline.b)
    if j == 0:
        # The start is on a cell boundary, in a free cell by the point rule,
        # and the segment leaves through the blocked neighbour: a hit at once.
        own = grid.cell_of(*start) if grid.free_at(*start) else -1
        first = grid.index(int(rows[0]), int(cols[0])) if bool(inside[0]) else -1
        if own >= 0 and first >= 0 and own != first:
            orow, ocol = grid.rc(own)
            step = (int(rows[0]) - orow, int(cols[0]) - ocol)
            if step in _DIRECTIONS:
                return Hit(
                    mline=mline, point=start, t=mline.t(start), cell=own, blocked=first,
                    direction=_DIRECTIONS[step], leg=leg, t_from=mline.t(start),
                )
        raise SimulationFault("the vehicle found itself in a blocked cell")

    def on_mline(t_seg: float) -> tuple[XY, float]:
        p = seg.point(t_seg)
        return p, mline.t(p)

    if sc.corner[j]:
        (r1, c1), (r2, c2) = sc.side_cells(j)
        f1 = 0 <= r1 < spec.rows and 0 <= c1 < spec.cols and bool(grid.mask[r1, c1])
        f2 = 0 <= r2 < spec.rows and 0 <= c2 < spec.cols and bool(grid.mask[r2, c2])
        if not (f1 and f2):
            h_rc = (int(rows[j - 1]), int(cols[j - 1]))
            b_rc = (r1, c1) if not f1 else (r2, c2)
            point, t = on_mline(float((sc.t0[j - 1] + sc.t1[j - 1]) / 2.0))
        else:
            # Both corner cells free, the next main cell blocked: the vehicle
            # reaches the corner point and stands in a corner cell beside it.
            h_rc = (r1, c1)
            b_rc = (int(rows[j]), int(cols[j]))
            point, t = on_mline(float(sc.t0[j]))
    else:
        h_rc = (int(rows[j - 1]), int(cols[j - 1]))
        b_rc = (int(rows[j]), int(cols[j]))
        point, t = on_mline(float((sc.t0[j - 1] + sc.t1[j - 1]) / 2.0))
    dr, dc = b_rc[0] - h_rc[0], b_rc[1] - h_rc[1]
    direction = _DIRECTIONS[(dr, dc)]
    point = into_cell(grid, point, grid.index(*h_rc))
    return Hit(
        mline=mline,
        point=point,
        t=t,
        cell=grid.index(*h_rc),
        blocked=grid.index(*b_rc),
        direction=direction,
        leg=leg,
        t_from=mline.t(start),
    )


def start_direction(hit_direction: int, hand: Hand) -> int:
    """The heading that puts the blocked cell on the given hand."""
    return (hit_direction + 1) % 4 if hand == "right" else (hit_direction - 1) % 4


def follow(
    grid: FollowGrid,
    hit: Hit,
    hand: Hand,
    budget: int,
    stop_at_leave: bool = True,
    stop_at_edge: bool = True,
    first_exit: bool = False,
) -> Trace:
    """Follow the obstacle's border from the hit with one hand on the wall.

    Parameters
    ----------
    grid
        Free cells of the vehicle.
    hit
        Where the obstacle was met.
    hand
        ``"right"``: the obstacle stays on the vehicle's right (it turned
        left, bypassing to port); ``"left"``: the opposite.
    budget
        Most iterations (moves and turns) allowed.
    stop_at_leave
        Stop at the first point where the Bug2 leave rule holds: the
        follower crosses the M-line closer to the goal than the hit point
        and the way along the M-line towards the goal is open. Otherwise
        follow until the loop closes, recording every such crossing.
    stop_at_edge
        Stop (outcome ``"edge"``) on reaching the grid's edge: the edge is
        a wall but not an obstacle to go round, so the caller turns back.
    first_exit
        Leave only where the M-line comes out of the obstacle met (at the
        hit's ``t_exit``, within a cell and a half), not at any crossing
        closer to the goal: no reachable stretch of the M-line is skipped.
    """
    cells = grid.cells
    edge = grid.edge if stop_at_edge else bytearray(len(grid.cells))
    off = grid.offsets
    s = grid.spec
    res = s.resolution
    west, north, cols = s.west, s.north, grid.cols
    ml = hit.mline
    ax, ay = ml.a
    dx, dy = ml.b[0] - ax, ml.b[1] - ay
    length = math.hypot(dx, dy)
    ux, uy = (dx / length, dy / length) if length > 0 else (0.0, 0.0)
    den = length * length if length > 0 else 1.0
    t_min = hit.t + 0.5 * res / max(length, res)
    # Crossings of the line's extension beyond the goal are not on the M-line.
    t_max = 1.0 + 1e-9
    if first_exit and hit.t_exit < 1.0:
        t_max = min(t_max, hit.t_exit + 1.5 * res / max(length, res))
    turn_wall = -1 if hand == "right" else 1  # towards the wall
    turn_away = -turn_wall

    def centre(i: int) -> tuple[float, float]:
        r, c = divmod(i, cols)
        return west + (c + 0.5) * res, north - (r + 0.5) * res

    def side(x: float, y: float) -> float:
        return (y - ay) * ux - (x - ax) * uy

    # Reaching the goal's cell, or a free 4-neighbour of it, ends the bypass
    # at the goal: a goal at the edge of the water may be met before any
    # crossing of the M-line short of it.
    gr = math.floor((north - ml.b[1]) / res)
    gc = math.floor((ml.b[0] - west) / res)
    goal_near: set[int] = set()
    if 0 <= gr < s.rows and 0 <= gc < s.cols and cells[gr * cols + gc]:
        g = gr * cols + gc
        goal_near = {g} | {g + o for o in off if cells[g + o]}
    c0 = hit.cell
    d0 = start_direction(hit.direction, hand)
    c, d = c0, d0
    path = [c0]
    seen = {c0 * 4 + d0: 0}
    crossings: list[tuple[int, float, XY]] = []
    px, py = centre(c0)
    sp = side(px, py)
    spins = 0
    steps = 0
    while steps < budget:
        steps += 1
        wall_dir = (d + turn_wall) % 4
        nxt = c + off[wall_dir]
        if cells[nxt]:
            d = wall_dir
        else:
            nxt = c + off[d]
            if not cells[nxt]:
                d = (d + turn_away) % 4
                spins += 1
                if spins >= 4:
                    return Trace(path, None, None, False, crossings, "trapped", steps)
                key = c * 4 + d
                if key in seen:
                    return Trace(path, None, None, True, crossings, "unreachable", steps)
                seen[key] = len(path) - 1
                continue
        spins = 0
        c = nxt
        path.append(c)
        qx, qy = centre(c)
        sq = side(qx, qy)
        if c in goal_near:
            crossings.append((len(path) - 1, 1.0, ml.b))
            if stop_at_leave:
                return Trace(path, len(path) - 1, ml.b, False, crossings, "left", steps)
        elif (sp > 0.0 >= sq) or (sp < 0.0 <= sq) or (sq == 0.0 and sp != 0.0):
            lam = sp / (sp - sq) if sp != sq else 1.0
            xx, xy_ = px + lam * (qx - px), py + lam * (qy - py)
            t = ((xx - ax) * dx + (xy_ - ay) * dy) / den
            if t_min < t <= t_max and _open_towards_goal(grid, xx, xy_, ux, uy, res, t, length):
                crossings.append((len(path) - 1, t, (xx, xy_)))
                if stop_at_leave:
                    return Trace(path, len(path) - 1, (xx, xy_), False, crossings, "left", steps)
        px, py, sp = qx, qy, sq
        if edge[c]:
            return Trace(path, None, None, False, crossings, "edge", steps)
        key = c * 4 + d
        if key in seen:
            return Trace(path, None, None, True, crossings, "unreachable", steps)
        seen[key] = len(path) - 1
    return Trace(path, None, None, False, crossings, "budget", steps)


def _open_towards_goal(grid: FollowGrid, x: float, y: float, ux: float, uy: float, res: float, t: float, length: float) -> bool:
    """Whether the vehicle at ``(x, y)`` on the M-line can sail on towards the goal."""
    if t >= 1.0 - 1e-9 or length * (1.0 - t) < res:
        return True
    step = min(res, length * (1.0 - t))
    return grid.free_at(x, y) and grid.free_at(x + ux * step, y + uy * step)
