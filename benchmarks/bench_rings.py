"""Coast-parallel rings instead of parallel lanes, measured against the default layout (issue 9).

Issue 9 asked for boustrophedon cells "or something better that you
measure". The offset curves of the water's boundary are the obvious
candidate: by the coarea formula, rings at distances (k + 1/2) S from the
coast add up to about A/S, with no turn between lanes. This lays them on
the GSHHG/OSM test worlds (S = 283 m, 20 m cells, safety 20 m):

1. the distance of every cell of the water to search from the nearest cell
   outside it (land, or outside the area), metres (``scipy.ndimage``'s
   exact Euclidean distance transform);
2. its contour lines at (k + 1/2) S, k = 0, 1, ... (``contourpy``, which
   matplotlib brings), kept where they run on the navigable water and
   simplified by half a cell;
3. each ring a piece of the tour: a closed one entered (and left) at any of
   points ``--entry-every`` S apart along it, an open one from either end;
4. toured with the default's gap rounds (:func:`usvplan.sweep.layout._toured`),
   against the default's stretches, toured in its two directions, the shorter kept.

Lengths are as laid (before the simulation and smoothing); ``coverage`` is
the laid route's, of the water within its footprint of the navigable water;
``rings alone`` is the rings' own coverage, before any gap visit.

Usage::

    python benchmarks/bench_rings.py                     # fjord, harbour, adriatic, lismore
    python benchmarks/bench_rings.py --worlds fjord --entry-every 1

Figures are quoted in ``docs/benchmarks.md`` (issue 9).
"""

from __future__ import annotations

import argparse

import contourpy
import numpy as np
import shapely
from layout_worlds import S, layout_world
from scipy import ndimage

from usvplan.coverage import CoverageMeter
from usvplan.geometry import Mask, Points
from usvplan.sweep import SweepParams
from usvplan.sweep import layout as L
from usvplan.world import GridWorld


def _on(mask: Mask, world: GridWorld, pts: Points) -> Mask:
    """Whether each point lies on a cell of ``mask``."""
    s = world.spec
    c = np.clip(np.floor((pts[:, 0] - s.west) / s.resolution).astype(np.int64), 0, s.cols - 1)
    r = np.clip(np.floor((s.north - pts[:, 1]) / s.resolution).astype(np.int64), 0, s.rows - 1)
    return np.asarray(mask[r, c])


def rings(world: GridWorld) -> list[tuple[Points, bool]]:
    """The rings: polylines at (k + 1/2) S from the edge of the water to search, on navigable cells; closed or not."""
    s = world.spec
    dist = ndimage.distance_transform_edt(np.pad(world.searchable, 1))[1:-1, 1:-1] * s.resolution
    gen = contourpy.contour_generator(z=dist, line_type="Separate")
    out: list[tuple[Points, bool]] = []
    k = 0
    while (k + 0.5) * S <= dist.max():
        for line in gen.lines((k + 0.5) * S):
            idx = np.asarray(line)
            pts = np.column_stack([s.west + (idx[:, 0] + 0.5) * s.resolution, s.north - (idx[:, 1] + 0.5) * s.resolution])
            ok = _on(world.navigable, world, pts)
            if ok.all() and np.allclose(pts[0], pts[-1]):
                out.append((np.asarray(shapely.LineString(pts).simplify(s.resolution / 2.0).coords), True))
                continue
            edges = np.flatnonzero(np.diff(np.concatenate([[0], ok.astype(np.int8), [0]])))
            for a, b in zip(edges[::2], edges[1::2]):
                if b - a >= 2:
                    out.append((np.asarray(shapely.LineString(pts[a:b]).simplify(s.resolution / 2.0).coords), False))
        k += 1
    return out


def _ring_piece(pts: Points, closed: bool, entry_every: float) -> L._Piece:
    if not closed:
        a, b = (float(pts[0, 0]), float(pts[0, 1])), (float(pts[-1, 0]), float(pts[-1, 1]))
        return L._Piece(entries=(a, b), ways=((("lane", None, pts),), (("lane", None, pts[::-1]),)))
    body = pts[:-1]
    cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(body, axis=0).T))])
    m = max(1, int(cum[-1] // (entry_every * S)))
    starts = sorted({min(int(np.searchsorted(cum, cum[-1] * i / m)), len(body) - 1) for i in range(m)})
    loops = [np.vstack([body[i:], body[:i], body[i : i + 1]]) for i in starts]
    return L._Piece(entries=tuple((float(q[0, 0]), float(q[0, 1])) for q in loops), ways=tuple(((("lane", None, q),) for q in loops)))


def _km(parts: list[L.Part]) -> float:
    return sum(float(np.hypot(*np.diff(p.points, axis=0).T).sum()) for p in parts if len(p.points) > 1) / 1e3


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", default="fjord,harbour,adriatic,lismore")
    ap.add_argument("--entry-every", type=float, default=2.0, help="a closed ring's entries, in track spacings along it")
    args = ap.parse_args()
    print("| world | A/S km | rings km (rings alone %) | rings laid km (coverage %) | gap visits km | default laid km (coverage %) |")
    print("|---|---:|---:|---:|---:|---:|")
    for name in args.worlds.split(","):
        lw = layout_world(name)
        loaded, finder, target = lw.loaded, lw.finder, lw.target
        world = loaded.world
        found = rings(world)
        alone = CoverageMeter(world, S, S / 2.0, "swath", target=target, sweep_width_m=S)
        ring_pct = 0.0
        for pts, _ in found:
            ring_pct = alone.add(pts).percent
        laid, _, pct = L._toured(world, [_ring_piece(p, c, args.entry_every) for p, c in found], finder, None, S / 2.0, target)
        fill = sum(float(np.hypot(*np.diff(p.points, axis=0).T).sum()) for p in laid if p.kind == "way" and p.way_kind == "fill") / 1e3
        # The default as the layout keeps it: the shorter of its two directions.
        default = min(
            (L._toured(world, L._stretch_pieces(lines, frame), finder, None, S / 2.0, target)
             for frame, lines in L._directions(loaded.area_local, world, SweepParams(spacing_m=S), finder)),
            key=lambda laid: _km(laid[0]),
        )
        a_s = float(target.sum()) * world.spec.resolution**2 / S / 1e3
        ring_km = sum(float(np.hypot(*np.diff(p, axis=0).T).sum()) for p, _ in found) / 1e3
        print(f"| {name} | {a_s:.1f} | {ring_km:.1f} ({ring_pct:.2f}) | {_km(laid):.1f} ({pct:.2f}) | {fill:.1f} | {_km(default[0]):.1f} ({default[2]:.2f}) |", flush=True)


if __name__ == "__main__":
    main()
