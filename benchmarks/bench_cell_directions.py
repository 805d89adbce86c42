"""Per-cell lane directions, measured against one direction for the whole area (issue 9).

Issue 9 allowed that "a cell may take its own direction where that saves
turns or length (measure it)". This measures it on the GSHHG/OSM test
worlds (S = 283 m, 20 m cells, safety 20 m), in each of the two directions
the layout lays in full:

1. the boustrophedon cells of the direction's stretches
   (:func:`usvplan.sweep.cells.decompose`) each take the navigable water
   nearest their stretches (a cell of the grid belongs to the stretch of
   its lane line nearest along the line);
2. a cell of at least ``--min-lanes`` lanes is laid again in each of 18
   directions, on its own lattice; where the layout's own estimate (the
   stretches' length plus 1.5 S for each stretch) of the best of them is
   below ``--gain`` times the cell's own, the cell takes that direction,
   and neighbouring cells taking the same direction are laid as one;
3. every stretch of both kinds is toured together, with the same gap rounds
   as the default (:func:`usvplan.sweep.layout._toured`).

Lengths are as laid (before the simulation and smoothing); ``coverage`` is
the laid route's, of the water within its footprint of the navigable water.

Usage::

    python benchmarks/bench_cell_directions.py                  # fjord, harbour, adriatic, skerry
    python benchmarks/bench_cell_directions.py --worlds fjord --gain 0.85 --min-lanes 3

Figures are quoted in ``docs/benchmarks.md`` (issue 9).
"""

from __future__ import annotations

import argparse

import numpy as np
import numpy.typing as npt
import shapely
from layout_worlds import S, layout_world

from usvplan.geometry import Mask
from usvplan.grid.paths import PathFinder
from usvplan.sweep import SweepParams
from usvplan.sweep import layout as L
from usvplan.sweep.cells import Cell, Stretch, decompose, stretches
from usvplan.sweep.frame import Frame, frame_for
from usvplan.sweep.layout import lay_estimate
from usvplan.world import GridWorld

BEARINGS = tuple(float(b) for b in np.arange(0.0, 180.0, 10.0))


class _Water:
    """The grid world's navigable water with the lanes confined to ``mask`` (what :func:`stretches` reads)."""

    def __init__(self, world: GridWorld, mask: Mask) -> None:
        self.spec, self.navigable, self.navigable_in_area = world.spec, world.navigable, mask


def _centres(world: GridWorld) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64], npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    r, c = np.nonzero(world.navigable_in_area)
    rows, cols, s = r.astype(np.int64), c.astype(np.int64), world.spec
    return rows, cols, (s.west + (cols + 0.5) * s.resolution).astype(np.float64), (s.north - (rows + 0.5) * s.resolution).astype(np.float64)


def _frame(world: GridWorld, bearing: float, xs: npt.NDArray[np.float64], ys: npt.NDArray[np.float64]) -> Frame:
    """The pattern's frame (grid bearing ``bearing``) over the cells centred at ``xs, ys``: their hull, half a cell wider."""
    cells = shapely.MultiPoint(np.column_stack([xs, ys])).convex_hull.buffer(world.spec.resolution / 2.0)
    return frame_for(cells, SweepParams(spacing_m=S, angle_deg=bearing))


def _cell_of_centres(frame: Frame, lines: list[list[Stretch]], cells: list[Cell], xs: npt.NDArray[np.float64], ys: npt.NDArray[np.float64]) -> npt.NDArray[np.int64]:
    """Each navigable cell's boustrophedon cell: that of the nearest stretch on its lane line (-1: none)."""
    owner = {(st.line, st.t0): k for k, c in enumerate(cells) for st in c.stretches}
    s, t = xs * frame.n[0] + ys * frame.n[1], xs * frame.u[0] + ys * frame.u[1]
    line_s = np.array([frame.s_min + o for o in frame.offsets])
    line = np.searchsorted((line_s[1:] + line_s[:-1]) / 2.0, s)
    out = np.full(len(xs), -1, dtype=np.int64)
    for k, sts in enumerate(lines):
        sel = np.flatnonzero(line == k)
        if len(sel) and sts:
            off = np.stack([np.maximum(np.maximum(st.t0 - t[sel], t[sel] - st.t1), 0.0) for st in sts])
            out[sel] = np.array([owner[(st.line, st.t0)] for st in sts])[off.argmin(axis=0)]
    return out


def _mask(world: GridWorld, rows: npt.NDArray[np.int64], cols: npt.NDArray[np.int64]) -> Mask:
    m = np.zeros(world.spec.shape, dtype=bool)
    m[rows, cols] = True
    return m


def _choices(world: GridWorld, finder: PathFinder, cells: list[Cell], label: npt.NDArray[np.int64], args: argparse.Namespace) -> dict[int, float]:
    """The cells that take another direction, and its bearing."""
    rows, cols, xs, ys = _centres(world)
    out = {}
    for k, cell in enumerate(cells):
        sel = np.flatnonzero(label == k)
        if cell.lanes < args.min_lanes or not len(sel):
            continue
        own = lay_estimate([list(cell.stretches)], S)
        water = _Water(world, _mask(world, rows[sel], cols[sel]))
        est = {b: lay_estimate(stretches(water, _frame(world, b, xs[sel], ys[sel]), finder, S), S) for b in BEARINGS}  # type: ignore[arg-type]
        best = min(est, key=lambda b: est[b])
        if est[best] < args.gain * own:
            out[k] = best
    return out


def _groups(world: GridWorld, label: npt.NDArray[np.int64], choice: dict[int, float]) -> list[list[int]]:
    """The chosen cells, those of one bearing that touch on the grid joined."""
    rows, cols, _, _ = _centres(world)
    img = np.full(world.spec.shape, -1, dtype=np.int64)
    img[rows, cols] = label
    parent = {k: k for k in choice}

    def root(k: int) -> int:
        while parent[k] != k:
            k = parent[k]
        return k

    for dr, dc in ((0, 1), (1, 0)):
        a, b = img[: img.shape[0] - dr, : img.shape[1] - dc], img[dr:, dc:]
        touch = (a != b) & (a >= 0) & (b >= 0)
        for p, q in set(zip(a[touch].tolist(), b[touch].tolist())):
            if p in choice and q in choice and choice[p] == choice[q]:
                parent[root(p)] = root(q)
    out: dict[int, list[int]] = {}
    for k in choice:
        out.setdefault(root(k), []).append(k)
    return list(out.values())


def _per_cell_pieces(world: GridWorld, finder: PathFinder, frame: Frame, lines: list[list[Stretch]], args: argparse.Namespace) -> tuple[list[L._Piece], int, int]:
    """The stretches, those of the cells that take another direction laid again in it; the cells, and how many moved."""
    rows, cols, xs, ys = _centres(world)
    cells = decompose(lines, frame, finder, S)
    label = _cell_of_centres(frame, lines, cells, xs, ys)
    choice = _choices(world, finder, cells, label, args)
    moved = {(st.line, st.t0) for k in choice for st in cells[k].stretches}
    pieces = L._stretch_pieces([[st for st in line if (st.line, st.t0) not in moved] for line in lines], frame)
    for group in _groups(world, label, choice):
        sel = np.flatnonzero(np.isin(label, group))
        own = _frame(world, choice[group[0]], xs[sel], ys[sel])
        pieces += L._stretch_pieces(stretches(_Water(world, _mask(world, rows[sel], cols[sel])), own, finder, S), own)  # type: ignore[arg-type]
    return pieces, len(cells), len(choice)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", default="fjord,harbour,adriatic,skerry")
    ap.add_argument("--gain", type=float, default=0.95, help="a cell takes another direction below this fraction of its own estimate")
    ap.add_argument("--min-lanes", type=int, default=2)
    args = ap.parse_args()
    print("| world | direction | cells | moved | one direction km (coverage %) | per cell km (coverage %) | change |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for name in args.worlds.split(","):
        lw = layout_world(name)
        loaded, finder, target = lw.loaded, lw.finder, lw.target
        world = loaded.world
        for frame, lines in L._directions(loaded.area_local, world, SweepParams(spacing_m=S), finder):
            one = L._toured(world, L._stretch_pieces(lines, frame), finder, None, S / 2.0, target)
            pieces, cells, moved = _per_cell_pieces(world, finder, frame, lines, args)
            per = L._toured(world, pieces, finder, None, S / 2.0, target)
            a, b = (sum(float(np.hypot(*np.diff(p.points, axis=0).T).sum()) for p in r[0]) / 1e3 for r in (one, per))
            print(f"| {name} | {frame.base_bearing:.0f} | {cells} | {moved} | {a:.1f} ({one[2]:.2f}) | {b:.1f} ({per[2]:.2f}) | {100 * (b / a - 1):+.1f} % |", flush=True)


if __name__ == "__main__":
    main()
