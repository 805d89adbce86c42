"""Cells a straight segment passes through (the supercover), vectorised.

A vehicle sailing straight from ``p`` to ``q`` is in every cell the segment
touches. The cells are found from the parameters ``t`` at which the segment
crosses the grid's vertical and horizontal lines: between two consecutive
crossings it is inside one cell. Where it crosses a vertical and a
horizontal line at once it passes exactly through a cell corner; the two
cells that only touch that corner are returned as *side cells* of that step,
so a caller can refuse a passage between two diagonal obstacles.

Consecutive main cells are 4-neighbours except at corner steps, where they
are diagonal neighbours and the two side cells are 4-neighbours of both.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from usvplan.grid.spec import GridSpec

_EPS = 1e-9


@dataclass(frozen=True)
class SegmentCells:
    """Cells of a segment, in order from ``p`` to ``q``.

    Attributes
    ----------
    rows, cols
        Main cells, ``(n,)`` each.
    t0, t1
        Segment parameters (0 at ``p``, 1 at ``q``) where it enters and
        leaves each main cell.
    corner
        ``(n,)`` bool: the step from main cell ``i - 1`` to ``i`` passes
        through a corner (diagonal step); ``corner[0]`` is False.
    """

    rows: npt.NDArray[np.int64]
    cols: npt.NDArray[np.int64]
    t0: npt.NDArray[np.float64]
    t1: npt.NDArray[np.float64]
    corner: npt.NDArray[np.bool_]

    def __len__(self) -> int:
        return int(self.rows.size)

    def side_cells(self, i: int) -> tuple[tuple[int, int], tuple[int, int]]:
        """The two cells touching the corner between main cells ``i - 1`` and ``i``."""
        r0, c0 = int(self.rows[i - 1]), int(self.cols[i - 1])
        r1, c1 = int(self.rows[i]), int(self.cols[i])
        return (r0, c1), (r1, c0)


def segment_cells(spec: GridSpec, p: tuple[float, float], q: tuple[float, float]) -> SegmentCells:
    """The supercover of the segment ``p -> q`` (metres, local CRS) on the grid.

    Cells may lie off the grid (negative or too large indices); callers
    check with :meth:`GridSpec.contains_rc`.
    """
    res = spec.resolution
    # Work in cell units with the origin at the grid's north-west corner:
    # u grows east (columns), v grows south (rows).
    u0 = (p[0] - spec.west) / res
    v0 = (spec.north - p[1]) / res
    u1 = (q[0] - spec.west) / res
    v1 = (spec.north - q[1]) / res
    du, dv = u1 - u0, v1 - v0
    ts = [np.array([0.0, 1.0])]
    for w0, w1, dw in ((u0, u1, du), (v0, v1, dv)):
        if abs(dw) > _EPS:
            lo, hi = sorted((w0, w1))
            cross = (np.arange(np.floor(lo) + 1.0, np.ceil(hi)) - w0) / dw
            ts.append(cross if dw > 0 else cross[::-1])
    # Sorted runs: a stable (merge) sort joins them in linear time; duplicates go with the merge below.
    t = np.sort(np.concatenate(ts), kind="stable")
    # Merge crossings closer than rounding: that is a corner.
    keep = np.concatenate([[True], np.diff(t) > _EPS])
    t = t[keep]
    if t.size < 2:
        t = np.array([0.0, 1.0])
    mid = (t[:-1] + t[1:]) / 2.0
    cols = np.floor(u0 + mid * du).astype(np.int64)
    rows = np.floor(v0 + mid * dv).astype(np.int64)
    step_r = np.abs(np.diff(rows))
    step_c = np.abs(np.diff(cols))
    corner = np.concatenate([[False], (step_r + step_c) == 2])
    return SegmentCells(rows=rows, cols=cols, t0=t[:-1], t1=t[1:], corner=corner)


def segment_clear(spec: GridSpec, free: npt.NDArray[np.bool_], p: tuple[float, float], q: tuple[float, float]) -> bool:
    """Whether every cell the segment touches (corner cells included) is free."""
    sc = segment_cells(spec, p, q)
    inside = spec.contains_rc(sc.rows, sc.cols)
    if not inside.all() or not free[sc.rows, sc.cols].all():
        return False
    for i in np.flatnonzero(sc.corner):
        for r, c in sc.side_cells(int(i)):
            if not (0 <= r < spec.rows and 0 <= c < spec.cols) or not free[r, c]:
                return False
    return True


def segment_clear_cells(
    cells: bytearray, rows: int, cols: int, west: float, north: float, res: float, p: tuple[float, float], q: tuple[float, float]
) -> bool:
    """:func:`segment_clear` on a flat byte grid, stepping cell by cell (Amanatides-Woo).

    The short segments of a route simplification cost a few microseconds
    this way, against tens for the vectorised supercover.
    """
    u0 = (p[0] - west) / res
    v0 = (north - p[1]) / res
    u1 = (q[0] - west) / res
    v1 = (north - q[1]) / res
    c = math.floor(u0)
    r = math.floor(v0)
    c_end = math.floor(u1)
    r_end = math.floor(v1)

    def free(rr: int, cc: int) -> bool:
        return 0 <= rr < rows and 0 <= cc < cols and bool(cells[rr * cols + cc])

    if not free(r, c):
        return False
    step_c, t_max_x, t_dx = _axis_steps(u0, u1 - u0, c)
    step_r, t_max_y, t_dy = _axis_steps(v0, v1 - v0, r)
    for _ in range(abs(c_end - c) + abs(r_end - r) + 2):
        if r == r_end and c == c_end:
            return True
        if abs(t_max_x - t_max_y) < 1e-12:
            if t_max_x > 1.0:
                return True
            # Through a corner: both cells beside it must be free too.
            if not (free(r, c + step_c) and free(r + step_r, c)):
                return False
            c += step_c
            r += step_r
            t_max_x += t_dx
            t_max_y += t_dy
        elif t_max_x < t_max_y:
            if t_max_x > 1.0:
                return True
            c += step_c
            t_max_x += t_dx
        else:
            if t_max_y > 1.0:
                return True
            r += step_r
            t_max_y += t_dy
        if not free(r, c):
            return False
    return True


def _axis_steps(u0: float, du: float, cell: int) -> tuple[int, float, float]:
    """Along one axis: the cell step, the parameter of the first cell boundary crossed, and the parameter per cell."""
    if du > 0:
        return 1, (cell + 1 - u0) / du, 1.0 / du
    if du < 0:
        return -1, (u0 - cell) / -du, -1.0 / du
    return 0, math.inf, math.inf


def reentry(spec: GridSpec, mask: npt.NDArray[np.bool_], p: tuple[float, float], q: tuple[float, float]) -> tuple[bool, float | None]:
    """Where the segment ``p -> q`` comes back into ``mask`` after first leaving it.

    Returns ``(left, t)``: whether the segment leaves ``mask`` at all, and the
    segment parameter (0 at ``p``, 1 at ``q``) of the first cell back in it
    after that, or ``None`` when it never comes back. Cells off the grid are
    out of ``mask``.
    """
    sc = segment_cells(spec, p, q)
    inside = spec.contains_rc(sc.rows, sc.cols)
    ok = np.zeros(len(sc), dtype=bool)
    idx = np.flatnonzero(inside)
    ok[idx] = mask[sc.rows[idx], sc.cols[idx]]
    out = np.flatnonzero(~ok)
    if not len(out):
        return False, None
    back = np.flatnonzero(ok[out[0] :])
    if not len(back):
        return True, None
    return True, float(sc.t0[int(out[0] + back[0])])
