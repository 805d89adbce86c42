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
import numpy.typing as npt

from usvplan.errors import SimulationFault
from usvplan.geometry import XY, Mask, bearing_deg
from usvplan.grid.line import SegmentCells, segment_cells, segment_clear_cells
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

    def free_rc(self, row: int, col: int) -> bool:
        """Whether cell ``(row, col)`` is on the grid and free."""
        return 0 <= row < self.spec.rows and 0 <= col < self.spec.cols and bool(self.mask[row, col])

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
    The caller makes sure ``start`` is in a free cell (:meth:`FollowGrid.free_at`).

    Raises
    ------
    SimulationFault
        When it is not: a bug in the caller, not a user's mistake.
    """
    sc = segment_cells(grid.spec, start, mline.b)
    blocked = _blocked_steps(grid, sc)
    if not blocked.any():
        return None
    j = int(np.argmax(blocked))
    if j == 0:
        return _hit_at_start(grid, mline, start, leg, sc)
    seg = MLine(start, mline.b)
    if sc.corner[j]:
        (r1, c1), (r2, c2) = sc.side_cells(j)
        f1, f2 = grid.free_rc(r1, c1), grid.free_rc(r2, c2)
        if not (f1 and f2):
            h_rc = (int(sc.rows[j - 1]), int(sc.cols[j - 1]))
            b_rc = (r1, c1) if not f1 else (r2, c2)
            t_seg = float((sc.t0[j - 1] + sc.t1[j - 1]) / 2.0)
        else:
            # Both corner cells free, the next main cell blocked: the vehicle
            # reaches the corner point and stands in a corner cell beside it.
            h_rc, b_rc = (r1, c1), (int(sc.rows[j]), int(sc.cols[j]))
            t_seg = float(sc.t0[j])
    else:
        h_rc, b_rc = (int(sc.rows[j - 1]), int(sc.cols[j - 1])), (int(sc.rows[j]), int(sc.cols[j]))
        t_seg = float((sc.t0[j - 1] + sc.t1[j - 1]) / 2.0)
    p = seg.point(t_seg)
    return Hit(
        mline=mline,
        point=into_cell(grid, p, grid.index(*h_rc)),
        t=mline.t(p),
        cell=grid.index(*h_rc),
        blocked=grid.index(*b_rc),
        direction=_DIRECTIONS[(b_rc[0] - h_rc[0], b_rc[1] - h_rc[1])],
        leg=leg,
        t_from=mline.t(start),
    )


def _blocked_steps(grid: FollowGrid, sc: SegmentCells) -> npt.NDArray[np.bool_]:
    """For each main cell of a segment: blocked, or reached through a corner beside a blocked cell."""
    spec = grid.spec
    inside = spec.contains_rc(sc.rows, sc.cols)
    ok = inside & grid.mask[np.clip(sc.rows, 0, spec.rows - 1), np.clip(sc.cols, 0, spec.cols - 1)]
    bad_corner = np.zeros_like(ok)
    for i in np.flatnonzero(sc.corner):
        (r1, c1), (r2, c2) = sc.side_cells(int(i))
        bad_corner[i] = not (grid.free_rc(r1, c1) and grid.free_rc(r2, c2))
    return ~ok | bad_corner


def _hit_at_start(grid: FollowGrid, mline: MLine, start: XY, leg: int, sc: SegmentCells) -> Hit:
    """The hit when the very first cell of the way is blocked.

    The start is on a cell boundary, in a free cell by the point rule, and
    the segment leaves through the blocked neighbour: a hit at once.
    """
    own = grid.cell_of(*start) if grid.free_at(*start) else -1
    first = grid.index(int(sc.rows[0]), int(sc.cols[0])) if grid.spec.contains_rc(sc.rows[0], sc.cols[0]) else -1
    if own >= 0 and first >= 0 and own != first:
        orow, ocol = grid.rc(own)
        step = (int(sc.rows[0]) - orow, int(sc.cols[0]) - ocol)
        if step in _DIRECTIONS:
            t = mline.t(start)
            return Hit(mline=mline, point=start, t=t, cell=own, blocked=first, direction=_DIRECTIONS[step], leg=leg, t_from=t)
    raise SimulationFault("the vehicle found itself in a blocked cell")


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
        Stop where the Bug2 leave rule first holds (the follower crosses the
        M-line closer to the goal than the hit, with the way on open); else
        follow until the loop closes, recording every such crossing.
    stop_at_edge
        Stop (``"edge"``) at the grid's edge: a wall, not an obstacle to go
        round, so the caller turns back.
    first_exit
        Leave only where the M-line comes out of the obstacle met (the hit's
        ``t_exit``, within a cell and a half), so no reachable stretch of it
        is skipped.
    """
    cells, off, cols, edge = grid.cells, grid.offsets, grid.cols, grid.edge if stop_at_edge else bytearray(len(grid.cells))
    res, west, north = grid.spec.resolution, grid.spec.west, grid.spec.north
    rule, goal_near = _LeaveRule.of(grid, hit, first_exit), _goal_cells(grid, hit.mline.b)
    side = rule.side
    turn_wall = -1 if hand == "right" else 1  # towards the wall; away is the opposite
    c, d = hit.cell, start_direction(hit.direction, hand)
    path, seen = [c], {c * 4 + d: 0}
    crossings: list[tuple[int, float, XY]] = []
    px, py = grid.centre(c)
    sp = side(px, py)
    spins = steps = 0
    while steps < budget:
        steps += 1
        wall_dir = (d + turn_wall) % 4
        if cells[c + off[wall_dir]]:
            d, spins = wall_dir, 0
        elif cells[c + off[d]]:
            spins = 0
        else:
            d = (d - turn_wall) % 4
            spins += 1
            if spins >= 4:
                return Trace(path, None, None, False, crossings, "trapped", steps)
        if not spins:
            c += off[d]
            path.append(c)
            rr, cc = divmod(c, cols)
            qx, qy = west + (cc + 0.5) * res, north - (rr + 0.5) * res
            sq = side(qx, qy)
            at: tuple[float, XY] | None = None
            if c in goal_near:
                at = (1.0, hit.mline.b)
            elif (sp > 0.0 >= sq) or (sp < 0.0 <= sq) or (sq == 0.0 and sp != 0.0):
                at = rule.leave(px, py, sp, qx, qy, sq)
            if at is not None:
                crossings.append((len(path) - 1, at[0], at[1]))
                if stop_at_leave:
                    return Trace(path, len(path) - 1, at[1], False, crossings, "left", steps)
            px, py, sp = qx, qy, sq
            if edge[c]:
                return Trace(path, None, None, False, crossings, "edge", steps)
        if c * 4 + d in seen:
            return Trace(path, None, None, True, crossings, "unreachable", steps)
        seen[c * 4 + d] = len(path) - 1
    return Trace(path, None, None, False, crossings, "budget", steps)


def _goal_cells(grid: FollowGrid, goal: XY) -> set[int]:
    """The goal's cell and its free 4-neighbours, if the goal's cell is free.

    Reaching one ends the bypass at the goal: a goal at the edge of the
    water may be met before any crossing of the M-line short of it.
    """
    s = grid.spec
    gr = math.floor((s.north - goal[1]) / s.resolution)
    gc = math.floor((goal[0] - s.west) / s.resolution)
    if not (0 <= gr < s.rows and 0 <= gc < s.cols and grid.cells[gr * grid.cols + gc]):
        return set()
    g = gr * grid.cols + gc
    return {g} | {g + o for o in grid.offsets if grid.cells[g + o]}


@dataclass(frozen=True)
class _LeaveRule:
    """The M-line as the follower checks it: which side a cell centre is on, and where it may leave.

    A crossing counts when it lies beyond the hit point (by half a cell),
    no farther than ``t_max`` (the goal, or the M-line's exit from the
    obstacle with ``first_exit``), and the way on towards the goal is open.
    """

    grid: FollowGrid
    ax: float
    ay: float
    dx: float
    dy: float
    length: float
    ux: float
    uy: float
    t_min: float
    t_max: float

    @classmethod
    def of(cls, grid: FollowGrid, hit: Hit, first_exit: bool) -> _LeaveRule:
        res = grid.spec.resolution
        (ax, ay), (bx, by) = hit.mline.a, hit.mline.b
        dx, dy = bx - ax, by - ay
        length = math.hypot(dx, dy)
        ux, uy = (dx / length, dy / length) if length > 0 else (0.0, 0.0)
        # Crossings of the line's extension beyond the goal are not on the M-line.
        t_max = 1.0 + 1e-9
        if first_exit and hit.t_exit < 1.0:
            t_max = min(t_max, hit.t_exit + 1.5 * res / max(length, res))
        t_min = hit.t + 0.5 * res / max(length, res)
        return cls(grid, ax, ay, dx, dy, length, ux, uy, t_min, t_max)

    def side(self, x: float, y: float) -> float:
        """Signed distance of ``(x, y)`` from the line, metres (positive to the left)."""
        return (y - self.ay) * self.ux - (x - self.ax) * self.uy

    def leave(self, px: float, py: float, sp: float, qx: float, qy: float, sq: float) -> tuple[float, XY] | None:
        """The leave point where the step from ``p`` (side ``sp``) to ``q`` (side ``sq``), which crosses the line, may leave."""
        lam = sp / (sp - sq) if sp != sq else 1.0
        x, y = px + lam * (qx - px), py + lam * (qy - py)
        den = self.length * self.length if self.length > 0 else 1.0
        t = ((x - self.ax) * self.dx + (y - self.ay) * self.dy) / den
        if not (self.t_min < t <= self.t_max):
            return None
        if not _open_towards_goal(self.grid, x, y, self.ux, self.uy, self.grid.spec.resolution, t, self.length):
            return None
        return t, (x, y)


def _open_towards_goal(grid: FollowGrid, x: float, y: float, ux: float, uy: float, res: float, t: float, length: float) -> bool:
    """Whether the vehicle at ``(x, y)`` on the M-line can sail on towards the goal."""
    if t >= 1.0 - 1e-9 or length * (1.0 - t) < res:
        return True
    step = min(res, length * (1.0 - t))
    return grid.free_at(x, y) and grid.free_at(x + ux * step, y + uy * step)
