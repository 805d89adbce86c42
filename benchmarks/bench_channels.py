"""One pass down each narrow channel's middle, lanes elsewhere, measured against the default layout (issue 9).

The river pattern left to try at stop 27 (``docs/benchmarks.md``, rivers):
where the water is narrower than one band of the route (S), one pass along
its middle searches all of it, and lanes across it search it in short
pieces with a turn at each bank. This lays, on the GSHHG/OSM test worlds
(S = 283 m, 20 m cells, safety 20 m):

1. the medial axis of the navigable water in the area
   (``skimage.morphology.skeletonize``), kept where the navigable water is at
   most ``S/2 - safety`` from the axis on either side (one pass then reaches
   both banks), cut at its junctions into branches; branches under
   ``--min-branch`` spacings long are dropped (spurs into bays: the gap
   rounds visit what they would);
2. each branch a piece of the tour, sailed either way;
3. the layout's stretches, in its two directions, on the navigable water
   farther than ``S/2 - safety`` (plus a cell) from the kept branches;
4. toured with the default's gap rounds (:func:`usvplan.sweep.layout._toured`),
   against the default's stretches alone, the shorter direction kept for each.

Lengths are as laid (before the simulation and smoothing); coverage is the
laid route's, of the water within its footprint of the navigable water.

Usage::

    python benchmarks/bench_channels.py                  # the rivers, the fjord, the harbour
    python benchmarks/bench_channels.py --worlds builtin-dart --min-branch 2

Figures are quoted in ``docs/benchmarks.md`` (issue 9). Needs scikit-image
(not a dependency of usvplan).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import shapely
from layout_worlds import S, layout_world
from scipy import ndimage
from skimage.morphology import skeletonize

from usvplan.geometry import Mask, Points
from usvplan.grid.paths import PathFinder
from usvplan.sweep import SweepParams
from usvplan.sweep import layout as L
from usvplan.sweep.cells import stretches
from usvplan.world import GridWorld

EIGHT = np.ones((3, 3), dtype=bool)


def narrow_axis(world: GridWorld, half_width_m: float) -> Mask:
    """The medial axis of the navigable water in the area where that water is at most ``half_width_m`` from it."""
    nav = world.navigable_in_area
    dist = ndimage.distance_transform_edt(world.navigable) * world.spec.resolution
    return np.asarray(skeletonize(nav) & (dist <= half_width_m + 0.5 * world.spec.resolution))


def branches(axis: Mask, world: GridWorld, finder: PathFinder, min_m: float) -> list[Points]:
    """The axis cut at its junctions into polylines (metres), each at least ``min_m`` long, simplified while clear."""
    s = world.spec
    count = ndimage.convolve(axis.astype(np.int8), EIGHT.astype(np.int8), mode="constant") - 1
    simple = axis & (count <= 2)
    labels, n = ndimage.label(simple, structure=EIGHT)
    out = []
    for k, sl in enumerate(ndimage.find_objects(labels), start=1):
        rr, cc = np.nonzero(labels[sl] == k)
        rr, cc = rr + sl[0].start, cc + sl[1].start
        chain = _walk(set(zip(rr.tolist(), cc.tolist())))
        if len(chain) < 2:
            continue
        pts = np.array([(s.west + (c + 0.5) * s.resolution, s.north - (r + 0.5) * s.resolution) for r, c in chain])
        if float(np.hypot(*np.diff(pts, axis=0).T).sum()) < min_m:
            continue
        simple_pts = np.asarray(shapely.LineString(pts).simplify(s.resolution).coords)
        ok = all(finder.grid.clear((float(a[0]), float(a[1])), (float(b[0]), float(b[1]))) for a, b in zip(simple_pts[:-1], simple_pts[1:]))
        out.append(simple_pts if ok else pts)
    return out


def _walk(cells: set[tuple[int, int]]) -> list[tuple[int, int]]:
    """The cells of a simple 8-connected chain in order, from an end (any cell of a loop)."""
    def nbrs(p: tuple[int, int]) -> list[tuple[int, int]]:
        return [(p[0] + dr, p[1] + dc) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if (dr or dc) and (p[0] + dr, p[1] + dc) in cells]

    ends = [p for p in cells if len(nbrs(p)) <= 1]
    here = min(ends) if ends else min(cells)
    chain, seen = [here], {here}
    while True:
        nxt = [q for q in nbrs(here) if q not in seen]
        if not nxt:
            return chain
        # Prefer the side neighbour to the corner one: a skeleton's corner cells are shortcuts.
        here = min(nxt, key=lambda q: abs(q[0] - here[0]) + abs(q[1] - here[1]))
        chain.append(here)
        seen.add(here)


def _share_in(mask: Mask, world: GridWorld, pts: Points) -> float:
    """The share of the polyline's length (sampled every cell) on cells of ``mask``."""
    s = world.spec
    line = shapely.LineString(pts)
    n = max(2, int(line.length // s.resolution) + 1)
    xy = shapely.get_coordinates(shapely.line_interpolate_point(line, np.linspace(0.0, line.length, n)))
    c = np.clip(np.floor((xy[:, 0] - s.west) / s.resolution).astype(np.int64), 0, s.cols - 1)
    r = np.clip(np.floor((s.north - xy[:, 1]) / s.resolution).astype(np.int64), 0, s.rows - 1)
    return float(np.mean(mask[r, c]))


def _across(pts: Points, frame) -> float:
    """The length-weighted mean of |sin| of the polyline's segments against the lanes' direction."""
    seg = np.diff(pts, axis=0)
    ln = np.hypot(*seg.T)
    along = np.abs(seg @ np.asarray(frame.u)) / np.maximum(ln, 1e-9)
    return float(np.sum(ln * np.sqrt(np.maximum(1.0 - along**2, 0.0))) / max(ln.sum(), 1e-9))


def _near(found: list[Points], axis: Mask, world: GridWorld, half: float) -> Mask:
    """The navigable cells within ``half`` (and a cell) of the branches' axis cells."""
    s = world.spec
    kept = np.zeros_like(axis)
    for pts in found:
        c = np.clip(np.floor((pts[:, 0] - s.west) / s.resolution).astype(np.int64), 0, s.cols - 1)
        r = np.clip(np.floor((s.north - pts[:, 1]) / s.resolution).astype(np.int64), 0, s.rows - 1)
        kept[r, c] = True
    kept |= axis & ndimage.binary_dilation(kept, EIGHT, iterations=3)
    return np.asarray(ndimage.distance_transform_edt(~kept) * s.resolution <= half + s.resolution)


def _pass_piece(pts: Points) -> L._Piece:
    a, b = (float(pts[0, 0]), float(pts[0, 1])), (float(pts[-1, 0]), float(pts[-1, 1]))
    return L._Piece(entries=(a, b), ways=((("lane", None, pts),), (("lane", None, pts[::-1]),)))


def _km(parts: list[L.Part]) -> float:
    return sum(float(np.hypot(*np.diff(p.points, axis=0).T).sum()) for p in parts if len(p.points) > 1) / 1e3


def _with_channels(world: GridWorld, finder: PathFinder, target: Mask, directions: list, found: list[Points], axis: Mask,
                   half: float, args: argparse.Namespace) -> tuple[tuple, list[Points]]:
    """The shorter direction's route with channel passes (the mode ``args`` asks for), and the branches it sails."""
    best: tuple | None = None
    kept: list[Points] = []
    for frame, lines in directions:
        mine = found if args.oblique is None else [p for p in found if _across(p, frame) >= args.oblique]
        near = _near(mine, axis, world, half)
        if args.drop_share is not None:
            lines_f = [[st for st in line if _share_in(near, world, st.points(frame, True)) < args.drop_share] for line in lines]
        else:
            saved = world.navigable_in_area
            world.__dict__["navigable_in_area"] = saved & ~near
            try:
                lines_f = stretches(world, frame, finder, S)
            finally:
                world.__dict__["navigable_in_area"] = saved
        got = L._toured(world, L._stretch_pieces(lines_f, frame) + [_pass_piece(p) for p in mine], finder, None, S / 2.0, target)
        if best is None or _km(got[0]) < _km(best[0]):
            best, kept = got, mine
    assert best is not None
    return best, kept


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", default="builtin-dart,builtin-thames-gravesend,builtin-fal,builtin-lower-elbe,fjord,harbour")
    ap.add_argument("--min-branch", type=float, default=1.0, help="shortest branch kept, in track spacings")
    ap.add_argument("--drop-share", type=float, default=None,
                    help="keep the default's stretches, but drop those with at least this share of their length near a branch")
    ap.add_argument("--oblique", type=float, default=None,
                    help="per direction, only branches whose mean |sin| against the lanes is at least this")
    args = ap.parse_args()
    print("| world | A/S km | branches | passes km | default laid km (coverage %) | channels laid km (coverage %) | change | s |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for name in args.worlds.split(","):
        lw = layout_world(name)
        world, finder, target = lw.loaded.world, lw.finder, lw.target
        half = S / 2.0 - world.safety_m
        t = time.perf_counter()
        axis = narrow_axis(world, half)
        found = branches(axis, world, finder, args.min_branch * S)
        directions = L._directions(lw.loaded.area_local, world, SweepParams(spacing_m=S), finder)
        default = min((L._toured(world, L._stretch_pieces(lines, frame), finder, None, S / 2.0, target) for frame, lines in directions),
                      key=lambda laid: _km(laid[0]))
        chan, kept = _with_channels(world, finder, target, directions, found, axis, half, args)
        a_s = float(target.sum()) * world.spec.resolution**2 / S / 1e3
        pass_km = sum(float(np.hypot(*np.diff(p, axis=0).T).sum()) for p in kept) / 1e3
        a, b = _km(default[0]), _km(chan[0])
        print(f"| {name} | {a_s:.1f} | {len(kept)} | {pass_km:.1f} | {a:.1f} ({default[2]:.2f}) | {b:.1f} ({chan[2]:.2f}) | "
              f"{100 * (b / a - 1):+.1f} % | {time.perf_counter() - t:.0f} |", flush=True)


if __name__ == "__main__":
    main()
