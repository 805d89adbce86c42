"""The navigable water cut into boustrophedon cells along the lane lines (a cell decomposition at lane resolution).

Each lane line of the pattern's frame is cut into *stretches* of navigable
water inside the search area. Where a small charted obstacle (an islet, a
rock) lies across a line between two stretches, the global plan goes round
it itself, by the shortest way through the navigable water: when that way
is at most one track spacing longer than the crossing (and the crossing at
most four spacings), the two stretches are one, with a planned *detour*.
Else the line is cut there.

Stretches on neighbouring lines are *linked* when they overlap along the
lines and the vehicle can turn from one to the other at both ends by a
short way (at most half again the straight turn plus half a spacing). A
*cell* is a run of stretches on consecutive lines, each linked to exactly
one on the next line and that one to it alone: the boustrophedon cells of
the water (Choset's decomposition, its critical points found where that
one-to-one linking breaks). A cell is swept lane after lane, turning at
alternate ends; cells are ordered by :mod:`usvplan.order`.

Frames: metres in the local CRS; ``t`` is the distance along the lanes'
direction, ``s`` across it (see :class:`usvplan.sweep.frame.Frame`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from usvplan.geometry import XY, Mask, Points, length
from usvplan.grid.line import segment_cells
from usvplan.grid.paths import PathFinder
from usvplan.grid.spec import GridSpec
from usvplan.sweep.frame import Frame, off_grid_line
from usvplan.world import GridWorld

#: A mask flattened in row-major order.
FlatMask = npt.NDArray[np.bool_]

#: A detour round an obstacle across a line is planned when it costs at most this many spacings more than the crossing...
DETOUR_EXTRA_SPACINGS = 0.0
#: ...and the crossing is at most this many spacings long.
DETOUR_MAX_GAP_SPACINGS = 4.0


@dataclass(frozen=True)
class Detour:
    """A planned way round an obstacle across a lane, from ``t0`` to ``t1`` along it (``path`` includes both ends, on the line)."""

    t0: float
    t1: float
    path: Points


@dataclass(frozen=True)
class Stretch:
    """A lane line's stretch of navigable water inside the area.

    Attributes
    ----------
    line
        1-based number of the lane line across the pattern.
    s
        The line's offset across the frame, metres (absolute: points are ``frame.point(s, t)``).
    t0, t1
        Where the stretch begins and ends along the line, metres.
    detours
        The planned ways round the obstacles across it, in order.
    """

    line: int
    s: float
    t0: float
    t1: float
    detours: tuple[Detour, ...] = ()

    def end(self, frame: Frame, at_t1: bool) -> XY:
        """The stretch's end point at ``t1`` (or ``t0``), metres."""
        return frame.point(self.s, self.t1 if at_t1 else self.t0)

    def points(self, frame: Frame, forward: bool) -> Points:
        """The stretch as sailed, detours included, from ``t0`` to ``t1`` (or back)."""
        out = [np.array([frame.point(self.s, self.t0)])]
        for d in self.detours:
            out.append(d.path)
        out.append(np.array([frame.point(self.s, self.t1)]))
        pts = np.vstack(out)
        return pts if forward else pts[::-1]


@dataclass(frozen=True)
class Cell:
    """A boustrophedon cell: stretches on consecutive lines and the turns between them.

    Attributes
    ----------
    stretches
        One stretch per line, in line order.
    turns_t0, turns_t1
        The ways between stretch ``i`` and ``i + 1`` at their ``t0`` (or
        ``t1``) ends, from ``i`` to ``i + 1``.
    """

    stretches: tuple[Stretch, ...]
    turns_t0: tuple[Points, ...]
    turns_t1: tuple[Points, ...]

    @property
    def lanes(self) -> int:
        """Number of lanes."""
        return len(self.stretches)

    def corners(self, frame: Frame) -> tuple[XY, XY, XY, XY]:
        """Where the cell can be entered or left: first line at ``t0`` and ``t1``, last line at ``t0`` and ``t1``."""
        first, last = self.stretches[0], self.stretches[-1]
        return first.end(frame, False), first.end(frame, True), last.end(frame, False), last.end(frame, True)

    def sweep(self, frame: Frame, from_last: bool, at_t1: bool) -> list[tuple[str, int, Points]]:
        """The cell sailed from its first (or last) line, beginning at the ``t1`` (or ``t0``) end.

        Returns ``(kind, index, points)`` pieces in order: ``"lane"`` with the
        stretch's index, then ``"turn"`` to the next, alternating ends.
        """
        order = list(range(self.lanes))[::-1] if from_last else list(range(self.lanes))
        out: list[tuple[str, int, Points]] = []
        forward = not at_t1
        for m, i in enumerate(order):
            out.append(("lane", i, self.stretches[i].points(frame, forward)))
            if m + 1 < len(order):
                j = order[m + 1]
                lo = min(i, j)
                turn = (self.turns_t1 if forward else self.turns_t0)[lo]
                out.append(("turn", lo, turn if j > i else turn[::-1]))
            forward = not forward
        return out


def stretches(
    world: GridWorld, frame: Frame, finder: PathFinder, spacing_m: float, turnable: Mask | None = None
) -> list[list[Stretch]]:
    """Every lane line's stretches of navigable water inside the area, small obstacles bridged by detours.

    With ``turnable`` (where the vehicle can turn back:
    :func:`usvplan.grid.dilate.turnable`), each run ends where its end
    cells are turnable: a run is cut back from a narrow end, and left out
    where it has no turnable cell, but goes on straight through a narrow
    passage between its ends.
    """
    out: list[list[Stretch]] = []
    axis_aligned = abs(((frame.base_bearing + 45.0) % 90.0) - 45.0) < 1e-9
    # Flat, so that a line's cells are one gather each (the grid is far bigger than the caches).
    ok = world.navigable_in_area.ravel()
    nav = world.navigable.ravel()
    turn = turnable.ravel() if turnable is not None else None
    for line_no, off in enumerate(frame.offsets, start=1):
        s = frame.s_min + off
        if axis_aligned:
            s = off_grid_line(s, frame.n[0], frame.n[1], world.spec)
        runs = _runs(world.spec, ok, nav, frame, s, turn)
        out.append(_bridged(runs, line_no, s, frame, finder, spacing_m))
    return out


def _runs(
    spec: GridSpec, ok_flat: FlatMask, nav_flat: FlatMask, frame: Frame, s: float, turn_flat: FlatMask | None = None
) -> list[tuple[float, float]]:
    """``(t0, t1)`` of the line's runs of navigable water in the area.

    Over the cells the line touches (its supercover, corners included), so
    that a run sailed straight never clips a cell that is not navigable; the
    ends lie a hair inside the run's end cells. ``ok_flat`` is the navigable
    water in the area, ``nav_flat`` all navigable water, ``turn_flat``
    (optional) where the vehicle can turn back: each run is cut back to its
    first and last such cells. All flattened.
    """
    a, b = frame.point(s, frame.t_lo), frame.point(s, frame.t_hi)
    sc = segment_cells(spec, a, b)
    ok = _flat_at(spec, ok_flat, sc.rows, sc.cols)
    # A corner step beside a blocked cell is not sailable: the run breaks there.
    joined = np.concatenate([[False], ok[1:] & ok[:-1]])
    k = np.flatnonzero(sc.corner)
    if len(k):
        joined[k] &= _flat_at(spec, nav_flat, sc.rows[k - 1], sc.cols[k]) & _flat_at(spec, nav_flat, sc.rows[k], sc.cols[k - 1])
    span = frame.t_hi - frame.t_lo
    eps = 1e-6 * spec.resolution
    # A run starts at an ok cell not joined to the one before, and ends at one the next is not joined to.
    starts = np.flatnonzero(ok & ~joined)
    ends = np.flatnonzero(ok & ~np.concatenate([joined[1:], [False]]))
    if turn_flat is not None:
        starts, ends = _turnable_ends(starts, ends, _flat_at(spec, turn_flat, sc.rows, sc.cols))
    t0 = frame.t_lo + sc.t0[starts] * span + eps
    t1 = frame.t_lo + sc.t1[ends] * span - eps
    keep = t1 - t0 >= spec.resolution
    return [(float(a), float(b)) for a, b in zip(t0[keep], t1[keep])]


def _turnable_ends(
    starts: npt.NDArray[np.int64], ends: npt.NDArray[np.int64], turn: FlatMask
) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64]]:
    """Each run ``starts[k]..ends[k]`` (indices along the line) cut back to its first and last ``turn`` cells; runs with none left out."""
    where = np.flatnonzero(turn)
    # The first turnable index at or after each start, and the last at or before each end.
    first = np.searchsorted(where, starts, side="left")
    last = np.searchsorted(where, ends, side="right") - 1
    has = (first < len(where)) & (last >= 0)
    first_at = where[np.minimum(first, len(where) - 1)] if len(where) else starts
    last_at = where[np.maximum(last, 0)] if len(where) else ends
    keep = has & (first_at <= ends) & (last_at >= starts) & (first_at <= last_at)
    return first_at[keep], last_at[keep]


def _flat_at(spec: GridSpec, flat: FlatMask, rows: npt.NDArray[np.int64], cols: npt.NDArray[np.int64]) -> FlatMask:
    """``flat`` at cells ``(rows, cols)``, False off the grid."""
    inside = spec.contains_rc(rows, cols)
    idx = np.where(inside, rows * spec.cols + cols, 0)
    return inside & flat[idx]


def _bridged(
    runs: list[tuple[float, float]], line: int, s: float, frame: Frame, finder: PathFinder, spacing_m: float
) -> list[Stretch]:
    """The runs as stretches, neighbours joined where a short planned detour goes round what lies between."""
    out: list[Stretch] = []
    for t0, t1 in runs:
        if out:
            prev = out[-1]
            gap = t0 - prev.t1
            detour = None
            p, q = frame.point(s, prev.t1), frame.point(s, t0)
            if gap <= DETOUR_MAX_GAP_SPACINGS * spacing_m and DETOUR_EXTRA_SPACINGS > 0:
                detour = finder.path(p, q, max_length_m=gap + DETOUR_EXTRA_SPACINGS * spacing_m)
            elif gap <= DETOUR_MAX_GAP_SPACINGS * spacing_m and finder.grid.clear(p, q):
                detour = np.array([p, q])
            if detour is not None and length(detour) <= gap + DETOUR_EXTRA_SPACINGS * spacing_m:
                out[-1] = Stretch(line, s, prev.t0, t1, prev.detours + (Detour(prev.t1, t0, detour),))
                continue
        out.append(Stretch(line, s, t0, t1))
    return out


def decompose(lines: list[list[Stretch]], frame: Frame, finder: PathFinder, spacing_m: float) -> list[Cell]:
    """The boustrophedon cells of the stretches (see the module's description)."""
    succ: dict[tuple[int, int], list[int]] = {}
    pred: dict[tuple[int, int], list[int]] = {}
    turns: dict[tuple[int, int, int], tuple[Points, Points]] = {}
    for k in range(len(lines) - 1):
        for i, a in enumerate(lines[k]):
            for j, b in enumerate(lines[k + 1]):
                if min(a.t1, b.t1) <= max(a.t0, b.t0):
                    continue
                pair = _turns(a, b, frame, finder, spacing_m)
                if pair is None:
                    continue
                succ.setdefault((k, i), []).append(j)
                pred.setdefault((k + 1, j), []).append(i)
                turns[(k, i, j)] = pair
    cells: list[Cell] = []
    started: set[tuple[int, int]] = set()
    for k, line in enumerate(lines):
        for i in range(len(line)):
            if (k, i) in started:
                continue
            chain = [(k, i)]
            while True:
                ck, ci = chain[-1]
                nxt = succ.get((ck, ci), [])
                if len(nxt) != 1 or len(pred.get((ck + 1, nxt[0]), [])) != 1:
                    break
                chain.append((ck + 1, nxt[0]))
            started.update(chain)
            pairs = [turns[(ck, ci, chain[m + 1][1])] for m, (ck, ci) in enumerate(chain[:-1])]
            cells.append(
                Cell(
                    stretches=tuple(lines[ck][ci] for ck, ci in chain),
                    turns_t0=tuple(p[0] for p in pairs),
                    turns_t1=tuple(p[1] for p in pairs),
                )
            )
    return cells


def _turns(a: Stretch, b: Stretch, frame: Frame, finder: PathFinder, spacing_m: float) -> tuple[Points, Points] | None:
    """The short ways from ``a`` to ``b`` at their ``t0`` ends and at their ``t1`` ends, or ``None`` when one is long."""
    out = []
    for at_t1 in (False, True):
        p, q = a.end(frame, at_t1), b.end(frame, at_t1)
        longest = 1.5 * math.dist(p, q) + 0.5 * spacing_m
        way = _square_turn(a, b, frame, finder, at_t1)
        if way is None:
            way = finder.path(p, q, max_length_m=longest)
        if way is None or length(way) > longest:
            return None
        out.append(way)
    return out[0], out[1]


def _square_turn(a: Stretch, b: Stretch, frame: Frame, finder: PathFinder, at_t1: bool) -> Points | None:
    """The turn from ``a``'s end to ``b``'s straight, or along the longer stretch to the other's end then across.

    The second way sails a piece of a lane twice but needs no search: where
    a coast runs slantwise to the lanes and bulges, it is the usual turn.
    """
    p, q = a.end(frame, at_t1), b.end(frame, at_t1)
    grid = finder.grid
    if grid.clear(p, q):
        return np.array([p, q])
    ta, tb = (a.t1, b.t1) if at_t1 else (a.t0, b.t0)
    # The corner lies on the stretch that reaches farther out at this end.
    further_a = ta > tb if at_t1 else ta < tb
    corner = frame.point(a.s, tb) if further_a else frame.point(b.s, ta)
    if grid.free_at(*corner) and grid.clear(p, corner) and grid.clear(corner, q):
        return np.array([p, corner, q])
    return None
